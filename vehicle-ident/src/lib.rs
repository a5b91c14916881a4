//! The identified vehicle model and the tools that identify it, free of FMI types.
//!
//! - [`identified`]: the model file, the one serde type that carries the time-varying linear model of thesis
//!   section 3.1.3 from the identification to the models that run it (the simplified vehicle, the MPC driver);
//! - [`gear_selector`]: thesis Algorithm 1 for any gearbox, which the reference truck, the simplified vehicle
//!   and the MPC's forecast of the shifts share;
//! - [`arx`], [`state_space`], [`fit`]: ARX models by least squares, their state-space realisations and
//!   MATLAB `compare`'s fit of a simulation.
#![forbid(unsafe_code)]

pub mod arx;
pub mod fit;
pub mod gear_selector;
pub mod identified;
pub mod resample;
pub mod state_space;

use std::fmt;

pub use gear_selector::GearSelector;
pub use identified::{
    calibration_model, model_file_path, model_file_path_or, GearScaling, IdentifiedModel,
    ModelFileError, CALIBRATED_MODEL_FILE, CALIBRATION_FILE, SHIPPED_MODEL_FILE,
};

/// Why a model cannot be fitted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum IdentError {
    /// The model orders do not make a model.
    Orders(String),
    /// The data cannot give the model.
    Data(String),
}

impl fmt::Display for IdentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Orders(message) => write!(f, "model orders: {message}"),
            Self::Data(message) => write!(f, "identification data: {message}"),
        }
    }
}

impl std::error::Error for IdentError {}
