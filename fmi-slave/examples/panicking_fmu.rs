//! Test fixture, never shipped: an FMU library whose `fmi2DoStep` panics at a chosen step, so that
//! `tests/panic_in_library.rs` checks on each platform's build (Linux .so, Windows DLL under Wine) that a panic
//! inside an FMU's library becomes `fmi2Fatal` and is not an abort of the host.

include!("../tests/support/panicking_model.rs");

fmi_slave::export_fmi2_cosimulation!(Panicking);
