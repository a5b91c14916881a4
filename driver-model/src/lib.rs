//! The human-like longitudinal driver in plain Rust, free of FMI types.
//!
//! The controllers ([`controllers`]: one module each behind one [`Controller`] trait, listed once, from which
//! [`ControllerKind::ALL`] and everything that enumerates them are generated), after D. Forsberg, *Enhanced
//! Driver in Full Vehicle HIL-Simulator* (Linköping 2015):
//! - [`ControllerKind::Pid`], the thesis's PID driver (ch. 4): a gas PID and a brake PID with the derivative on
//!   the measurement and conditional integration, the pedal filter, the lock and the gear stimuli;
//! - [`ControllerKind::PiFeedForward`], the "internal driver" it was compared with (section 2.4): a PI plus a
//!   feed-forward through an inverse vehicle model;
//! - [`ControllerKind::Mpc`], the thesis's MPC driver (ch. 5): model predictive control on the identified
//!   vehicle model (the simplified vehicle's model file) with a Kalman observer and an integrating
//!   disturbance, a gas-only and a brake-only quadratic program solved by Clarabel each sample ([`mpc`]). It
//!   needs the model: build it with [`Driver::with_prediction_model`].
//!
//! Whatever the controller, its pedal request goes through one final stage, [`human_limits::HumanLimits`], which
//! makes the human limits hold by construction: at most one pedal above 0, at least `foot_transfer_time`
//! between one pedal reaching 0 and the other rising, and the press and release rates. The driver perceives
//! everything (desired speed and its preview, speed, gear, engine speed) `reaction_time` late. For the PI + FF
//! with `human_limits` off (the thesis's internal driver) only "at most one pedal above 0" remains: it picks the
//! pedal by the sign of its demand and steps it.
//!
//! The preview makes up for the driver's lateness: the driver aims at the desired speed `reference_lead` ahead
//! of now. Since its view of the preview is itself a reaction time old, it reads the preview
//! `reaction_time + reference_lead` ahead of what it perceives; for a speed trace fixed in advance that is
//! exactly the desired speed `reference_lead` ahead of the present. The feedback (speed, gear) stays late.
//!
//! Settings ([`DriverSettings`]): the [`settings::CommonSettings`] and one struct per controller, each with its
//! parameter table ([`parameters`]), from which validation, the FMU's parameters and the docs' tables come.
//!
//! [`Driver::sample`] runs once per driver sample time and allocates nothing (the MPC's Clarabel solver keeps
//! timers of its own that do, see [`mpc`]); everything is deterministic.
#![forbid(unsafe_code)]

pub mod controllers;
mod driver;
pub mod gear_stimuli;
pub mod human_limits;
pub mod io;
pub mod parameters;
pub mod pedal_filter;
pub mod perception;
pub mod pid;
pub mod ratio;
pub mod reference_shaping;
pub mod settings;

pub use controllers::{
    mpc, pi_ff, pid_driver, BuildContext, Controller, ControllerKind, ControllerSettings,
    DriverSettings, Sample, Variant, VariantValue,
};
pub use driver::{Driver, DriverState};
pub use human_limits::{Pedal, PedalRequest};
pub use io::{input_ranges, ActivePedal, DriverInputs, DriverOutputs, InputRange, PREVIEW_POINTS};
pub use mpc::MpcStats;
pub use parameters::{Parameter, ParameterKind, SettingsError, SettingsHost, SettingsProblem};
pub use settings::{all_parameters, CommonSettings};
pub use vehicle_ident::IdentifiedModel;
