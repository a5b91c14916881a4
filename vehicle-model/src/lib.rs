//! The vehicle models in plain Rust, free of FMI types: the physical reference truck that stands in for the
//! HIL simulator of the thesis (D. Forsberg, *Enhanced Driver in Full Vehicle HIL-Simulator*, 2015).
//!
//! [`ReferenceTruck`] is a longitudinal model of a 4x2 tractor with semi-trailer with defaults from
//! the truck table (`docs/references.md`) ([`TruckParams`] documents each with its source):
//! - [`engine`]: torque from the pedal between the motoring curve (engine braking) and the full-load curve, the
//!   VECTO generic shape scaled to a 9 L or 16 L engine, with a first-order torque build-up;
//! - [`gearbox`]: the 12 Scania GRS900 ratios, shifted by thesis Algorithm 1 ([`vehicle_ident::GearSelector`],
//!   which may skip gears);
//! - [`transmission`]: thesis Algorithm 2 (traction interrupted while the clutch is open, a lockout after each
//!   shift) and the gearbox-stuck-in-neutral fault;
//! - [`launch_clutch`]: pulls away smoothly from rest in 2nd gear and stops without stalling;
//! - [`dynamics`]: rolling resistance, air drag, grade and service brakes, forward only.
//!
//! [`SimplifiedVehicle`] is the thesis's simplified vehicle (section 3.1.3): a time-varying linear system
//! identified from the reference truck (`fmu-tools identify`), read from an [`IdentifiedModel`] file, with the
//! same gear selector and transmission.
//!
//! The model runs at a fixed internal step, keeps time as an integer step count, allocates nothing per step and
//! is deterministic.

#![forbid(unsafe_code)]

pub mod dynamics;
pub mod engine;
pub mod error;
pub mod gearbox;
pub mod launch_clutch;
pub mod params;
pub mod simplified;
pub mod transmission;
pub mod truck;

pub use dynamics::{GRAVITY_MPS2, MAX_ROAD_GRADE};
pub use engine::EngineKind;
pub use error::ParamError;
pub use gearbox::{GEAR_COUNT, GRS900_RATIOS};
pub use params::{ranges, ParamRange, TruckParams};
pub use simplified::{SimplifiedState, SimplifiedVehicle, FINE_STEP_S};
pub use truck::{ReferenceTruck, TruckInputs, TruckOutputs, TruckState};
