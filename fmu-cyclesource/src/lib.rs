//! `CycleSource.fmu`: a drive cycle as an FMI 2.0 co-simulation slave, for masters that have no signal sources
//! of their own (libcosim, Ecos, a system exported as SSP by `fmu-tools ssp export`). It reads a cycle CSV
//! (`time_s,speed_mps,grade`, the format of tools/cycles) from its `resources/` at the end of initialization
//! and outputs the desired speed, its preview at `k x preview_step` ahead and the road grade, interpolated
//! linearly and held after the last point, exactly as the scenario runner's sources sample the same cycle.
//!
//! Time is whole output steps from 0: after the communication point t the outputs are those of the last
//! multiple of `output_step` at or before t (the layer's complete-steps timing), so with a communication step
//! that is a multiple of `output_step` they are the cycle at t.

use std::path::PathBuf;

use drive_metrics::cycle::{CycleCursor, DriveCycle};
use fmi_slave::{
    variable, Accessor, DefaultExperiment, InstanceContext, Log, ModelInfo, RangePolicy,
    SlaveModel, StepError, StepTiming, Variable,
};

/// How many preview outputs there are: as many as the driver FMU's `desired_speed_ahead_k` inputs.
pub const PREVIEW_POINTS: usize = 10;

/// The cycle file's name under `resources/` unless `cycle_file` says otherwise.
pub const DEFAULT_CYCLE_FILE: &str = "cycle.csv";

/// The cycle source's model: where the cycle comes from, the steps taken and the outputs at the current time.
pub struct CycleSource {
    resource_dir: Option<PathBuf>,
    cycle_file: String,
    preview_step_s: f64,
    output_step_s: f64,
    cycle: Option<DriveCycle>,
    cursor: CycleCursor,
    steps: u64,
    speed_mps: f64,
    ahead_mps: [f64; PREVIEW_POINTS],
    grade: f64,
}

impl CycleSource {
    /// The outputs at `steps x output_step`: the cursor serves the present (non-decreasing time); the preview
    /// points use random access (ten binary searches, no allocation).
    fn update_outputs(&mut self) {
        let Some(cycle) = &self.cycle else { return };
        // As the master counts time: whole microseconds, one correctly rounded division, so that the cycle is
        // read at the very float the master's own sources would use for this instant.
        let step_us = (self.output_step_s * 1e6).round() as u64;
        let t_s = (self.steps * step_us) as f64 / 1e6;
        self.speed_mps = cycle.speed_at_cursor(&mut self.cursor, t_s);
        self.grade = cycle.grade_at_cursor(&mut self.cursor, t_s);
        for (k, ahead) in self.ahead_mps.iter_mut().enumerate() {
            *ahead = cycle.speed_at(t_s + (k + 1) as f64 * self.preview_step_s);
        }
    }

    /// Reads the cycle and sets the outputs at t = 0 (the end of initialization).
    fn load(&mut self) -> Result<(), String> {
        let path = self.cycle_path()?;
        let cycle = DriveCycle::read_csv(&path).map_err(|e| format!("cycle_file: {e}"))?;
        self.cycle = Some(cycle);
        self.cursor = CycleCursor::default();
        self.steps = 0;
        self.update_outputs();
        Ok(())
    }

    /// One output step on.
    fn advance(&mut self) {
        self.steps += 1;
        self.update_outputs();
    }

    /// The cycle file: `cycle_file` as given when absolute, else under the FMU's `resources/`.
    fn cycle_path(&self) -> Result<PathBuf, String> {
        let file = PathBuf::from(&self.cycle_file);
        if file.is_absolute() {
            return Ok(file);
        }
        match &self.resource_dir {
            Some(resources) => Ok(resources.join(file)),
            None => Err(format!(
                "cycle_file `{}` is relative to resources/, but the master gave no file: resource location",
                self.cycle_file
            )),
        }
    }
}

/// A speed output, shown in km/h by tools that honour display units.
const fn speed_output(get: fn(&CycleSource) -> f64) -> Accessor<CycleSource> {
    Accessor::real_output(get, "m/s").displayed_in("km/h")
}

/// The variable table.
#[rustfmt::skip]
static VARIABLES: &[Variable<CycleSource>] = &[
    // Outputs.
    variable!("desired_speed", 10, Output, Continuous, speed_output(|m| m.speed_mps),
        "Desired speed of the cycle now [m/s], interpolated linearly, held after the cycle's end"),
    variable!("desired_speed_ahead_1", 11, Output, Continuous, speed_output(|m| m.ahead_mps[0]),
        "Desired speed 1 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_2", 12, Output, Continuous, speed_output(|m| m.ahead_mps[1]),
        "Desired speed 2 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_3", 13, Output, Continuous, speed_output(|m| m.ahead_mps[2]),
        "Desired speed 3 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_4", 14, Output, Continuous, speed_output(|m| m.ahead_mps[3]),
        "Desired speed 4 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_5", 15, Output, Continuous, speed_output(|m| m.ahead_mps[4]),
        "Desired speed 5 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_6", 16, Output, Continuous, speed_output(|m| m.ahead_mps[5]),
        "Desired speed 6 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_7", 17, Output, Continuous, speed_output(|m| m.ahead_mps[6]),
        "Desired speed 7 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_8", 18, Output, Continuous, speed_output(|m| m.ahead_mps[7]),
        "Desired speed 8 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_9", 19, Output, Continuous, speed_output(|m| m.ahead_mps[8]),
        "Desired speed 9 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("desired_speed_ahead_10", 20, Output, Continuous, speed_output(|m| m.ahead_mps[9]),
        "Desired speed 10 x preview_step ahead [m/s], held after the cycle's end"),
    variable!("road_grade", 30, Output, Continuous, Accessor::real_output(|m| m.grade, "1"),
        "Road grade of the cycle now, a fraction (0.05 = 5 % uphill)"),
    // Parameters.
    variable!("cycle_file", 100, Parameter, Fixed,
        Accessor::String { get: |m| m.cycle_file.as_str(), set: Some(|m, v| m.cycle_file = v.to_string()), start: Some(DEFAULT_CYCLE_FILE) },
        "Cycle CSV (time_s, speed_mps, grade): a name under resources/, or an absolute path"),
    variable!("preview_step", 101, Parameter, Fixed,
        Accessor::settable_real(|m| m.preview_step_s, |m, v| m.preview_step_s = v, 0.5, Some(0.05), Some(2.0), "s", RangePolicy::Refuse),
        "Spacing of the preview outputs desired_speed_ahead_k [s]; set it to the driver's preview_step"),
    variable!("output_step", 102, Parameter, Fixed,
        Accessor::settable_real(|m| m.output_step_s, |m, v| m.output_step_s = v, 0.01, Some(0.001), Some(1.0), "s", RangePolicy::Refuse),
        "Time between output updates [s]; the communication step should be a multiple of it"),
];

impl SlaveModel for CycleSource {
    const INFO: ModelInfo = ModelInfo {
        model_name: "CycleSource",
        model_identifier: "CycleSource",
        description: "Drive cycle source: the desired speed, its preview and the road grade of a cycle CSV in \
            resources/, for masters without signal sources",
        author: "fmu-driver-truck project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 600.0,
            step_size_s: 0.01,
        },
        enum_types: &[],
    };
    const TIMING: StepTiming = StepTiming::CompleteSteps;

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn instantiate(context: &InstanceContext) -> Result<Self, String> {
        Ok(Self {
            resource_dir: context.resource_dir.clone(),
            cycle_file: DEFAULT_CYCLE_FILE.to_string(),
            preview_step_s: 0.5,
            output_step_s: 0.01,
            cycle: None,
            cursor: CycleCursor::default(),
            steps: 0,
            speed_mps: 0.0,
            ahead_mps: [0.0; PREVIEW_POINTS],
            grade: 0.0,
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        self.load()
    }

    fn step_size_s(&self) -> f64 {
        self.output_step_s
    }

    fn step(&mut self, _log: &Log<'_>) -> Result<(), StepError> {
        self.advance();
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(CycleSource);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_table_follows_the_fmi_rules() {
        fmi_slave::check_table(VARIABLES).expect("valid table");
    }

    fn source_with(csv: &str) -> CycleSource {
        let dir = std::env::temp_dir().join(format!("cyclesource-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a temporary folder");
        let file = dir.join(format!("{}.csv", csv.len()));
        std::fs::write(&file, csv).expect("the cycle file");
        let context = InstanceContext {
            instance_name: "source".into(),
            resource_dir: Some(dir),
        };
        let mut source = CycleSource::instantiate(&context).expect("a model");
        source.cycle_file = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        source
    }

    #[test]
    fn outputs_are_the_cycle_interpolated_at_whole_output_steps_and_held_after_its_end() {
        let mut source = source_with("time_s,speed_mps,grade\n0,0,0\n1,10,0.02\n2,10,0.02\n");
        source.preview_step_s = 0.5;
        source.output_step_s = 0.25;
        source.load().expect("initialized");
        assert_eq!((source.speed_mps, source.grade), (0.0, 0.0));
        assert_eq!(source.ahead_mps[0], 5.0);
        assert_eq!(source.ahead_mps[1], 10.0);
        source.advance();
        assert_eq!((source.speed_mps, source.grade), (2.5, 0.005));
        for _ in 0..20 {
            source.advance();
        }
        assert_eq!(
            (source.speed_mps, source.ahead_mps[9], source.grade),
            (10.0, 10.0, 0.02)
        );
    }

    #[test]
    fn a_missing_cycle_file_is_refused_naming_cycle_file() {
        let mut source = source_with("time_s,speed_mps,grade\n0,0,0\n1,1,0\n");
        source.cycle_file = "no-such-cycle.csv".into();
        let error = source.load().err().unwrap_or_default();
        assert!(error.starts_with("cycle_file:"), "{error}");
    }
}
