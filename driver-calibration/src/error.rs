//! Why a calibration stops, with the exit code the command line gives for it.

use crate::interface::InterfaceError;

/// Why a calibration could not be done. Nothing is written then.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The vehicle FMU could not be opened or loaded.
    #[error("the vehicle FMU: {0}")]
    Fmu(String),
    /// The interface map is refused: it names a variable the FMU does not have, of the wrong causality or
    /// type, in a unit that cannot be converted.
    #[error("interface map refused: {0}")]
    Interface(#[from] InterfaceError),
    /// A connected value never moves in the experiments (a speed that never changes, a gear that never shifts,
    /// a pedal that has no effect): the variable named is not what the map says it is.
    #[error("interface map refused: `{variable}` {message}")]
    NeverMoves {
        /// The FMU variable.
        variable: String,
        /// What the experiments found.
        message: String,
    },
    /// The vehicle did not respond so that a model can be identified (no response to the accelerator, no
    /// braking, ...).
    #[error("the vehicle cannot be identified: {0}")]
    NotIdentifiable(String),
    /// The FMU failed or ended the simulation during an experiment.
    #[error("experiment `{experiment}` failed: {reason}")]
    Experiment {
        /// The experiment.
        experiment: String,
        /// What happened, with the FMU's messages.
        reason: String,
    },
    /// The options do not make a calibration.
    #[error("{0}")]
    Options(String),
    /// The output folder cannot be written.
    #[error("the output folder: {0}")]
    Output(String),
    /// The Dask cluster the tuning runs on cannot be reached or stopped answering (`--dask`).
    #[error("the Dask cluster at {0}")]
    Dask(String),
}

impl CalibrationError {
    /// The exit code of `fmu-tools calibrate` for this error: 2 the interface map is refused, 3 the vehicle
    /// cannot be identified, 4 the FMU failed in an experiment, 1 anything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Interface(_) | Self::NeverMoves { .. } => 2,
            Self::NotIdentifiable(_) => 3,
            Self::Experiment { .. } => 4,
            Self::Fmu(_) | Self::Options(_) | Self::Output(_) | Self::Dask(_) => 1,
        }
    }
}
