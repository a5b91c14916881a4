// The model of the panicking fixture FMU (`examples/panicking_fmu.rs`), included by it and by its test
// (`tests/panic_in_library.rs`), which needs the model's GUID.

use fmi_slave::{
    Accessor, DefaultExperiment, InstanceContext, Log, ModelInfo, SlaveModel, StepError, StepTiming,
    Variable,
};

/// Counts its steps and panics at step `panic_at_step` (never when it is negative).
pub struct Panicking {
    steps: i32,
    panic_at_step: i32,
}

/// Value reference of `panic_at_step`.
pub const PANIC_AT_STEP: u32 = 1;

impl SlaveModel for Panicking {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Panicking",
        model_identifier: "panicking_fmu",
        description: "Test fixture: panics in fmi2DoStep at step panic_at_step",
        author: "fmi-slave tests",
        version: "1",
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 1.0,
            step_size_s: 0.001,
        },
        enum_types: &[],
    };
    const TIMING: StepTiming = StepTiming::CompleteSteps;

    fn variables() -> &'static [Variable<Self>] {
        static VARIABLES: [Variable<Panicking>; 2] = [
            fmi_slave::variable!(
                "panic_at_step",
                1,
                Parameter,
                Fixed,
                Accessor::Integer {
                    get: |m| m.panic_at_step,
                    set: Some(|m, v| m.panic_at_step = v),
                    start: Some(-1),
                    min: None,
                    max: None,
                    range: fmi_slave::RangePolicy::Refuse,
                },
                "The step that panics (none when negative)"
            ),
            fmi_slave::variable!(
                "steps",
                2,
                Output,
                Discrete,
                Accessor::integer_output(|m| m.steps),
                "Steps taken"
            ),
        ];
        &VARIABLES
    }

    fn instantiate(_: &InstanceContext) -> Result<Self, String> {
        Ok(Panicking {
            steps: 0,
            panic_at_step: -1,
        })
    }

    fn exit_initialization(&mut self, _: &Log<'_>) -> Result<(), String> {
        Ok(())
    }

    fn step_size_s(&self) -> f64 {
        0.001
    }

    fn step(&mut self, _: &Log<'_>) -> Result<(), StepError> {
        if self.steps == self.panic_at_step {
            panic!("deliberate panic at step {}", self.steps);
        }
        self.steps += 1;
        Ok(())
    }
}
