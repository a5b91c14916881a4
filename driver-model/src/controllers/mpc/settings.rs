//! The MPC's settings: horizon, moves, weights, the observer's noises and the solver's limit, with their
//! parameter table and the conflicts between them and the driver's common settings.

use serde::{Deserialize, Serialize};

use crate::controllers::ControllerSettings;
use crate::parameters::parameter_table;
use crate::settings::{tidy, Conflicts};
use crate::SettingsProblem;

/// The MPC's settings (its fallback runs with the PID's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MpcSettings {
    /// Prediction horizon \[s\], within the preview's reach.
    pub horizon_s: f64,
    /// Pedal moves over the horizon (move blocking) [-], at most the horizon's driver samples.
    pub control_moves: i32,
    /// Forecast the gear shifts over the horizon with the model file's gear selector; off, the gear
    /// perceived now is held.
    pub shift_forecast: bool,
    /// How far ahead of each predicted instant it reads the desired speed it aims at \[s\].
    pub lead_s: f64,
    /// Weight on the squared speed error against the previewed desired speed [per (m/s)² s].
    pub speed_weight: f64,
    /// The speed error's weight falls along the horizon as exp(-t / this) \[s\].
    pub error_decay_s: f64,
    /// Weight on the squared accelerator position [per (full stroke)² s].
    pub gas_weight: f64,
    /// Weight on the squared brake position [per (full stroke)² s].
    pub brake_weight: f64,
    /// Weight on the squared pedal change from one move to the next [per (full stroke)²].
    pub pedal_change_weight: f64,
    /// The other pedal's program must be cheaper by this much to switch pedals [cost units of the weights].
    pub switch_margin: f64,
    /// Observer: standard deviation of the measured speed's error \[m/s\].
    pub speed_noise_mps: f64,
    /// Observer: standard deviation of the model's error per model sample, as brake pedal [%].
    pub input_noise_pct: f64,
    /// Observer: how fast the integrating disturbance may drift [% per square-root second].
    pub disturbance_noise_pct: f64,
    /// Observer: how fast the gas's gain may drift from the model's, relative [per square-root second].
    pub gain_noise: f64,
    /// Clarabel's iteration limit per quadratic program [-].
    pub max_iterations: i32,
}

impl MpcSettings {
    /// The horizon in whole driver samples of `sample_time_s`, as the MPC plans it.
    pub fn horizon_samples(&self, sample_time_s: f64) -> usize {
        (self.horizon_s / sample_time_s).round() as usize
    }

    /// The pedal moves must fit into the horizon's driver samples.
    pub fn control_moves_conflict(&self, sample_time_s: f64) -> Option<SettingsProblem> {
        let horizon_samples = self.horizon_samples(sample_time_s);
        let moves = usize::try_from(self.control_moves).unwrap_or(0);
        (horizon_samples < moves).then(|| SettingsProblem {
            parameter: "mpc_control_moves",
            message: format!(
                "{moves} moves do not fit into a horizon of {horizon_samples} driver samples \
                 (mpc_horizon / sample_time): use at most {horizon_samples}, or lengthen mpc_horizon"
            ),
        })
    }
}

impl MpcSettings {
    /// The defaults (`docs/driver.md` gives each one's source).
    pub const DEFAULT: Self = Self {
        horizon_s: 4.0,
        control_moves: 8,
        shift_forecast: true,
        lead_s: 0.1,
        speed_weight: 40.0,
        error_decay_s: 1.0,
        gas_weight: 0.01,
        brake_weight: 0.05,
        pedal_change_weight: 2.0,
        switch_margin: 0.02,
        speed_noise_mps: 0.05,
        input_noise_pct: 1.0,
        disturbance_noise_pct: 3.0,
        gain_noise: 0.05,
        max_iterations: 50,
    };
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ControllerSettings for MpcSettings {
    fn own_lead_s(&self) -> Option<f64> {
        Some(self.lead_s)
    }

    fn conflicts(&self, conflicts: &mut Conflicts<'_>) {
        // The MPC needs something to aim at (checked whatever the controller, like every setting).
        if conflicts.in_range(&["mpc_speed_weight", "mpc_gas_weight", "mpc_brake_weight"])
            && self.speed_weight == 0.0
            && self.gas_weight == 0.0
            && self.brake_weight == 0.0
        {
            conflicts.push(SettingsProblem {
                parameter: "mpc_speed_weight",
                message: "mpc_speed_weight, mpc_gas_weight and mpc_brake_weight are all 0: the MPC would have \
                          nothing to aim at"
                    .into(),
            });
        }
        if !conflicts.selected() {
            return;
        }
        if let Some((lateness_s, lateness)) = conflicts.preview_lateness() {
            if conflicts.in_range(&["mpc_horizon", "mpc_lead"]) {
                self.horizon_reach_conflict(conflicts, lateness_s, &lateness);
            }
        }
        let sample_time_s = conflicts.settings().common.sample_time_s;
        if conflicts.in_range(&["sample_time", "mpc_horizon", "mpc_control_moves"]) {
            if let Some(problem) = self.control_moves_conflict(sample_time_s) {
                conflicts.push(problem);
            }
        }
    }
}

impl MpcSettings {
    /// The MPC reads the preview over its horizon after what it perceives (its prediction makes up for the
    /// reaction time): the preview must cover it. Rounding the horizon up to whole model samples may reach past
    /// the last point by less than one model sample: there the last point is held.
    fn horizon_reach_conflict(
        &self,
        conflicts: &mut Conflicts<'_>,
        lateness_s: f64,
        lateness: &str,
    ) {
        let horizon_s = conflicts.settings().common.preview_horizon_s();
        let needed_s = lateness_s + self.horizon_s + self.lead_s;
        if needed_s > horizon_s + 1e-9 {
            let covers = conflicts.preview_covers();
            conflicts.push(SettingsProblem {
                parameter: "mpc_horizon",
                message: format!(
                    "the MPC would read the preview {} s ahead ({lateness}mpc_horizon {} s + mpc_lead \
                     {} s) but {covers}: shorten mpc_horizon or mpc_lead, or raise preview_step",
                    tidy(needed_s),
                    self.horizon_s,
                    self.lead_s
                ),
            });
        }
    }
}

parameter_table!(MpcSettings, mpc, [
        real(horizon_s, "mpc_horizon", 138, 0.5, 10.0, "s",
            "MPC: prediction horizon, {range}; reaction_time + mpc_horizon + mpc_lead within the preview"),
        integer(control_moves, "mpc_control_moves", 139, 1, 30,
            "MPC: pedal moves over the horizon, {range}; at most mpc_horizon / sample_time"),
        boolean(shift_forecast, "mpc_shift_forecast", 140,
            "MPC: forecast the gear shifts over the horizon with the model file's gear selector"),
        real(lead_s, "mpc_lead", 151, 0.0, 1.0, "s",
            "MPC: how far ahead of each predicted instant it reads the desired speed, {range}"),
        real(speed_weight, "mpc_speed_weight", 141, 0.0, 1000.0, "s/m2",
            "MPC: weight on the squared speed error, {range}"),
        real(error_decay_s, "mpc_error_decay", 152, 0.1, 100.0, "s",
            "MPC: the speed error's weight falls along the horizon as exp(-t / this), {range}"),
        real(gas_weight, "mpc_gas_weight", 142, 0.0, 1000.0, "1/s",
            "MPC: weight on the squared accelerator position, {range}"),
        real(brake_weight, "mpc_brake_weight", 143, 0.0, 1000.0, "1/s",
            "MPC: weight on the squared brake position, {range}"),
        real(pedal_change_weight, "mpc_pedal_change_weight", 144, 0.0, 1000.0, "1",
            "MPC: weight on the squared pedal change between moves, {range}"),
        real(switch_margin, "mpc_switch_margin", 145, 0.0, 100.0, "1",
            "MPC: how much cheaper the other pedal's program must be to switch pedals, {range}"),
        real(speed_noise_mps, "mpc_speed_noise", 146, 0.001, 10.0, "m/s",
            "MPC observer: standard deviation of the measured speed's error, {range}"),
        real(input_noise_pct, "mpc_input_noise", 147, 0.0, 100.0, "%",
            "MPC observer: standard deviation of the model's error per model sample, as brake, {range}"),
        real(disturbance_noise_pct, "mpc_disturbance_noise", 148, 0.0, 1000.0, "%",
            "MPC observer: drift of the disturbance (as brake) per square-root second, {range}"),
        real(gain_noise, "mpc_gain_noise", 149, 0.0, 10.0, "1",
            "MPC observer: relative drift of the gas gain per square-root second, {range}"),
        integer(max_iterations, "mpc_max_iterations", 150, 1, 1000,
            "MPC: Clarabel's iteration limit per quadratic program, {range}; unsolved, the PID law drives"),
]);
