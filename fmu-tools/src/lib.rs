//! `fmu-tools`: the command line of this workspace over [`fmi_host`] (the master) and [`drive_metrics`].
//!
//! [`package`] builds the workspace's FMUs into `.fmu` archives; [`info`] describes any FMU; [`scenario`] reads a
//! scenario file (FMUs, parameters, drive cycle, faults) into a co-simulation of the master; [`suite`] runs every
//! scenario with every driver controller and writes [`report`]s and plots; [`simulate`] runs any one FMU as
//! `fmpy simulate` and fmusim do; [`ident`] identifies the simplified vehicle from the reference truck;
//! [`calibrate`] calibrates the driver to any vehicle FMU (the `driver-calibration` crate); [`bench`] and
//! [`soak`] time and stress the FMUs.

pub mod bench;
pub mod calibrate;
pub mod golden;
pub mod ident;
pub mod info;
pub mod machine;
pub mod package;
pub mod platforms;
pub mod report;
pub mod scenario;
pub mod simulate;
pub mod soak;
pub mod ssp;
pub mod suite;
