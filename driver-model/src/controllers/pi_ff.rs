//! The thesis's internal driver (section 2.4): a PI controller plus a feed-forward that turns the previewed
//! desired acceleration and the road load at the desired speed into a pedal through an inverse vehicle model.

use serde::{Deserialize, Serialize};

use std::f64::consts::PI;

use super::{BuildContext, Controller, ControllerSettings, Sample, Variant, VariantValue};
use crate::gear_stimuli::GearState;
use crate::human_limits::PedalRequest;
use crate::parameters::parameter_table;
use crate::ratio::RatioEstimate;
use crate::{DriverSettings, SettingsError};

/// The PI + feed-forward's settings: its gains and the vehicle its inverse model stands for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiFfSettings {
    /// Apply the human limits (reaction time, pedal rates, foot transfer); off, the pedals step to the
    /// request. One pedal at a time holds either way.
    pub human_limits: bool,
    /// Proportional gain [m/s² per m/s].
    pub kp: f64,
    /// Integral gain [m/s² per (m/s x s)].
    pub ki: f64,
    /// The desired acceleration is the preview's slope over this window after the lead \[s\], > 0.
    pub acceleration_window_s: f64,
    /// Vehicle mass \[kg\].
    pub mass_kg: f64,
    /// Drag area Cd x A \[m²\].
    pub drag_area_m2: f64,
    /// Rolling resistance coefficient [-].
    pub rolling_resistance: f64,
    /// Air density [kg/m³].
    pub air_density_kg_per_m3: f64,
    /// Driveline efficiency [-].
    pub driveline_efficiency: f64,
    /// Engine full-load torque plateau \[Nm\].
    pub engine_max_torque_nm: f64,
    /// Engine rated power \[kW\].
    pub engine_max_power_kw: f64,
    /// Engine torque at 0 % accelerator (engine braking) \[Nm\]; the pedal is linear from it to the
    /// full-load torque at 100 %.
    pub engine_motoring_torque_nm: f64,
    /// Deceleration at 100 % brake pedal [m/s²].
    pub full_brake_deceleration_mps2: f64,
}

impl PiFfSettings {
    /// The defaults (`docs/driver.md` gives each one's source).
    pub const DEFAULT: Self = Self {
        human_limits: false,
        kp: 1.0,
        ki: 0.2,
        acceleration_window_s: 2.0,
        mass_kg: 40_000.0,
        drag_area_m2: 5.3,
        rolling_resistance: 0.0055,
        air_density_kg_per_m3: 1.2,
        driveline_efficiency: 0.93,
        engine_max_torque_nm: 1600.0,
        engine_max_power_kw: 239.0,
        engine_motoring_torque_nm: -120.0,
        full_brake_deceleration_mps2: 5.0,
    };
}

impl Default for PiFfSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ControllerSettings for PiFfSettings {
    fn applies_human_limits(&self) -> bool {
        self.human_limits
    }

    fn preview_past_lead(&self) -> Option<(f64, &'static str)> {
        Some((self.acceleration_window_s, "ff_acceleration_window"))
    }
}

parameter_table!(PiFfSettings, pi_ff, [
        boolean(human_limits, "human_limits", 122,
            "PI + feed-forward: apply the human limits (reaction time, pedal rates, foot transfer)"),
        real(kp, "pi_kp", 123, 0.0, 100.0, "1/s",
            "PI + feed-forward: proportional gain, {range}"),
        real(ki, "pi_ki", 124, 0.0, 100.0, "1/s2",
            "PI + feed-forward: integral gain, {range}"),
        real(acceleration_window_s, "ff_acceleration_window", 125, 0.01, 10.0, "s",
            "Feed-forward: the desired acceleration is the preview's slope over this window, {range}"),
        real(mass_kg, "ff_mass", 126, 1000.0, 100_000.0, "kg",
            "Feed-forward: vehicle mass, {range}"),
        real(drag_area_m2, "ff_drag_area", 127, 0.0, 20.0, "m2",
            "Feed-forward: drag area Cd x A, {range}"),
        real(rolling_resistance, "ff_rolling_resistance", 128, 0.0, 0.05, "1",
            "Feed-forward: rolling resistance coefficient, {range}"),
        real(air_density_kg_per_m3, "ff_air_density", 129, 0.5, 1.5, "kg/m3",
            "Feed-forward: air density, {range}"),
        real(driveline_efficiency, "ff_driveline_efficiency", 130, 0.5, 1.0, "1",
            "Feed-forward: driveline efficiency, {range}"),
        real(engine_max_torque_nm, "ff_engine_max_torque", 131, 1.0, 20_000.0, "N.m",
            "Feed-forward: engine full-load torque plateau, {range}"),
        real(engine_max_power_kw, "ff_engine_max_power", 132, 1.0, 2000.0, "kW",
            "Feed-forward: engine rated power, {range}"),
        real(engine_motoring_torque_nm, "ff_engine_motoring_torque", 133, -2000.0, 0.0, "N.m",
            "Feed-forward: engine torque at 0 % accelerator (engine braking), {range}"),
        real(full_brake_deceleration_mps2, "ff_full_brake_deceleration", 136, 0.5, 15.0, "m/s2",
            "Feed-forward: deceleration at 100 % brake pedal, {range}"),
]);

/// Standard gravity [m/s²].
const GRAVITY_MPS2: f64 = 9.81;

/// A point-mass truck run backwards: from a wanted acceleration to the pedal that gives it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InverseVehicleModel {
    mass_kg: f64,
    cda_m2: f64,
    rolling_resistance: f64,
    air_density_kg_per_m3: f64,
    tyre_radius_m: f64,
    driveline_efficiency: f64,
    max_torque_nm: f64,
    max_power_w: f64,
    motoring_torque_nm: f64,
    full_brake_deceleration_mps2: f64,
    ratio: RatioEstimate,
}

/// Pedal positions the model asks for, not yet clamped to 100 % [%].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelPedals {
    /// Accelerator [%], >= 0.
    pub accelerator_pct: f64,
    /// Brake [%], >= 0; at most one of the two is above 0.
    pub brake_pct: f64,
}

impl InverseVehicleModel {
    /// The model with the settings' `ff_*` vehicle figures.
    pub fn new(settings: &DriverSettings) -> Self {
        let (common, ff) = (&settings.common, &settings.pi_ff);
        Self {
            mass_kg: ff.mass_kg,
            cda_m2: ff.drag_area_m2,
            rolling_resistance: ff.rolling_resistance,
            air_density_kg_per_m3: ff.air_density_kg_per_m3,
            tyre_radius_m: common.tyre_radius_m,
            driveline_efficiency: ff.driveline_efficiency,
            max_torque_nm: ff.engine_max_torque_nm,
            max_power_w: ff.engine_max_power_kw * 1000.0,
            motoring_torque_nm: ff.engine_motoring_torque_nm,
            full_brake_deceleration_mps2: ff.full_brake_deceleration_mps2,
            ratio: RatioEstimate::new(common.tyre_radius_m, common.start_total_ratio),
        }
    }

    /// Back to the starting gear's ratio.
    pub fn reset(&mut self) {
        self.ratio.reset();
    }

    /// The total ratio (gear x final drive) the model uses now.
    pub fn total_ratio(&self) -> f64 {
        self.ratio.total_ratio()
    }

    /// Updates the total ratio from the measurements (see [`RatioEstimate::observe`]).
    pub fn observe(&mut self, speed_mps: f64, gear: i32, engine_speed_rpm: f64) {
        self.ratio.observe(speed_mps, gear, engine_speed_rpm);
    }

    /// Road load at `speed_mps` on the flat \[N\]: rolling resistance (only when moving or asked to move) + drag.
    pub fn road_load_n(&self, speed_mps: f64) -> f64 {
        if speed_mps <= 0.0 {
            // A truck asked to stand still needs no force, though rolling resistance is a static figure.
            return 0.0;
        }
        self.mass_kg * GRAVITY_MPS2 * self.rolling_resistance
            + 0.5 * self.air_density_kg_per_m3 * self.cda_m2 * speed_mps * speed_mps
    }

    /// The engine's full-load torque at `engine_speed_rpm` \[Nm\]: the torque plateau, limited by the rated power.
    pub fn full_load_torque_nm(&self, engine_speed_rpm: f64) -> f64 {
        let engine_speed_radps = engine_speed_rpm.max(1.0) * 2.0 * PI / 60.0;
        self.max_torque_nm
            .min(self.max_power_w / engine_speed_radps)
    }

    /// The pedals for `acceleration_mps2` at `speed_mps` with the engine at `engine_speed_rpm`, the pedal map
    /// being linear from the motoring torque at 0 % (engine braking) to the full-load torque at 100 %: the
    /// accelerator for the engine torque the traction force needs, down to what engine braking alone gives; the
    /// brake for the rest of the deceleration, as a share of the full braking deceleration. Without a gear in
    /// (`gear_engaged` false) there is no engine braking to count on.
    pub fn pedals(
        &self,
        acceleration_mps2: f64,
        speed_mps: f64,
        engine_speed_rpm: f64,
        gear_engaged: bool,
    ) -> ModelPedals {
        let force_n = self.mass_kg * acceleration_mps2 + self.road_load_n(speed_mps);
        let ratio = self.ratio.total_ratio();
        // Driving, the driveline loses on the way to the wheels; braking with the engine, on the way back.
        let engine_torque_nm = if force_n >= 0.0 {
            force_n * self.tyre_radius_m / (ratio * self.driveline_efficiency)
        } else {
            force_n * self.tyre_radius_m * self.driveline_efficiency / ratio
        };
        let motoring_nm = if gear_engaged {
            self.motoring_torque_nm
        } else {
            0.0
        };
        if engine_torque_nm >= motoring_nm {
            let full_load_nm = self.full_load_torque_nm(engine_speed_rpm);
            ModelPedals {
                accelerator_pct: 100.0 * (engine_torque_nm - motoring_nm)
                    / (full_load_nm - motoring_nm),
                brake_pct: 0.0,
            }
        } else {
            let engine_braking_n =
                motoring_nm * ratio / (self.tyre_radius_m * self.driveline_efficiency);
            ModelPedals {
                accelerator_pct: 0.0,
                brake_pct: 100.0 * (engine_braking_n - force_n)
                    / (self.mass_kg * self.full_brake_deceleration_mps2),
            }
        }
    }
}

/// PI in acceleration units on top of the feed-forward; one signed demand picks one pedal.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PiFeedForward {
    model: InverseVehicleModel,
    kp: f64,
    ki: f64,
    integral_mps2: f64,
    integral_limit_mps2: f64,
    integration_band_mps: f64,
    acceleration_window_s: f64,
    sample_time_s: f64,
    last_request: PedalRequest,
}

/// What the PI + FF perceives and what the pedals did last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiFfInputs {
    /// Desired speed aimed at now [m/s] (the preview read at the lead).
    pub reference_mps: f64,
    /// Desired speed one acceleration window later [m/s].
    pub reference_later_mps: f64,
    /// Perceived speed [m/s].
    pub speed_mps: f64,
    /// Perceived gear (0 = neutral).
    pub gear: i32,
    /// Perceived engine speed \[rpm\].
    pub engine_speed_rpm: f64,
    /// The pedals after the final stage, last sample [%] (accelerator, brake).
    pub previous_pedals_pct: (f64, f64),
}

impl PiFeedForward {
    /// The PI + FF with the settings' gains and vehicle figures.
    pub fn new(settings: &DriverSettings) -> Self {
        let (common, ff) = (&settings.common, &settings.pi_ff);
        Self {
            model: InverseVehicleModel::new(settings),
            kp: ff.kp,
            ki: ff.ki,
            integral_mps2: 0.0,
            // The integral corrects model errors (grade, mass); more than full braking is no model error.
            integral_limit_mps2: ff.full_brake_deceleration_mps2,
            integration_band_mps: common.integration_band_mps,
            acceleration_window_s: ff.acceleration_window_s,
            sample_time_s: common.sample_time_s,
            last_request: PedalRequest::default(),
        }
    }

    /// The preview's reach this controller needs past the lead \[s\].
    pub fn acceleration_window_s(&self) -> f64 {
        self.acceleration_window_s
    }

    /// Back to the state of `new`.
    pub fn reset(&mut self) {
        self.model.reset();
        self.integral_mps2 = 0.0;
        self.last_request = PedalRequest::default();
    }

    /// Takes the dynamic state of `saved` (an FMU state's, of a PI + FF built with the same settings): the
    /// integral, the last request and the ratio estimate. The gains and vehicle figures stay this one's.
    /// Refuses an integral that is not finite or beyond its limit and pedals outside 0-100 %, and then changes
    /// nothing.
    pub fn restore(&mut self, saved: &PiFeedForward) -> Result<(), String> {
        let limit = self.integral_limit_mps2;
        if !(saved.integral_mps2.is_finite() && saved.integral_mps2.abs() <= limit) {
            return Err(format!(
                "the state's PI integral {} m/s² is not within ±{limit} m/s²",
                saved.integral_mps2
            ));
        }
        let pedals = [
            saved.last_request.accelerator_pct,
            saved.last_request.brake_pct,
        ];
        if !pedals.iter().all(|p| (0.0..=100.0).contains(p)) {
            return Err(format!(
                "the state's PI + FF request {pedals:?} is not within 0-100 %"
            ));
        }
        let mut ratio = self.model.ratio.clone();
        ratio.restore(&saved.model.ratio)?;
        self.model.ratio = ratio;
        self.integral_mps2 = saved.integral_mps2;
        self.last_request = saved.last_request;
        Ok(())
    }

    /// The PI's integral [m/s²].
    pub fn integral_mps2(&self) -> f64 {
        self.integral_mps2
    }

    /// The inverse vehicle model.
    pub fn model(&self) -> &InverseVehicleModel {
        &self.model
    }

    /// One sample.
    pub fn pedal_request(&mut self, seen: &PiFfInputs, gear: GearState) -> PedalRequest {
        self.model
            .observe(seen.speed_mps, seen.gear, seen.engine_speed_rpm);
        let feed_forward_mps2 =
            (seen.reference_later_mps - seen.reference_mps) / self.acceleration_window_s;
        let error_mps = seen.reference_mps - seen.speed_mps;
        let demand = |integral_mps2: f64| feed_forward_mps2 + self.kp * error_mps + integral_mps2;

        // Anti-windup: no integration far from the target, during a shift, nor while the pedal the error pushes is saturated, held
        // back by the final stage (rate, foot transfer) or kept off by the gear stimuli.
        let candidate_mps2 = (self.integral_mps2 + self.ki * self.sample_time_s * error_mps)
            .clamp(-self.integral_limit_mps2, self.integral_limit_mps2);
        let gear_engaged = seen.gear != 0;
        let candidate = self.model.pedals(
            demand(candidate_mps2),
            seen.reference_mps,
            seen.engine_speed_rpm,
            gear_engaged,
        );
        let (previous_gas_pct, previous_brake_pct) = seen.previous_pedals_pct;
        let gas_held_back =
            self.last_request.accelerator_pct > previous_gas_pct + 1e-9 || !gear.answers_gas;
        let brake_held_back = self.last_request.brake_pct > previous_brake_pct + 1e-9;
        let blocked_up = error_mps > 0.0 && (candidate.accelerator_pct >= 100.0 || gas_held_back);
        let blocked_down = error_mps < 0.0 && (candidate.brake_pct >= 100.0 || brake_held_back);
        let in_band = error_mps.abs() < self.integration_band_mps;
        if in_band && !gear.shifting && !blocked_up && !blocked_down {
            self.integral_mps2 = candidate_mps2;
        }

        // Asked to stand still, the driver keeps off the gas and forgets what its integral learnt about pulling.
        let stopping = seen.reference_mps <= 0.0;
        if stopping {
            self.integral_mps2 = self.integral_mps2.min(0.0);
        }
        let pedals = self.model.pedals(
            demand(self.integral_mps2),
            seen.reference_mps,
            seen.engine_speed_rpm,
            gear_engaged,
        );
        let request = PedalRequest {
            accelerator_pct: if gear.answers_gas && !stopping {
                pedals.accelerator_pct.min(100.0)
            } else {
                0.0
            },
            brake_pct: pedals.brake_pct.min(100.0),
        };
        self.last_request = request;
        request
    }
}

impl Controller for PiFeedForward {
    const NAME: &'static str = "pi_ff";
    const DESCRIPTION: &'static str =
        "PI plus feed-forward through an inverse vehicle model; human_limits off: the internal driver";
    const VARIANTS: &'static [Variant] = &[Variant {
        name: "pi_ff_human",
        parameters: &[("human_limits", VariantValue::Boolean(true))],
    }];
    type Settings = PiFfSettings;
    type State = PiFeedForward;

    fn new(settings: &DriverSettings, _context: &BuildContext<'_>) -> Result<Self, SettingsError> {
        Ok(PiFeedForward::new(settings))
    }

    fn request(&mut self, sample: &Sample<'_>) -> PedalRequest {
        let later_s = sample.reference_ahead_s + self.acceleration_window_s;
        let inputs = PiFfInputs {
            reference_mps: sample.reference_mps,
            reference_later_mps: sample
                .seen
                .desired_speed_ahead(later_s, sample.preview_step_s),
            speed_mps: sample.seen.speed_mps,
            gear: sample.seen.gear,
            engine_speed_rpm: sample.seen.engine_speed_rpm,
            previous_pedals_pct: (
                sample.previous.accelerator_pedal_pct,
                sample.previous.brake_pedal_pct,
            ),
        };
        self.pedal_request(&inputs, sample.gear)
    }

    fn reset(&mut self) {
        PiFeedForward::reset(self);
    }

    /// The whole PI + FF; [`PiFeedForward::restore`] takes only its dynamic part.
    fn snapshot(&self) -> PiFeedForward {
        self.clone()
    }

    fn restore(&mut self, state: &PiFeedForward) -> Result<(), String> {
        PiFeedForward::restore(self, state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restored_pi_ff_keeps_its_own_gains_and_limits() {
        // Found by the state fuzz once the checksum was recomputed: a state's integral limit of -5 m/s² made the
        // next sample's clamp panic (min > max). Only the dynamic state is taken.
        let mut pi_ff = PiFeedForward::new(&DriverSettings::default());
        let mut saved = pi_ff.clone();
        saved.integral_mps2 = 1.5;
        saved.integral_limit_mps2 = -5.0;
        saved.kp = f64::NAN;
        pi_ff.restore(&saved).unwrap();
        assert_eq!(pi_ff.integral_mps2, 1.5);
        assert_eq!(pi_ff.integral_limit_mps2, 5.0);
        assert_eq!(pi_ff.kp, 1.0);
        for integral in [f64::NAN, 6.0] {
            saved.integral_mps2 = integral;
            assert!(pi_ff.restore(&saved).is_err(), "{integral}");
        }
        assert_eq!(pi_ff.integral_mps2, 1.5, "a refused state changes nothing");
    }

    #[test]
    fn road_load_at_cruise_needs_about_half_the_torque_in_top_gear() {
        let model = InverseVehicleModel::new(&DriverSettings::default());
        let mut observed = model.clone();
        // 80 km/h in 12th (1.00 x 2.64): 22.2 m/s x 2.64 / 0.492 m = 119 rad/s = 1138 rpm.
        let speed_mps = 80.0 / 3.6;
        let rpm = speed_mps * 2.64 / 0.492 * 60.0 / (2.0 * PI);
        observed.observe(speed_mps, 12, rpm);
        assert!((observed.total_ratio() - 2.64).abs() < 1e-9);
        let pedals = observed.pedals(0.0, speed_mps, rpm, true);
        // (2158 N rolling + 1570 N drag) x 0.492 m / (2.64 x 0.93) = 747 Nm, from -120 Nm at 0 % to 1600 Nm at
        // 100 %: 50.4 %.
        assert!((pedals.accelerator_pct - 50.4).abs() < 0.5, "{pedals:?}");
        assert_eq!(pedals.brake_pct, 0.0);
    }

    #[test]
    fn full_brake_pedal_is_the_full_braking_deceleration() {
        let model = InverseVehicleModel::new(&DriverSettings::default());
        let pedals = model.pedals(-5.0, 0.0, 600.0, false);
        assert!((pedals.brake_pct - 100.0).abs() < 1e-9);
        assert_eq!(pedals.accelerator_pct, 0.0);
    }

    #[test]
    fn engine_braking_comes_before_the_brake() {
        let model = InverseVehicleModel::new(&DriverSettings::default());
        // At rest the model assumes 2nd gear (total 24.13): 120 Nm of engine braking slow 40 t by 0.16 m/s², so
        // a gentle deceleration is engine braking alone (gas partly lifted), a hard one needs the brake.
        let gentle = model.pedals(-0.05, 0.0, 1200.0, true);
        assert!(
            gentle.accelerator_pct > 0.0 && gentle.brake_pct == 0.0,
            "{gentle:?}"
        );
        let hard = model.pedals(-2.0, 0.0, 1200.0, true);
        let engine_braking_mps2 = 120.0 * 24.13 / (0.492 * 0.93) / 40_000.0;
        assert!(
            (hard.brake_pct - 100.0 * (2.0 - engine_braking_mps2) / 5.0).abs() < 1e-6,
            "{hard:?}"
        );
        // In neutral no engine braking: all of it from the brake.
        let neutral = model.pedals(-2.0, 0.0, 1200.0, false);
        assert!((neutral.brake_pct - 40.0).abs() < 1e-9, "{neutral:?}");
    }

    #[test]
    fn pi_integrator_is_frozen_while_shifting_and_while_the_gas_is_held_back() {
        let mut pi = PiFeedForward::new(&DriverSettings::default());
        let mut seen = PiFfInputs {
            // Slightly slow: a gas pedal well inside its range, so only the conditions under test can freeze.
            reference_mps: 10.05,
            reference_later_mps: 10.05,
            speed_mps: 10.0,
            gear: 6,
            engine_speed_rpm: 1200.0,
            previous_pedals_pct: (0.0, 0.0),
        };
        let in_gear = GearState {
            shifting: false,
            answers_gas: true,
        };
        let shifting = GearState {
            shifting: true,
            answers_gas: true,
        };
        let first = pi.pedal_request(&seen, in_gear);
        let after_first = pi.integral_mps2();
        assert!(
            after_first > 0.0,
            "the first request has nothing to be held back against"
        );
        seen.previous_pedals_pct = (first.accelerator_pct, 0.0);
        pi.pedal_request(&seen, shifting);
        assert_eq!(pi.integral_mps2(), after_first);
        // The final stage delivered none of the gas asked for: held back, so no integration.
        seen.previous_pedals_pct = (0.0, 0.0);
        let held = pi.pedal_request(&seen, in_gear);
        assert_eq!(pi.integral_mps2(), after_first);
        // Delivered as asked: integrates again.
        seen.previous_pedals_pct = (held.accelerator_pct, 0.0);
        pi.pedal_request(&seen, in_gear);
        assert!(pi.integral_mps2() > after_first);
    }
}
