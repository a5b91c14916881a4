//! A byte-driven interpreter of FMI call sequences, for the libFuzzer targets (`tests/fuzz`) and for the
//! corpus regression tests that replay their findings on the stable toolchain. Each input is a sequence of
//! calls with arguments taken from the bytes: any function, in any state, with real or unknown value
//! references, NaN and infinite values, null pointers and odd lengths. The property checked is the layer's
//! promise: no call panics (a panic caught inside would come back as `fmi2Fatal`, which fails here), every
//! status is a valid `fmi2Status`, and outputs read in a good state are finite.

use std::ffi::{c_char, CStr, CString};
use std::ptr;

use crate::instance as api;
use crate::model::SlaveModel;
use crate::sys;
use crate::variables::{Accessor, Causality};

/// Reads the fuzzer's bytes as small typed values; an exhausted input reads zeros.
struct Bytes<'a> {
    data: &'a [u8],
}

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&first, rest)) => {
                self.data = rest;
                first
            }
            None => 0,
        }
    }

    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }

    /// A value a master might send: ordinary magnitudes most of the time, the edge cases often enough.
    fn real(&mut self) -> f64 {
        match self.byte() % 8 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => f64::from_bits(u64::from(self.u32()) << 32 | u64::from(self.u32())),
            4 => -f64::from(self.byte()),
            _ => f64::from(self.byte()) * 0.5,
        }
    }

    fn integer(&mut self) -> i32 {
        match self.byte() % 4 {
            0 => self.u32() as i32,
            _ => i32::from(self.byte() % 16) - 2,
        }
    }
}

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;

fn check(status: sys::fmi2Status, what: &str) {
    assert!(
        status <= sys::fmi2Status_fmi2Error,
        "{what} returned {status}: fmi2Fatal means a panic was caught inside the FMU"
    );
}

/// Sets each (value reference, value) of `integers` on `c`, as a configuration that must be accepted.
///
/// # Safety
/// `c` must be a live instance of `M`.
unsafe fn set_integers<M: SlaveModel>(c: sys::fmi2Component, integers: &[(u32, i32)]) {
    for (value_reference, value) in integers {
        // SAFETY: a live instance (the caller's promise), one value reference and one value.
        let status = unsafe { api::set_integer::<M>(c, value_reference, 1, value) };
        assert_eq!(status, OK, "setting integer {value_reference} to {value}");
    }
}

/// Runs `body` on every file in `folder` (a fuzz target's corpus), for replaying it as a regression test on
/// the stable toolchain; gives how many were replayed.
///
/// # Panics
/// When the folder cannot be read or holds no file, or when `body` panics.
pub fn replay_corpus(folder: &std::path::Path, body: impl Fn(&[u8])) -> usize {
    let entries = match std::fs::read_dir(folder) {
        Ok(entries) => entries,
        Err(e) => panic!("the corpus folder {}: {e}", folder.display()),
    };
    let mut replayed = 0;
    for entry in entries {
        let path = match entry {
            Ok(entry) => entry.path(),
            Err(e) => panic!("the corpus folder {}: {e}", folder.display()),
        };
        if path.is_file() {
            match std::fs::read(&path) {
                Ok(data) => body(&data),
                Err(e) => panic!("{}: {e}", path.display()),
            }
            replayed += 1;
        }
    }
    assert!(replayed > 0, "the corpus in {} is empty", folder.display());
    replayed
}

/// `count` pseudo-random inputs of up to `max_len` bytes, always the same (xorshift64*, fixed seed), so that a
/// failure reproduces.
pub fn pseudo_random_inputs(count: usize, max_len: usize) -> Vec<Vec<u8>> {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    (0..count)
        .map(|_| {
            let length = (next() % max_len.max(1) as u64) as usize;
            (0..length).map(|_| (next() >> 56) as u8).collect()
        })
        .collect()
}

/// Runs the call sequence the bytes describe on fresh instances of `M` and checks the layer's promise.
///
/// # Panics
/// When the promise is broken: that is what the fuzzer looks for.
pub fn run<M: SlaveModel>(data: &[u8]) {
    run_with::<M>(data, None, &[]);
}

/// [`run`] with instances given `resource_location` (an `fmuResourceLocation` URI), so that a model that reads
/// its resources (the driver's MPC its prediction model) can be initialized and stepped, and with the Integer
/// (or enumeration) variables `integers` (value reference, value) set on each new instance, so that the
/// sequence runs a configuration random values would seldom reach (the driver's MPC).
///
/// # Panics
/// When the promise is broken.
pub fn run_with<M: SlaveModel>(
    data: &[u8],
    resource_location: Option<&CStr>,
    integers: &[(u32, i32)],
) {
    let mut session = Session::<M>::start(data, resource_location, integers);
    let mut steps = 0;
    while !session.bytes.is_empty() && steps < 2000 {
        steps += 1;
        let status = session.one_call();
        check(status, "a call");
    }
    session.check_outputs_and_free();
}

/// The arguments one call takes from the bytes before its own: two value references, a count and a null flag.
struct CallArguments {
    refs: [u32; 2],
    count: usize,
    null: bool,
}

/// One fuzzed instance of `M` and what its calls need: the bytes, the callbacks, the names and the time the
/// master is at.
struct Session<'a, M: SlaveModel> {
    bytes: Bytes<'a>,
    c: sys::fmi2Component,
    time_s: f64,
    value_references: Vec<u32>,
    functions: sys::fmi2CallbackFunctions,
    name: CString,
    guid: CString,
    resources: *const c_char,
    integers: &'a [(u32, i32)],
    model: std::marker::PhantomData<M>,
}

impl<'a, M: SlaveModel> Session<'a, M> {
    /// A fresh instance with the right GUID and the `integers` set.
    fn start(
        data: &'a [u8],
        resource_location: Option<&'a CStr>,
        integers: &'a [(u32, i32)],
    ) -> Self {
        let mut session = Self {
            bytes: Bytes { data },
            c: ptr::null_mut(),
            time_s: 0.0,
            value_references: M::variables().iter().map(|v| v.value_reference).collect(),
            functions: sys::fmi2CallbackFunctions {
                logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: ptr::null_mut(),
            },
            name: CString::new("fuzz %s %n").unwrap_or_default(),
            guid: CString::new(crate::description::guid::<M>()).unwrap_or_default(),
            resources: resource_location.map_or(ptr::null(), CStr::as_ptr),
            integers,
            model: std::marker::PhantomData,
        };
        session.instantiate(1);
        session
    }

    /// Instantiates (again) with the right GUID and sets the configuration.
    fn instantiate(&mut self, logging_on: i32) {
        // SAFETY: valid strings and callbacks that outlive the instance.
        self.c = unsafe {
            api::instantiate::<M>(
                self.name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                self.guid.as_ptr(),
                self.resources,
                &self.functions,
                0,
                logging_on,
            )
        };
        assert!(!self.c.is_null(), "instantiate with the right GUID");
        // SAFETY: a live instance.
        unsafe { set_integers::<M>(self.c, self.integers) };
        self.time_s = 0.0;
    }

    /// A value reference: mostly real ones, sometimes anything.
    fn value_reference(&mut self) -> u32 {
        if self.bytes.byte().is_multiple_of(8) {
            self.bytes.u32()
        } else {
            self.value_references[usize::from(self.bytes.byte()) % self.value_references.len()]
        }
    }

    /// One call, chosen and filled in by the next bytes.
    fn one_call(&mut self) -> sys::fmi2Status {
        let op = self.bytes.byte() % 20;
        let vr_a = self.value_reference();
        let vr_b = self.value_reference();
        let arguments = CallArguments {
            refs: [vr_a, vr_b],
            count: usize::from(self.bytes.byte() % 3),
            null: self.bytes.byte().is_multiple_of(16),
        };
        match op {
            0..=5 | 14 | 15 => self.life_cycle_call(op),
            6..=13 => self.value_call(op, &arguments),
            16 | 17 => self.logging_or_status_call(op, &arguments),
            18 => self.wrong_instance(),
            _ => {
                // Free and start over, as a master that restarts would.
                // SAFETY: the live instance, freed once and replaced.
                unsafe { api::free_instance::<M>(self.c) };
                let logging_on = i32::from(self.bytes.byte() % 2);
                self.instantiate(logging_on);
                OK
            }
        }
    }

    /// Set-up, initialization, steps, terminate and reset.
    fn life_cycle_call(&mut self, op: u8) -> sys::fmi2Status {
        let (c, time_s) = (self.c, self.time_s);
        let bytes = &mut self.bytes;
        // SAFETY: `c` is a live instance.
        unsafe {
            match op {
                0 => api::setup_experiment::<M>(
                    c,
                    0,
                    0.0,
                    time_s,
                    i32::from(bytes.byte() % 2),
                    bytes.real(),
                ),
                1 => api::enter_initialization_mode::<M>(c),
                2 => api::exit_initialization_mode::<M>(c),
                3..=5 => {
                    let h = if bytes.byte().is_multiple_of(4) {
                        bytes.real()
                    } else {
                        0.0125 * f64::from(1 + bytes.byte() % 8)
                    };
                    let t = if bytes.byte().is_multiple_of(8) {
                        bytes.real()
                    } else {
                        time_s
                    };
                    let status = api::do_step::<M>(c, t, h, 1);
                    if status == OK {
                        self.time_s = t + h;
                    }
                    status
                }
                14 => api::terminate::<M>(c),
                _ => {
                    let status = api::reset::<M>(c);
                    if status == OK {
                        self.time_s = 0.0;
                    }
                    status
                }
            }
        }
    }

    /// `fmi2Get*` and `fmi2Set*` of every type.
    fn value_call(&mut self, op: u8, arguments: &CallArguments) -> sys::fmi2Status {
        let CallArguments { refs, count, null } = *arguments;
        let (c, bytes) = (self.c, &mut self.bytes);
        // SAFETY: `c` is a live instance; arrays hold at least `count` elements or are null, which the
        // layer must refuse.
        unsafe {
            match op {
                6 => {
                    let mut out = [0.0; 2];
                    let status = api::get_real::<M>(
                        c,
                        if null { ptr::null() } else { refs.as_ptr() },
                        count,
                        out.as_mut_ptr(),
                    );
                    if status == OK {
                        assert!(
                            out[..count].iter().all(|v| v.is_finite()),
                            "a Real read back as {out:?}"
                        );
                    }
                    status
                }
                7 => {
                    let values = [bytes.real(), bytes.real()];
                    api::set_real::<M>(
                        c,
                        refs.as_ptr(),
                        count,
                        if null { ptr::null() } else { values.as_ptr() },
                    )
                }
                8 => {
                    let mut out = [0; 2];
                    api::get_integer::<M>(c, refs.as_ptr(), count, out.as_mut_ptr())
                }
                9 => {
                    let values = [bytes.integer(), bytes.integer()];
                    api::set_integer::<M>(c, refs.as_ptr(), count, values.as_ptr())
                }
                10 => {
                    let mut out = [0; 2];
                    api::get_boolean::<M>(c, refs.as_ptr(), count, out.as_mut_ptr())
                }
                11 => {
                    let values = [i32::from(bytes.byte()), i32::from(bytes.byte())];
                    api::set_boolean::<M>(c, refs.as_ptr(), count, values.as_ptr())
                }
                12 => {
                    let mut out: [sys::fmi2String; 2] = [ptr::null(); 2];
                    api::get_string::<M>(c, refs.as_ptr(), count, out.as_mut_ptr())
                }
                _ => {
                    let strings: Vec<CString> = (0..2)
                        .map(|_| {
                            CString::new(vec![
                                b'a' + bytes.byte() % 26;
                                usize::from(bytes.byte() % 40)
                            ])
                            .unwrap_or_default()
                        })
                        .collect();
                    let pointers: [*const c_char; 2] = [
                        strings[0].as_ptr(),
                        if null {
                            ptr::null()
                        } else {
                            strings[1].as_ptr()
                        },
                    ];
                    api::set_string::<M>(c, refs.as_ptr(), count, pointers.as_ptr())
                }
            }
        }
    }

    /// `fmi2SetDebugLogging` and the status queries.
    fn logging_or_status_call(&mut self, op: u8, arguments: &CallArguments) -> sys::fmi2Status {
        let CallArguments { count, null, .. } = *arguments;
        let (c, bytes) = (self.c, &mut self.bytes);
        // SAFETY: `c` is a live instance; the names array holds two entries or is null.
        unsafe {
            if op == 16 {
                let names = [c"logEvents".as_ptr(), c"logBogus".as_ptr()];
                api::set_debug_logging::<M>(
                    c,
                    i32::from(bytes.byte() % 2),
                    count,
                    if null { ptr::null() } else { names.as_ptr() },
                )
            } else {
                let mut real = 0.0;
                let mut boolean = 0;
                let kind = u32::from(bytes.byte() % 5);
                check(
                    api::get_real_status::<M>(c, kind, &mut real),
                    "fmi2GetRealStatus",
                );
                api::get_boolean_status::<M>(c, kind, &mut boolean)
            }
        }
    }

    /// A second instance with a wrong GUID or model exchange: refused, and the first unharmed.
    fn wrong_instance(&mut self) -> sys::fmi2Status {
        let kind = if self.bytes.byte().is_multiple_of(2) {
            sys::fmi2Type_fmi2ModelExchange
        } else {
            sys::fmi2Type_fmi2CoSimulation
        };
        let bad_guid = c"{not-the-guid}";
        // SAFETY: valid strings and callbacks.
        let other = unsafe {
            api::instantiate::<M>(
                self.name.as_ptr(),
                kind,
                bad_guid.as_ptr(),
                ptr::null(),
                &self.functions,
                0,
                0,
            )
        };
        assert!(
            other.is_null(),
            "a wrong GUID or model exchange must be refused"
        );
        OK
    }

    /// Whatever happened, every output is readable and finite if the instance got as far as stepping; then the
    /// instance is freed.
    fn check_outputs_and_free(self) {
        for variable in M::variables()
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            if let Accessor::Real { .. } = variable.access {
                let mut value = 0.0;
                // SAFETY: a live instance, one value reference, one output slot.
                let status =
                    unsafe { api::get_real::<M>(self.c, &variable.value_reference, 1, &mut value) };
                check(status, "fmi2GetReal at the end");
                if status == OK {
                    assert!(value.is_finite(), "`{}` = {value}", variable.name);
                }
            }
        }
        // SAFETY: the live instance, freed once.
        unsafe { api::free_instance::<M>(self.c) };
    }
}

/// The bits of every Real output of `c`, in table order.
///
/// # Safety
/// `c` must be a live instance of `M`.
unsafe fn real_outputs<M: SlaveModel>(c: sys::fmi2Component) -> Vec<u64> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.access, Accessor::Real { .. }))
        .map(|variable| {
            let mut value = 0.0;
            // SAFETY: a live instance (the caller's promise), one value reference, one output slot.
            unsafe { api::get_real::<M>(c, &variable.value_reference, 1, &mut value) };
            value.to_bits()
        })
        .collect()
}

/// Feeds a byte string, random or a mutated real state, to `fmi2DeSerializeFMUstate` of a running `M`:
/// it must be refused with `fmi2Error` or, when accepted, restore a state the instance can step on from
/// without a panic and with finite outputs. The first byte picks the mode: even, the rest is the state; odd,
/// the rest mutates a real state (position, xor mask triples), and with bit 1 set the checksum is then
/// recomputed, so that the mutation reaches the decoders and the models' validation instead of being caught
/// by the checksum. A state the instance accepted must also restore with `fmi2SetFMUstate`, and one it
/// refused must leave it as it was (its outputs unchanged).
///
/// # Panics
/// When that promise is broken.
pub fn run_state<M: SlaveModel>(data: &[u8]) {
    run_state_with::<M>(data, None, &[]);
}

/// [`run_state`] with instances given `resource_location` and the Integer (or enumeration) variables
/// `integers` (value reference, value) set before initialization: the state of a model in another
/// configuration (the driver's MPC) is fuzzed alike.
///
/// # Panics
/// When the promise is broken.
pub fn run_state_with<M: SlaveModel>(
    data: &[u8],
    resource_location: Option<&CStr>,
    integers: &[(u32, i32)],
) {
    if !M::SUPPORTS_FMU_STATE {
        return;
    }
    let functions = sys::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    };
    let guid = CString::new(crate::description::guid::<M>()).unwrap_or_default();
    // SAFETY: valid strings and callbacks that outlive the instance; every later call gets live pointers.
    unsafe {
        let c = api::instantiate::<M>(
            c"state".as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            resource_location.map_or(ptr::null(), CStr::as_ptr),
            &functions,
            0,
            0,
        );
        assert!(!c.is_null());
        set_integers::<M>(c, integers);
        // The configuration must initialize and run: a state fuzz of a model that never started tests nothing.
        assert_eq!(
            api::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0),
            OK,
            "setup"
        );
        assert_eq!(api::enter_initialization_mode::<M>(c), OK, "enter");
        assert_eq!(api::exit_initialization_mode::<M>(c), OK, "exit");
        let mut t = 0.0;
        for _ in 0..20 {
            assert_eq!(api::do_step::<M>(c, t, 0.05, 1), OK, "step");
            t += 0.05;
        }
        let mut state: sys::fmi2FMUstate = ptr::null_mut();
        assert_eq!(api::get_fmu_state::<M>(c, &mut state), OK);
        let mut size = 0;
        assert_eq!(api::serialized_fmu_state_size::<M>(c, state, &mut size), OK);
        let mut valid = vec![0u8; size];
        assert_eq!(
            api::serialize_fmu_state::<M>(c, state, valid.as_mut_ptr().cast(), size),
            OK
        );

        let bytes: Vec<u8> = match data.split_first() {
            Some((&mode, rest)) if mode % 2 == 0 => rest.to_vec(),
            Some((&mode, rest)) => {
                // Mutate the valid state at the positions the input names (triples: position, xor mask).
                let mut bytes = valid.clone();
                for triple in rest.chunks(3) {
                    if let [high, low, mask] = *triple {
                        let at = (usize::from(high) << 8 | usize::from(low)) % bytes.len().max(1);
                        bytes[at] ^= mask;
                    }
                }
                if mode & 2 != 0 {
                    crate::fmu_state::reseal(&mut bytes);
                }
                bytes
            }
            None => valid.clone(),
        };
        let outputs_before = real_outputs::<M>(c);
        let mut restored: sys::fmi2FMUstate = ptr::null_mut();
        let status =
            api::deserialize_fmu_state::<M>(c, bytes.as_ptr().cast(), bytes.len(), &mut restored);
        check(status, "fmi2DeSerializeFMUstate");
        if status != OK {
            assert_eq!(
                real_outputs::<M>(c),
                outputs_before,
                "a refused state changed the instance"
            );
        }
        if status == OK {
            assert_eq!(
                api::set_fmu_state::<M>(c, restored),
                OK,
                "a state fmi2DeSerializeFMUstate accepted is refused by fmi2SetFMUstate"
            );
            let mut time = 0.0;
            check(
                api::get_real_status::<M>(c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut time),
                "status",
            );
            for _ in 0..10 {
                let status = api::do_step::<M>(c, time, 0.05, 1);
                check(status, "step after a restore");
                if status != OK {
                    break;
                }
                time += 0.05;
            }
        }
        api::free_instance::<M>(c);
    }
}
