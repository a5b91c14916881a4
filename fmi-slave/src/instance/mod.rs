//! One FMU instance and the bodies of every FMI 2.0 function, generic over the model. The exported
//! `extern "C"` symbols (see [`crate::export_fmi2_cosimulation`]) only forward here.

use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::logger::{Category, Logger};
use crate::model::{InstanceContext, Log, SlaveModel, StepError, StepTiming};
use crate::resource_starts::ResourceStarts;
use crate::state::{Function, State};
use crate::sys;
use crate::variables::{
    check_table, Accessor, BaseType, Causality, RangePolicy, Variability, Variable,
};

mod lifecycle;
mod pointers;
mod restore;
mod state_calls;
mod stepping;
#[cfg(test)]
mod tests;
mod values;

pub use lifecycle::*;
pub use state_calls::*;
pub use stepping::*;
pub use values::*;

use pointers::{path_from_file_uri, slice_in, slice_out, str_in};
use restore::{check_layer_part, check_values};

/// Marks a live instance with a [`Header`] of this layout; checked on every call so that a stale or foreign
/// pointer is refused instead of being read as an instance (best effort: a freed pointer is still undefined
/// behaviour in C terms). Its last byte is the header's version: an instance of an older build of this layer,
/// whose header had the magic alone ("FMI2SLAV"), is refused before its other fields are read.
const MAGIC: u64 = 0x464d_4932_534c_5632; // "FMI2SLV2"

/// The first bytes of every instance, laid out alike for every model and every build of this layer, so that
/// a component can be checked before anything that depends on its model is read: a host that loads two FMUs
/// of this layer (the driver and the vehicle) and passes one's component to the other's functions gets
/// `fmi2Error` instead of a read of the wrong layout.
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Header {
    /// [`MAGIC`] while the instance lives, 0 once freed.
    magic: u64,
    /// Which model made the instance ([`Instance::MODEL_TAG`]).
    model: u64,
    /// Which loaded library made it ([`image_mark`]): another build of the same model, loaded into the same
    /// process, may lay its instance out differently behind the header.
    image: usize,
}

/// One byte of this library image: its address tells the image apart from any other loaded into the process
/// (each copy of a shared library has its own statics), and is the same for every call within it.
static IMAGE_MARK: u8 = 1;

fn image_mark() -> usize {
    std::ptr::addr_of!(IMAGE_MARK) as usize
}

/// 64-bit FNV-1a of `bytes`, continuing from `hash`; `const` so that a model's tag costs nothing per call.
const fn fnv1a(mut hash: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    hash
}

/// Largest number of values one get/set call may carry: far above any real FMU, low enough that a
/// garbage length is refused before it is used to build a slice.
const MAX_VALUES_PER_CALL: usize = 1 << 20;

/// Fraction of a fixed step by which a communication point may miss a step boundary and still count as
/// on it; absorbs the rounding of masters that compute `t + h` in floating point.
const STEP_BOUNDARY_TOLERANCE: f64 = 1e-6;

/// Relative tolerance for "this communication point is where the last step ended" (Reference-FMUs'
/// `isClose`): masters such as fmpy step with sizes like 0.04999999999999999.
fn is_close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Why a call failed, as the shell turns it into an `fmi2Status`.
#[derive(Debug)]
pub(crate) enum CallError {
    /// The call was refused before anything changed (bad argument, wrong state, bad value): `fmi2Error`,
    /// and the instance stays as it was (a refused `fmi2ExitInitializationMode` also notes the refusal in
    /// its state, see [`State::InitializationRefused`]).
    Refused(String),
    /// The model failed: `fmi2Error`, and the instance enters the error state.
    Failed(String),
    /// The model ended the simulation: `fmi2Discard`.
    Discard(String),
}

use CallError::Refused;

/// One instance: the model plus everything FMI needs around it.
#[repr(C)]
pub struct Instance<M: SlaveModel> {
    /// First field (`repr(C)`), so it sits at the same place whatever `M` is and is checked before anything
    /// else is trusted.
    header: Header,
    state: State,
    logger: Logger,
    context: InstanceContext,
    /// Start values from the FMU's resources (a calibrated copy), applied at instantiation and reset.
    resource_starts: Option<ResourceStarts>,
    model: M,
    /// Index into the variable table by value reference (`usize::MAX` where none).
    by_value_reference: Vec<usize>,
    /// One flag per variable: its clamping warning was logged already.
    clamp_warned: Vec<bool>,
    /// Keeps the strings returned by the last `fmi2GetString` alive, as the standard requires.
    returned_strings: Vec<CString>,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    /// The communication point where the last step ended, as the master computed it.
    time_s: f64,
    /// Fixed steps taken since the start time: the model's exact clock.
    steps_taken: u64,
    step_size_s: f64,
    terminated_by_model: bool,
    /// Saved FMU states (serialized, see `fmu_state`), indexed by the slot their token names.
    saved_states: Vec<Option<Vec<u8>>>,
}

/// Most internal steps one `fmi2DoStep` may run: about a second of work for the reference truck (of the
/// order of 100 ns per internal step), and 2.8 h of simulated time at 1 ms.
const MAX_STEPS_PER_CALL: u64 = 10_000_000;

/// Most FMU states one instance keeps at once: far above what a master rolling back needs, low enough that
/// a master leaking states is told so instead of exhausting memory.
const MAX_SAVED_STATES: usize = 4096;

impl<M: SlaveModel> Instance<M> {
    /// This model's tag in the [`Header`]: a hash of its model identifier and name and of the instance's
    /// size, so that the models of one library (and of one test binary) are told apart.
    const MODEL_TAG: u64 = fnv1a(
        fnv1a(
            fnv1a(0xcbf2_9ce4_8422_2325, M::INFO.model_identifier.as_bytes()),
            M::INFO.model_name.as_bytes(),
        ),
        &(std::mem::size_of::<Self>() as u64).to_le_bytes(),
    );

    /// The header of a live instance of `M` made by this library.
    fn header() -> Header {
        Header {
            magic: MAGIC,
            model: Self::MODEL_TAG,
            image: image_mark(),
        }
    }

    fn new(
        logger: Logger,
        context: InstanceContext,
        resource_starts: Option<ResourceStarts>,
    ) -> Result<Box<Self>, String> {
        let variables = M::variables();
        check_table(variables).map_err(|e| format!("the variable table is invalid: {e}"))?;
        let mut model = M::instantiate(&context)?;
        if let Some(starts) = &resource_starts {
            starts.apply(&mut model, variables);
        }
        let largest = variables
            .iter()
            .map(|v| v.value_reference)
            .max()
            .unwrap_or(0) as usize;
        let mut by_value_reference = vec![usize::MAX; largest + 1];
        for (index, variable) in variables.iter().enumerate() {
            by_value_reference[variable.value_reference as usize] = index;
        }
        Ok(Box::new(Instance {
            header: Self::header(),
            state: State::Instantiated,
            logger,
            context,
            resource_starts,
            model,
            by_value_reference,
            clamp_warned: vec![false; variables.len()],
            returned_strings: Vec::new(),
            start_time_s: 0.0,
            stop_time_s: None,
            time_s: 0.0,
            steps_taken: 0,
            step_size_s: 0.0,
            terminated_by_model: false,
            saved_states: Vec::new(),
        }))
    }

    /// The model, for tests of a shim.
    pub fn model(&self) -> &M {
        &self.model
    }

    fn variable(
        &self,
        value_reference: u32,
        wanted: BaseType,
    ) -> Result<(usize, &'static Variable<M>), CallError> {
        let index = self
            .by_value_reference
            .get(value_reference as usize)
            .copied()
            .filter(|&i| i != usize::MAX)
            .ok_or_else(|| Refused(format!("unknown value reference {value_reference}")))?;
        let variable = &M::variables()[index];
        if variable.base_type() != wanted {
            return Err(Refused(format!(
                "value reference {value_reference} is `{}`, a {} variable, not a {}",
                variable.name,
                variable.base_type().name(),
                wanted.name()
            )));
        }
        Ok((index, variable))
    }

    /// May the master write this variable in the current state? (FMI 2.0 section 4.2.4 and the
    /// `causality`/`variability` rules of section 2.2.7.)
    fn check_settable(&self, variable: &Variable<M>) -> Result<(), CallError> {
        let allowed = match variable.causality {
            Causality::Input => true,
            Causality::Parameter => match self.state {
                State::Instantiated | State::InitializationMode | State::InitializationRefused => {
                    true
                }
                _ => variable.variability == Variability::Tunable,
            },
            Causality::Output | Causality::CalculatedParameter | Causality::Local => {
                return Err(Refused(format!(
                    "`{}` is read-only (causality {})",
                    variable.name,
                    variable.causality.as_xml()
                )));
            }
        };
        if allowed {
            Ok(())
        } else {
            Err(Refused(format!(
                "`{}` is a {} parameter and cannot be set after initialization",
                variable.name,
                variable.variability.as_xml()
            )))
        }
    }

    fn reset(&mut self) -> Result<(), CallError> {
        let mut model = M::instantiate(&self.context).map_err(CallError::Failed)?;
        if let Some(starts) = &self.resource_starts {
            starts.apply(&mut model, M::variables());
        }
        self.model = model;
        self.state = State::Instantiated;
        self.clamp_warned.iter_mut().for_each(|w| *w = false);
        self.returned_strings.clear();
        self.start_time_s = 0.0;
        self.stop_time_s = None;
        self.time_s = 0.0;
        self.steps_taken = 0;
        self.step_size_s = 0.0;
        self.terminated_by_model = false;
        Ok(())
    }

    /// The key tokens of this instance carry: derived from its address, so another instance's tokens and
    /// made-up values are refused.
    fn token_key(&self) -> usize {
        ((self as *const Self as usize) >> 4) & 0x0000_FFFF_FFFF_FFFF
    }

    fn token(&self, slot: usize) -> sys::fmi2FMUstate {
        ((self.token_key() << 16) | (slot + 1)) as sys::fmi2FMUstate
    }

    /// The slot a token names, if it is one of this instance's live states.
    fn slot_of(&self, token: sys::fmi2FMUstate) -> Result<usize, CallError> {
        let value = token as usize;
        let slot = (value & 0xFFFF).wrapping_sub(1);
        if token.is_null()
            || value >> 16 != self.token_key()
            || self.saved_states.get(slot).is_none_or(Option::is_none)
        {
            return Err(Refused(format!(
                "FMUstate {token:p} is not a live state of this instance"
            )));
        }
        Ok(slot)
    }

    /// The whole instance (but the logger) as a serialized FMU state.
    fn save(&self) -> Result<Vec<u8>, CallError> {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canGetAndSetFMUstate is false)".to_string(),
            ));
        }
        let mut model_bytes = Vec::new();
        self.model.save_state(&mut model_bytes).map_err(Refused)?;
        let saved = crate::fmu_state::Saved {
            state: self.state,
            start_time_s: self.start_time_s,
            stop_time_s: self.stop_time_s,
            time_s: self.time_s,
            steps_taken: self.steps_taken,
            step_size_s: self.step_size_s,
            terminated_by_model: self.terminated_by_model,
            clamp_warned: self.clamp_warned.clone(),
        };
        crate::fmu_state::encode(&saved, &crate::description::guid::<M>(), &model_bytes)
            .map_err(Refused)
    }

    /// Checks a serialized state in full without changing anything: the layer's part decoded (format, GUID,
    /// checksum) and consistent (times in order, the step count matching the time, the model's step size),
    /// and the model's part loaded into a fresh model whose every variable is finite and within its declared
    /// range. Gives the decoded layer part and that model.
    fn check_state<'a>(
        &self,
        bytes: &'a [u8],
    ) -> Result<(crate::fmu_state::Decoded<'a>, M), CallError> {
        let decoded = crate::fmu_state::decode(
            bytes,
            &crate::description::guid::<M>(),
            M::variables().len(),
        )
        .map_err(Refused)?;
        check_layer_part(&decoded).map_err(|e| Refused(format!("the state's {e}")))?;
        let mut model = M::instantiate(&self.context).map_err(Refused)?;
        model.load_state(decoded.model_bytes).map_err(Refused)?;
        if is_initialized(decoded.state) && model.step_size_s() != decoded.step_size_s {
            return Err(Refused(format!(
                "the state's step size {} s is not its model's {} s",
                decoded.step_size_s,
                model.step_size_s()
            )));
        }
        check_values(&model).map_err(|e| Refused(format!("the state's {e}")))?;
        Ok((decoded, model))
    }

    /// Restores a serialized state; on any error the instance is unchanged.
    fn restore(&mut self, bytes: &[u8]) -> Result<(), CallError> {
        let (decoded, model) = self.check_state(bytes)?;
        self.model = model;
        self.state = decoded.state;
        self.start_time_s = decoded.start_time_s;
        self.stop_time_s = decoded.stop_time_s;
        self.time_s = decoded.time_s;
        self.steps_taken = decoded.steps_taken;
        self.step_size_s = decoded.step_size_s;
        self.terminated_by_model = decoded.terminated_by_model;
        self.clamp_warned = decoded.clamp_warned;
        Ok(())
    }

    /// Keeps `bytes` as a state and gives its token (in `reuse`'s slot when that is a live state).
    fn keep_state(
        &mut self,
        bytes: Vec<u8>,
        reuse: sys::fmi2FMUstate,
    ) -> Result<sys::fmi2FMUstate, CallError> {
        if let Ok(slot) = self.slot_of(reuse) {
            self.saved_states[slot] = Some(bytes);
            return Ok(reuse);
        }
        let slot = match self.saved_states.iter().position(Option::is_none) {
            Some(free) => free,
            None if self.saved_states.len() < MAX_SAVED_STATES => {
                self.saved_states.push(None);
                self.saved_states.len() - 1
            }
            None => {
                return Err(Refused(format!(
                "{MAX_SAVED_STATES} FMU states are kept already: free some with fmi2FreeFMUstate"
            )))
            }
        };
        self.saved_states[slot] = Some(bytes);
        Ok(self.token(slot))
    }

    /// Runs the fixed steps that fall into `[time_s, end_s]`.
    fn advance_to(&mut self, end_s: f64) -> Result<(), CallError> {
        let elapsed_steps = (end_s - self.start_time_s) / self.step_size_s;
        let nearest = elapsed_steps.round();
        // A communication point within the master's rounding of a step boundary is on it: a master that adds
        // 10 ms up for 24 h drifts by microseconds, which must not lose (or add) a step. The snap stays well
        // below a step, so it never merges two boundaries.
        let snap_steps =
            (1e-9 * end_s.abs().max(1.0) / self.step_size_s).clamp(STEP_BOUNDARY_TOLERANCE, 0.1);
        let target = if (elapsed_steps - nearest).abs() <= snap_steps {
            nearest
        } else {
            match M::TIMING {
                StepTiming::CompleteSteps => elapsed_steps.floor(),
                StepTiming::SampleInstants => elapsed_steps.ceil(),
            }
        };
        // Never step backwards, whatever the rounding.
        let target = if target > 0.0 { target as u64 } else { 0 };
        let steps = target.saturating_sub(self.steps_taken);
        if steps > MAX_STEPS_PER_CALL {
            // A fixed-step model would otherwise run for hours on one call (found by the fuzzer): refuse it
            // before stepping, so the master can split the interval.
            return Err(Refused(format!(
                "a step to {end_s} s needs {steps} internal steps of {} s; more than {MAX_STEPS_PER_CALL} in one \
                 fmi2DoStep is refused (use shorter communication steps)",
                self.step_size_s
            )));
        }
        while self.steps_taken < target {
            // Messages of this step carry the instant its outputs hold: a physical step's end, a sample's
            // instant.
            let instant = match M::TIMING {
                StepTiming::CompleteSteps => self.steps_taken + 1,
                StepTiming::SampleInstants => self.steps_taken,
            };
            self.logger
                .set_time_s(self.start_time_s + instant as f64 * self.step_size_s);
            let log = Log {
                logger: &self.logger,
            };
            match self.model.step(&log) {
                Ok(()) => self.steps_taken += 1,
                Err(StepError::Discard(message)) => {
                    self.terminated_by_model = true;
                    self.state = State::StepFailed;
                    self.time_s = self.start_time_s + self.steps_taken as f64 * self.step_size_s;
                    self.logger.set_time_s(self.time_s);
                    return Err(CallError::Discard(message));
                }
                Err(StepError::Error(message)) => {
                    // The step did not complete: its message is about where the model stopped.
                    self.logger
                        .set_time_s(self.start_time_s + self.steps_taken as f64 * self.step_size_s);
                    return Err(CallError::Failed(message));
                }
            }
        }
        self.time_s = end_s;
        Ok(())
    }
}

/// Whether an instance in `state` has been initialized (its step size and step count mean something).
fn is_initialized(state: State) -> bool {
    !matches!(
        state,
        State::Instantiated | State::InitializationMode | State::InitializationRefused
    )
}

/// The instance behind `c`, if it is a live instance of `M` made by this library: null, a component of
/// another model or another library of this layer, a freed instance (in the common case) and memory whose
/// first bytes are no header are all refused, and nothing behind the header is read for them.
///
/// # Safety
/// `c` must be null or point at readable memory at least as large as a [`Header`] (what any component an
/// FMU of this layer returned from `fmi2Instantiate` is, whatever its model); beyond that the header
/// decides.
unsafe fn instance_ptr<M: SlaveModel>(c: sys::fmi2Component) -> Option<*mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: non-null and readable for a header by the caller's contract; `read_unaligned` because a
    // foreign pointer need not be aligned for one.
    let header = unsafe { c.cast::<Header>().read_unaligned() };
    (header == Instance::<M>::header()).then_some(c.cast::<Instance<M>>())
}

/// The instance behind `c` as a reference, if it is one of ours.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); when it is a live instance of `M`,
/// no other reference to it may exist (FMI forbids concurrent calls on one instance).
unsafe fn instance_ref<'a, M: SlaveModel>(c: sys::fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: forwarded caller contract; `instance_ptr` gives only live instances of `M`, unaliased by the
    // caller's contract.
    unsafe { instance_ptr::<M>(c).map(|pointer| &mut *pointer) }
}

/// Runs one FMI function's body on the instance: refuses a null or foreign pointer, checks the
/// allowed-call table, catches panics (a panic becomes a logged `fmi2Fatal`, never an abort of the
/// master), and turns a `CallError` into a logged status.
///
/// A null or foreign pointer gets `fmi2Error` without a log line: the only logger is an instance's own, and
/// a foreign instance's (the master's callback for another component, perhaps in use on another thread, laid
/// out by another model) is not this call's to read or call.
fn run<M: SlaveModel>(
    instance: Option<&mut Instance<M>>,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> Result<sys::fmi2Status, CallError>,
) -> sys::fmi2Status {
    let Some(instance) = instance else {
        return sys::fmi2Status_fmi2Error;
    };
    instance.logger.set_time_s(instance.time_s);
    if !function.allowed_in(instance.state) {
        instance.logger.error(&format!(
            "{}: illegal call sequence: not allowed in state {}",
            function.name(),
            instance.state.name()
        ));
        return sys::fmi2Status_fmi2Error;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut *instance)));
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(Refused(message))) => {
            instance
                .logger
                .error(&format!("{}: {message}", function.name()));
            sys::fmi2Status_fmi2Error
        }
        Ok(Err(CallError::Failed(message))) => {
            instance.state = State::Error;
            instance
                .logger
                .error(&format!("{}: {message}", function.name()));
            sys::fmi2Status_fmi2Error
        }
        Ok(Err(CallError::Discard(message))) => {
            instance
                .logger
                .warning_with(|| format!("{}: {message}", function.name()));
            sys::fmi2Status_fmi2Discard
        }
        Err(panic) => {
            instance.state = State::Fatal;
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            instance.logger.fatal(&format!(
                "{}: internal error (panic: {what}); the instance can only be freed",
                function.name()
            ));
            sys::fmi2Status_fmi2Fatal
        }
    }
}
