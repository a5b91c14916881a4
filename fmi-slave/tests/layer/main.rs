//! The shared layer on a small counting model, called through the same generic bodies the exported
//! symbols forward to: state machine, time keeping, value checks, logging, panics, FMU state.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::ffi::{c_char, CStr, CString};
use std::ptr;

use fmi_slave::instance as api;
use fmi_slave::sys;
use fmi_slave::testing::{errors_of, messages_of};
use fmi_slave::{
    Accessor, Causality, DefaultExperiment, EnumItem, EnumType, InstanceContext, Log, ModelInfo,
    RangePolicy, SlaveModel, StepError, StepTiming, Variability, Variable,
};

mod calls;
mod fmu_state;
mod logging;
mod stepping;

fn callbacks() -> sys::fmi2CallbackFunctions {
    fmi_slave::testing::capturing_callbacks()
}

// ---- the model -----------------------------------------------------------------------------------------

struct Counter {
    input: f64,
    setting: f64,
    tunable: f64,
    sum: f64,
    steps: i32,
    panic_at_step: i32,
    discard_at_step: i32,
    label: String,
    flag: bool,
    mode: i32,
    level: i32,
    step_size_s: f64,
}

static MODE: EnumType = EnumType {
    name: "Mode",
    description: "test enumeration",
    items: &[
        EnumItem {
            name: "a",
            value: 1,
            description: "first",
        },
        EnumItem {
            name: "b",
            value: 2,
            description: "second",
        },
    ],
};

const NO_RANGE: (Option<f64>, Option<f64>, RangePolicy) = (None, None, RangePolicy::Refuse);

macro_rules! var {
    ($name:literal, $vr:literal, $c:ident, $v:ident, $a:expr) => {
        Variable {
            name: $name,
            value_reference: $vr,
            description: "test",
            causality: Causality::$c,
            variability: Variability::$v,
            access: $a,
        }
    };
}

macro_rules! real {
    ($get:expr, $set:expr, $start:expr, $range:expr) => {
        Accessor::Real {
            get: $get,
            set: $set,
            start: $start,
            min: $range.0,
            max: $range.1,
            unit: Some("1"),
            display_unit: None,
            range: $range.2,
        }
    };
}

macro_rules! counter_model {
    ($ty:ident, $timing:expr) => {
        struct $ty(Counter);
        impl SlaveModel for $ty {
            const INFO: ModelInfo = ModelInfo {
                model_name: stringify!($ty),
                model_identifier: stringify!($ty),
                description: "counts steps",
                author: "tests",
                version: "1",
                license: "MIT",
                default_experiment: DefaultExperiment {
                    start_time_s: 0.0,
                    stop_time_s: 1.0,
                    step_size_s: 0.01,
                },
                enum_types: &[&MODE],
            };
            const TIMING: StepTiming = $timing;
            fn variables() -> &'static [Variable<Self>] {
                static VARIABLES: &[Variable<$ty>] = &[
                    var!(
                        "input",
                        1,
                        Input,
                        Continuous,
                        real!(
                            |m| m.0.input,
                            Some(|m, v| m.0.input = v),
                            Some(0.0),
                            (Some(-10.0), Some(10.0), RangePolicy::ClampAndWarnOnce)
                        )
                    ),
                    var!(
                        "flag",
                        2,
                        Input,
                        Discrete,
                        Accessor::Boolean {
                            get: |m| m.0.flag,
                            set: Some(|m, v| m.0.flag = v),
                            start: Some(false)
                        }
                    ),
                    var!(
                        "level",
                        3,
                        Input,
                        Discrete,
                        Accessor::Integer {
                            get: |m| m.0.level,
                            set: Some(|m, v| m.0.level = v),
                            start: Some(0),
                            min: Some(0),
                            max: Some(9),
                            range: RangePolicy::ClampAndWarnOnce
                        }
                    ),
                    var!(
                        "sum",
                        10,
                        Output,
                        Continuous,
                        real!(|m| m.0.sum, None, None, NO_RANGE)
                    ),
                    var!(
                        "steps",
                        11,
                        Output,
                        Discrete,
                        Accessor::Integer {
                            get: |m| m.0.steps,
                            set: None,
                            start: None,
                            min: None,
                            max: None,
                            range: RangePolicy::Refuse
                        }
                    ),
                    var!(
                        "setting",
                        20,
                        Parameter,
                        Fixed,
                        real!(
                            |m| m.0.setting,
                            Some(|m, v| m.0.setting = v),
                            Some(1.0),
                            (Some(0.0), Some(5.0), RangePolicy::Refuse)
                        )
                    ),
                    var!(
                        "tunable",
                        21,
                        Parameter,
                        Tunable,
                        real!(
                            |m| m.0.tunable,
                            Some(|m, v| m.0.tunable = v),
                            Some(0.0),
                            NO_RANGE
                        )
                    ),
                    var!(
                        "panic_at_step",
                        22,
                        Parameter,
                        Fixed,
                        Accessor::Integer {
                            get: |m| m.0.panic_at_step,
                            set: Some(|m, v| m.0.panic_at_step = v),
                            start: Some(-1),
                            min: None,
                            max: None,
                            range: RangePolicy::Refuse
                        }
                    ),
                    var!(
                        "discard_at_step",
                        23,
                        Parameter,
                        Fixed,
                        Accessor::Integer {
                            get: |m| m.0.discard_at_step,
                            set: Some(|m, v| m.0.discard_at_step = v),
                            start: Some(-1),
                            min: None,
                            max: None,
                            range: RangePolicy::Refuse
                        }
                    ),
                    var!(
                        "label",
                        24,
                        Parameter,
                        Fixed,
                        Accessor::String {
                            get: |m| &m.0.label,
                            set: Some(|m, v| m.0.label = v.to_string()),
                            start: Some("x")
                        }
                    ),
                    var!(
                        "mode",
                        25,
                        Parameter,
                        Fixed,
                        Accessor::Enumeration {
                            get: |m| m.0.mode,
                            set: Some(|m, v| m.0.mode = v),
                            start: Some(1),
                            declared_type: &MODE
                        }
                    ),
                    var!(
                        "step_size",
                        26,
                        Parameter,
                        Fixed,
                        real!(
                            |m| m.0.step_size_s,
                            Some(|m, v| m.0.step_size_s = v),
                            Some(0.001),
                            (Some(1e-6), Some(1.0), RangePolicy::Refuse)
                        )
                    ),
                ];
                VARIABLES
            }
            fn instantiate(_: &InstanceContext) -> Result<Self, String> {
                Ok($ty(Counter {
                    input: 0.0,
                    setting: 1.0,
                    tunable: 0.0,
                    sum: 0.0,
                    steps: 0,
                    panic_at_step: -1,
                    discard_at_step: -1,
                    label: "x".into(),
                    flag: false,
                    mode: 1,
                    level: 0,
                    step_size_s: 0.001,
                }))
            }
            fn exit_initialization(&mut self, _: &Log<'_>) -> Result<(), String> {
                if self.0.label == "bad" {
                    return Err("parameter `label`: `bad` is refused".into());
                }
                Ok(())
            }
            fn step_size_s(&self) -> f64 {
                self.0.step_size_s
            }
            const SUPPORTS_FMU_STATE: bool = true;

            fn save_state(&self, out: &mut Vec<u8>) -> Result<(), String> {
                let m = &self.0;
                for v in [m.input, m.setting, m.tunable, m.sum, m.step_size_s] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for v in [m.steps, m.panic_at_step, m.discard_at_step, m.mode, m.level] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.push(u8::from(m.flag));
                out.extend_from_slice(m.label.as_bytes());
                Ok(())
            }

            fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
                if bytes.len() < 61 {
                    return Err(format!(
                        "a counter state has at least 61 bytes, not {}",
                        bytes.len()
                    ));
                }
                let f = |i: usize| f64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap());
                let n = |i: usize| {
                    i32::from_le_bytes(bytes[40 + 4 * i..44 + 4 * i].try_into().unwrap())
                };
                let label = String::from_utf8(bytes[61..].to_vec())
                    .map_err(|_| "label is not UTF-8".to_string())?;
                self.0 = Counter {
                    input: f(0),
                    setting: f(1),
                    tunable: f(2),
                    sum: f(3),
                    step_size_s: f(4),
                    steps: n(0),
                    panic_at_step: n(1),
                    discard_at_step: n(2),
                    mode: n(3),
                    level: n(4),
                    flag: bytes[60] != 0,
                    label,
                };
                Ok(())
            }

            fn step(&mut self, log: &Log<'_>) -> Result<(), StepError> {
                let m = &mut self.0;
                if m.steps == m.panic_at_step {
                    panic!("deliberate panic at step {}", m.steps);
                }
                if m.steps == m.discard_at_step {
                    return Err(StepError::Discard("the counter has counted enough".into()));
                }
                m.steps += 1;
                m.sum += m.input * m.setting + m.tunable;
                if m.steps % 1000 == 0 {
                    let steps = m.steps;
                    log.event(|| format!("{steps} steps"));
                }
                Ok(())
            }
        }
    };
}

counter_model!(Physical, StepTiming::CompleteSteps);
counter_model!(Sampled, StepTiming::SampleInstants);

// ---- helpers ---------------------------------------------------------------------------------------------

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const WARNING: sys::fmi2Status = sys::fmi2Status_fmi2Warning;
const DISCARD: sys::fmi2Status = sys::fmi2Status_fmi2Discard;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
const FATAL: sys::fmi2Status = sys::fmi2Status_fmi2Fatal;

struct Handle<M: SlaveModel> {
    c: sys::fmi2Component,
    name: String,
    _functions: Box<sys::fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<M>,
}

impl<M: SlaveModel> Handle<M> {
    fn new(name: &str, logging_on: bool) -> Self {
        let functions = Box::new(callbacks());
        let cname = CString::new(name).unwrap();
        let guid = CString::new(fmi_slave::guid::<M>()).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            api::instantiate::<M>(
                cname.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &*functions,
                0,
                i32::from(logging_on),
            )
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", errors_of(name));
        Handle {
            c,
            name: name.to_string(),
            _functions: functions,
            _m: std::marker::PhantomData,
        }
    }

    fn init(&self, stop: Option<f64>) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                api::setup_experiment::<M>(
                    self.c,
                    0,
                    0.0,
                    0.0,
                    i32::from(stop.is_some()),
                    stop.unwrap_or(0.0)
                ),
                OK
            );
            assert_eq!(api::enter_initialization_mode::<M>(self.c), OK);
            assert_eq!(api::exit_initialization_mode::<M>(self.c), OK);
        }
    }

    fn step(&self, t: f64, h: f64) -> sys::fmi2Status {
        // SAFETY: live instance.
        unsafe { api::do_step::<M>(self.c, t, h, 1) }
    }

    fn real(&self, vr: u32) -> (sys::fmi2Status, f64) {
        let mut value = f64::NAN;
        // SAFETY: one value reference and one output slot.
        let status = unsafe { api::get_real::<M>(self.c, &vr, 1, &mut value) };
        (status, value)
    }

    fn set_real(&self, vr: &[u32], values: &[f64]) -> sys::fmi2Status {
        // SAFETY: equal-length slices.
        unsafe { api::set_real::<M>(self.c, vr.as_ptr(), vr.len(), values.as_ptr()) }
    }

    fn integer(&self, vr: u32) -> (sys::fmi2Status, i32) {
        let mut value = -99;
        // SAFETY: one value reference and one output slot.
        let status = unsafe { api::get_integer::<M>(self.c, &vr, 1, &mut value) };
        (status, value)
    }

    fn set_integer(&self, vr: u32, value: i32) -> sys::fmi2Status {
        // SAFETY: one value each.
        unsafe { api::set_integer::<M>(self.c, &vr, 1, &value) }
    }

    fn errors(&self) -> Vec<String> {
        errors_of(&self.name)
    }
}

impl<M: SlaveModel> Drop for Handle<M> {
    fn drop(&mut self) {
        // SAFETY: live instance, freed once.
        unsafe { api::free_instance::<M>(self.c) }
    }
}

const INPUT: u32 = 1;
const LEVEL: u32 = 3;
const SUM: u32 = 10;
const STEPS: u32 = 11;
const SETTING: u32 = 20;
const TUNABLE: u32 = 21;
const PANIC_AT: u32 = 22;
const DISCARD_AT: u32 = 23;
const MODE_VR: u32 = 25;
