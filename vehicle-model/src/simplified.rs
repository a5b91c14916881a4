//! The simplified vehicle of thesis section 3.1.3: the identified time-varying linear system
//!
//! ```text
//! x(k+1) = A x(k) + B f(c(k)) G(n(k)) u(k) + e,     y(k) = V(n(k)) (C x(k) + d)
//! ```
//!
//! (see [`crate::identified`] for the symbols) with the gear selector of Algorithm 1 on the engine speed of
//! eq. 3.4 (`N_engine = speed x axle ratio x gear ratio`, in reduction ratios) and the transmission of
//! Algorithm 2, the same modules the reference truck uses. It takes the reference truck's [`TruckInputs`] and
//! gives its [`TruckOutputs`], so a scenario switches between the two by one parameter.
//!
//! What it leaves out: the engine torque and traction force outputs are 0 (the model has no torque); the road
//! grade enters as the brake pedal that decelerates alike (`grade_as_brake_pct` of the model file), since the
//! identification data are flat.

use crate::transmission::{ShiftEvent, Transmission, TransmissionPhase};
use crate::truck::{check_state_value, TruckInputs, TruckOutputs, MAX_RESTORED_STEPS};
use vehicle_ident::identified::{GearScaling, IdentifiedModel, ModelFileError, INPUT_COUNT};
use vehicle_ident::GearSelector;

/// rpm per rad/s.
const RPM_PER_RAD_PER_S: f64 = 30.0 / std::f64::consts::PI;

/// The identified simplified vehicle, advanced one model sample at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct SimplifiedVehicle {
    model: IdentifiedModel,
    n: usize,
    /// A, row-major n x n.
    a: Vec<f64>,
    /// B, row-major n x 2.
    b: Vec<f64>,
    c: Vec<f64>,
    /// The gain of the speed squared (air drag), empty for none.
    speed_squared: Vec<f64>,
    e: Vec<f64>,
    d: f64,
    /// The floor direction (C v = 1), empty when the file gives none.
    floor: Vec<f64>,
    /// A direction with C w = 1 for the rescaling at a shift: the floor direction, else C^T / |C|^2.
    unit_output: Vec<f64>,
    selector: GearSelector,
    transmission: Transmission,
    /// Per gear (index gear - 1): gearbox input speed per vehicle speed [rpm per m/s].
    input_rpm_per_mps: Vec<f64>,
    /// Per gear: the output scale V(n) (1 for every gear with GasInput).
    output_scale: Vec<f64>,
    /// Per gear: the gas scale (1 / V(n) with GasInput, else 1).
    gas_scale: Vec<f64>,
    sample_time_s: f64,
    grade_as_brake_pct: f64,
    gas_offset_pct: f64,

    // State.
    x: Vec<f64>,
    /// Scratch for the state update, so a step allocates nothing.
    x_next: Vec<f64>,
    steps: u64,
    /// C x + d after the floor: the normalised speed [m/s].
    normalised_speed_mps: f64,
    speed_mps: f64,
    acceleration_mps2: f64,
    distance_m: f64,
    engine_speed_rpm: f64,
}

fn clamp_pct(pedal_pct: f64) -> f64 {
    if pedal_pct.is_nan() {
        0.0
    } else {
        pedal_pct.clamp(0.0, 100.0)
    }
}

/// What of the simplified vehicle changes while it runs, with the model it runs, for saving and restoring an
/// FMU state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimplifiedState {
    #[serde(with = "model_as_json")]
    model: IdentifiedModel,
    transmission: Transmission,
    x: Vec<f64>,
    steps: u64,
    normalised_speed_mps: f64,
    speed_mps: f64,
    acceleration_mps2: f64,
    distance_m: f64,
    engine_speed_rpm: f64,
}

/// The model travels as its JSON text inside a state: the file format is self-describing (untagged values,
/// unknown-field checks) in ways compact binary formats cannot carry, and the JSON reads back bit for bit
/// (serde_json's `float_roundtrip`).
mod model_as_json {
    use super::IdentifiedModel;

    pub fn serialize<S: serde::Serializer>(
        model: &IdentifiedModel,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        let text = model.to_json().map_err(serde::ser::Error::custom)?;
        serializer.serialize_str(&text)
    }

    pub fn deserialize<'de, D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> Result<IdentifiedModel, D::Error> {
        let text: String = serde::Deserialize::deserialize(deserializer)?;
        IdentifiedModel::from_json(&text)
            .map_err(|e| serde::de::Error::custom(format!("`{}`: {}", e.field, e.message)))
    }
}

/// The longest step the simplified vehicle of the FMU takes \[s\]: a model identified at 0.1 s is run at 10 ms,
/// so that pedals a 20 ms driver changes between the model's samples act when they change (instead of the one
/// held at the sample instant acting for the whole sample) and the speed moves every 10 ms (instead of in
/// 0.1 s stairs whose jumps a driver's derivative reads as spikes).
pub const FINE_STEP_S: f64 = 0.01;

impl SimplifiedVehicle {
    /// The vehicle of `model` run at steps of at most `max_step_s`: the model resampled (see
    /// [`vehicle_ident::resample`]) when its sample time is longer and its `A` has a principal root, else the
    /// model as it is.
    pub fn with_step_at_most(
        model: IdentifiedModel,
        max_step_s: f64,
    ) -> Result<Self, ModelFileError> {
        model.validate()?;
        let parts = vehicle_ident::resample::parts_for(&model, max_step_s);
        match vehicle_ident::resample::resampled(&model, parts) {
            Some(fine) => Self::new(fine),
            None => Self::new(model),
        }
    }

    /// The running state and the model (see [`SimplifiedState`]).
    pub fn state_snapshot(&self) -> SimplifiedState {
        SimplifiedState {
            model: self.model.clone(),
            transmission: self.transmission.clone(),
            x: self.x.clone(),
            steps: self.steps,
            normalised_speed_mps: self.normalised_speed_mps,
            speed_mps: self.speed_mps,
            acceleration_mps2: self.acceleration_mps2,
            distance_m: self.distance_m,
            engine_speed_rpm: self.engine_speed_rpm,
        }
    }

    /// The vehicle in this running state: the inverse of [`Self::state_snapshot`]. Refuses a model that does
    /// not validate and a state the vehicle cannot be in (a state vector of another length, a number that is
    /// not finite, a negative speed, a gear the model does not have, ...), naming what is wrong.
    pub fn with_state(state: SimplifiedState) -> Result<Self, ModelFileError> {
        let mut vehicle = Self::new(state.model)?;
        let refuse = |field: &str, message: String| ModelFileError {
            field: field.to_string(),
            message,
        };
        if state.x.len() != vehicle.x.len() {
            return Err(refuse(
                "x",
                format!(
                    "the state has {} entries, the model {}",
                    state.x.len(),
                    vehicle.x.len()
                ),
            ));
        }
        if state.steps > MAX_RESTORED_STEPS {
            return Err(refuse(
                "steps",
                format!("{} is more than {MAX_RESTORED_STEPS}", state.steps),
            ));
        }
        for (i, &value) in state.x.iter().enumerate() {
            check_state_value(&format!("x[{i}]"), value, None).map_err(|e| refuse("x", e))?;
        }
        for (field, value, min) in [
            (
                "normalised_speed_mps",
                state.normalised_speed_mps,
                Some(0.0),
            ),
            ("speed_mps", state.speed_mps, Some(0.0)),
            ("acceleration_mps2", state.acceleration_mps2, None),
            ("distance_m", state.distance_m, Some(0.0)),
            ("engine_speed_rpm", state.engine_speed_rpm, Some(0.0)),
        ] {
            check_state_value(field, value, min).map_err(|e| refuse(field, e))?;
        }
        let gears = u8::try_from(vehicle.output_scale.len()).unwrap_or(u8::MAX);
        vehicle
            .transmission
            .restore(&state.transmission, gears, state.steps, false)
            .map_err(|e| refuse("transmission", e))?;
        vehicle.x = state.x;
        vehicle.steps = state.steps;
        vehicle.normalised_speed_mps = state.normalised_speed_mps;
        vehicle.speed_mps = state.speed_mps;
        vehicle.acceleration_mps2 = state.acceleration_mps2;
        vehicle.distance_m = state.distance_m;
        vehicle.engine_speed_rpm = state.engine_speed_rpm;
        Ok(vehicle)
    }

    /// Validates `model` and builds the vehicle at rest in the lowest gear, state at the model's rest state.
    pub fn new(model: IdentifiedModel) -> Result<Self, ModelFileError> {
        model.validate()?;
        let n = model.state_count();
        let linear = &model.linear;
        let a: Vec<f64> = linear.a.iter().flatten().copied().collect();
        let b: Vec<f64> = linear.b.iter().flatten().copied().collect();
        let c = linear.c[0].clone();
        let unit_output = linear.unit_output();
        let driveline = &model.driveline;
        let input_rpm_per_mps = driveline
            .gear_ratios
            .iter()
            .map(|ratio| {
                ratio * driveline.final_drive / driveline.tyre_radius_m * RPM_PER_RAD_PER_S
            })
            .collect();
        let scales: Vec<f64> = (1..=driveline.gear_ratios.len())
            .map(|gear| driveline.output_scale(gear as u8))
            .collect();
        let (output_scale, gas_scale) = match model.gear_scaling {
            GearScaling::Output | GearScaling::OutputContinuous => {
                (scales, vec![1.0; driveline.gear_ratios.len()])
            }
            GearScaling::GasInput => (
                vec![1.0; driveline.gear_ratios.len()],
                scales.iter().map(|v| 1.0 / v).collect(),
            ),
        };
        let steps_for = |time_s: f64| (time_s / model.sample_time_s).round() as u64;
        let selector = GearSelector {
            upshift_engine_speed_rpm: driveline.upshift_engine_speed_rpm,
            downshift_engine_speed_rpm: driveline.downshift_engine_speed_rpm,
            lowest_gear: driveline.lowest_gear,
        };
        let transmission = Transmission::new(
            driveline.lowest_gear,
            steps_for(driveline.clutch_time_s),
            steps_for(driveline.shift_lockout_s),
        );
        let mut vehicle = Self {
            n,
            a,
            b,
            e: linear.state_offset.clone(),
            speed_squared: linear.speed_squared.clone(),
            d: linear.output_offset,
            floor: linear.floor_direction.clone(),
            unit_output,
            x: linear.initial_state.clone(),
            x_next: vec![0.0; n],
            c,
            selector,
            transmission,
            input_rpm_per_mps,
            output_scale,
            gas_scale,
            sample_time_s: model.sample_time_s,
            grade_as_brake_pct: model.grade_as_brake_pct,
            gas_offset_pct: linear.gas_offset_pct,
            steps: 0,
            normalised_speed_mps: 0.0,
            speed_mps: 0.0,
            acceleration_mps2: 0.0,
            distance_m: 0.0,
            engine_speed_rpm: driveline.idle_speed_rpm,
            model,
        };
        vehicle.apply_floor();
        vehicle.speed_mps = vehicle.speed_in(vehicle.transmission.gear());
        vehicle.update_engine_speed();
        Ok(vehicle)
    }

    /// Advances the vehicle by one model sample (`sample_time_s`) with `inputs` held over it.
    pub fn step(&mut self, inputs: &TruckInputs) {
        let gear = self.transmission.gear();
        let slot = usize::from(gear) - 1;
        // f(c): no traction while the clutch is open (eq. 3.3).
        let gas_pct = if self.transmission.clutch_open() {
            0.0
        } else {
            (clamp_pct(inputs.accelerator_pedal_pct) + self.gas_offset_pct) * self.gas_scale[slot]
        };
        let grade = if inputs.road_grade.is_nan() {
            0.0
        } else {
            inputs.road_grade
        };
        let brake_pct = clamp_pct(inputs.brake_pedal_pct) + self.grade_as_brake_pct * grade;

        let n = self.n;
        for (i, next) in self.x_next.iter_mut().enumerate() {
            let row = &self.a[i * n..(i + 1) * n];
            let ax: f64 = row.iter().zip(&self.x).map(|(a, x)| a * x).sum();
            let bu = self.b[i * INPUT_COUNT] * gas_pct + self.b[i * INPUT_COUNT + 1] * brake_pct;
            *next = ax + bu + self.e[i];
        }
        let speed_squared = self.speed_mps * self.speed_mps;
        for (next, gain) in self.x_next.iter_mut().zip(&self.speed_squared) {
            *next += gain * speed_squared;
        }
        std::mem::swap(&mut self.x, &mut self.x_next);
        self.steps += 1;
        self.apply_floor();

        let speed_before_mps = self.speed_mps;
        let speed_mps = self.speed_in(gear);
        // Algorithms 1 and 2 on the engine speed of eq. 3.4 in the engaged gear.
        let event = match self.transmission.phase() {
            TransmissionPhase::Engaged => {
                let input_rpm = speed_mps * self.input_rpm_per_mps[slot];
                let desired =
                    self.selector
                        .select(&self.model.driveline.gear_ratios, gear, input_rpm);
                self.transmission.update(self.steps, desired)
            }
            // The selector is not read while the clutch is open, as on the reference truck.
            TransmissionPhase::ClutchOpen { target, .. } => {
                self.transmission.update(self.steps, target)
            }
            TransmissionPhase::FailedNeutral => ShiftEvent::None,
        };
        let new_gear = self.transmission.gear();
        if event == ShiftEvent::GearEngaged
            && new_gear != gear
            && self.model.gear_scaling == GearScaling::OutputContinuous
        {
            self.rescale_for_gear_change(gear, new_gear);
        }
        self.speed_mps = self.speed_in(new_gear);
        self.acceleration_mps2 = (self.speed_mps - speed_before_mps) / self.sample_time_s;
        self.distance_m += 0.5 * (speed_before_mps + self.speed_mps) * self.sample_time_s;
        self.update_engine_speed();
    }

    /// C x + d, held at >= 0 by moving the state along the floor direction.
    fn apply_floor(&mut self) {
        let y: f64 = self.c.iter().zip(&self.x).map(|(c, x)| c * x).sum::<f64>() + self.d;
        if y < 0.0 {
            for (x, v) in self.x.iter_mut().zip(&self.floor) {
                *x -= v * y;
            }
            self.normalised_speed_mps = 0.0;
        } else {
            self.normalised_speed_mps = y;
        }
    }

    /// Keeps the speed through a shift: C x + d is scaled by V(old) / V(new).
    fn rescale_for_gear_change(&mut self, old_gear: u8, new_gear: u8) {
        let scale = self.output_scale[usize::from(old_gear) - 1]
            / self.output_scale[usize::from(new_gear) - 1];
        // x' = s x + (s - 1) d w with C w = 1 gives C x' + d = s (C x + d).
        let shift = (scale - 1.0) * self.d;
        for (x, w) in self.x.iter_mut().zip(&self.unit_output) {
            *x = scale * *x + shift * w;
        }
        self.normalised_speed_mps *= scale;
    }

    fn speed_in(&self, gear: u8) -> f64 {
        (self.output_scale[usize::from(gear) - 1] * self.normalised_speed_mps).max(0.0)
    }

    fn update_engine_speed(&mut self) {
        let slot = usize::from(self.transmission.gear()) - 1;
        self.engine_speed_rpm = (self.speed_mps * self.input_rpm_per_mps[slot])
            .max(self.model.driveline.idle_speed_rpm);
    }

    /// The outputs at time `steps_taken() x sample_time_s`.
    pub fn outputs(&self) -> TruckOutputs {
        TruckOutputs {
            speed_mps: self.speed_mps,
            acceleration_mps2: self.acceleration_mps2,
            distance_m: self.distance_m,
            gear: i32::from(self.transmission.displayed_gear()),
            engine_speed_rpm: self.engine_speed_rpm,
            shift_in_progress: self.transmission.clutch_open(),
            engine_torque_nm: 0.0,
            traction_force_n: 0.0,
        }
    }

    /// The model it runs.
    pub fn model(&self) -> &IdentifiedModel {
        &self.model
    }

    /// The model's sample time \[s\]: the step of [`Self::step`].
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// The speed [m/s] at each model sample of an open-loop run of `model` from its initial state on a flat
    /// road, the pedals [%] given per sample (`accelerator_pct[k]`, `brake_pct[k]` held over sample `k`): the
    /// model's answer to a recorded experiment, for fits. The shorter of the two pedal series sets the length.
    pub fn speed_response(
        model: IdentifiedModel,
        accelerator_pct: &[f64],
        brake_pct: &[f64],
    ) -> Result<Vec<f64>, ModelFileError> {
        let mut vehicle = Self::new(model)?;
        let mut speed_mps = Vec::with_capacity(accelerator_pct.len().min(brake_pct.len()));
        for (&accelerator_pedal_pct, &brake_pedal_pct) in accelerator_pct.iter().zip(brake_pct) {
            speed_mps.push(vehicle.outputs().speed_mps);
            vehicle.step(&TruckInputs {
                accelerator_pedal_pct,
                brake_pedal_pct,
                road_grade: 0.0,
            });
        }
        Ok(speed_mps)
    }

    /// Samples taken since construction.
    pub fn steps_taken(&self) -> u64 {
        self.steps
    }

    /// Model time \[s\].
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.sample_time_s
    }

    /// The state x.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The engaged gear (the gear before a shift while its clutch is open).
    pub fn engaged_gear(&self) -> u8 {
        self.transmission.gear()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle_ident::identified::tiny_model;

    fn gas(accelerator_pedal_pct: f64) -> TruckInputs {
        TruckInputs {
            accelerator_pedal_pct,
            ..TruckInputs::default()
        }
    }

    /// An integrator: speed(k+1) = speed(k) + 0.01 gas - 0.02 brake, floored at 0.
    fn integrator(scaling: GearScaling) -> IdentifiedModel {
        let mut model = tiny_model();
        model.linear.a = vec![vec![1.0]];
        model.gear_scaling = scaling;
        model
    }

    fn drive_until_shift(vehicle: &mut SimplifiedVehicle) -> TruckOutputs {
        for _ in 0..100_000 {
            vehicle.step(&gas(50.0));
            if vehicle.outputs().shift_in_progress {
                return vehicle.outputs();
            }
        }
        panic!("no shift");
    }

    #[test]
    fn gas_is_cut_while_the_clutch_is_open() {
        let mut vehicle = SimplifiedVehicle::new(integrator(GearScaling::Output)).unwrap();
        let opened = drive_until_shift(&mut vehicle);
        assert_eq!(opened.gear, 0);
        let state = vehicle.state().to_vec();
        // The clutch stays open 0.5 s = 5 samples: full gas does not move the state meanwhile.
        for _ in 0..4 {
            vehicle.step(&gas(100.0));
            assert!(vehicle.outputs().shift_in_progress);
            assert_eq!(vehicle.state(), state.as_slice());
        }
        vehicle.step(&gas(100.0));
        assert!(
            !vehicle.outputs().shift_in_progress,
            "engaged after the clutch time"
        );
        vehicle.step(&gas(100.0));
        assert!(vehicle.state()[0] > state[0], "traction again once engaged");
    }

    #[test]
    fn output_is_scaled_by_the_gear_ratio_relative_to_the_identification_gear() {
        let mut vehicle = SimplifiedVehicle::new(integrator(GearScaling::Output)).unwrap();
        drive_until_shift(&mut vehicle);
        while vehicle.outputs().shift_in_progress {
            vehicle.step(&gas(0.0));
        }
        let outputs = vehicle.outputs();
        assert_eq!(outputs.gear, 3, "the tiny model's top gear");
        let expected = vehicle.state()[0] * 9.14 / 7.17;
        assert!((outputs.speed_mps - expected).abs() < 1e-12);
        let engine_rpm = outputs.speed_mps * 7.17 * 2.64 / 0.492 * RPM_PER_RAD_PER_S;
        assert!(
            (outputs.engine_speed_rpm - engine_rpm).abs() < 1e-9,
            "eq. 3.4"
        );
    }

    #[test]
    fn continuous_scaling_keeps_the_speed_through_a_shift() {
        let mut vehicle =
            SimplifiedVehicle::new(integrator(GearScaling::OutputContinuous)).unwrap();
        drive_until_shift(&mut vehicle);
        let mut before = vehicle.outputs().speed_mps;
        while vehicle.outputs().shift_in_progress {
            vehicle.step(&gas(0.0));
            let speed = vehicle.outputs().speed_mps;
            assert!((speed - before).abs() < 1e-12, "{before} -> {speed}");
            before = speed;
        }
        assert_eq!(vehicle.outputs().gear, 3);
    }

    #[test]
    fn gas_input_scaling_pulls_less_per_percent_in_a_higher_gear() {
        let mut vehicle = SimplifiedVehicle::new(integrator(GearScaling::GasInput)).unwrap();
        vehicle.step(&gas(10.0));
        let in_second = vehicle.outputs().speed_mps;
        assert!(
            (in_second - 0.1).abs() < 1e-12,
            "unscaled in the identification gear"
        );
        drive_until_shift(&mut vehicle);
        while vehicle.outputs().shift_in_progress {
            vehicle.step(&gas(0.0));
        }
        let before = vehicle.outputs().speed_mps;
        vehicle.step(&gas(10.0));
        let gained = vehicle.outputs().speed_mps - before;
        assert!((gained - 0.1 * 7.17 / 9.14).abs() < 1e-12, "{gained}");
    }

    #[test]
    fn speed_is_held_at_zero_by_the_floor_and_the_state_follows() {
        let mut vehicle = SimplifiedVehicle::new(integrator(GearScaling::Output)).unwrap();
        let brake = TruckInputs {
            brake_pedal_pct: 50.0,
            ..TruckInputs::default()
        };
        for _ in 0..100 {
            vehicle.step(&brake);
        }
        assert_eq!(vehicle.outputs().speed_mps, 0.0);
        assert_eq!(vehicle.state()[0], 0.0, "no negative speed stored up");
        vehicle.step(&gas(10.0));
        assert!(vehicle.outputs().speed_mps > 0.0, "moves at once");
    }

    #[test]
    fn a_fine_vehicle_matches_the_model_at_its_samples_and_moves_between_them() {
        let mut model = integrator(GearScaling::GasInput);
        model.linear.a = vec![vec![0.98]];
        let mut coarse = SimplifiedVehicle::new(model.clone()).unwrap();
        let mut fine = SimplifiedVehicle::with_step_at_most(model, 0.01).unwrap();
        assert!((fine.sample_time_s() - 0.01).abs() < 1e-15);
        for _ in 0..5 {
            coarse.step(&gas(30.0));
            let before = fine.outputs().speed_mps;
            fine.step(&gas(30.0));
            assert!(
                fine.outputs().speed_mps > before,
                "moves within the model's sample"
            );
            for _ in 0..9 {
                fine.step(&gas(30.0));
            }
            let (c, f) = (coarse.outputs().speed_mps, fine.outputs().speed_mps);
            assert!((c - f).abs() < 1e-9, "{c} vs {f}");
        }
    }

    #[test]
    fn a_run_is_deterministic_and_clones_compare_equal() {
        let mut first = SimplifiedVehicle::new(integrator(GearScaling::Output)).unwrap();
        let mut second = first.clone();
        for k in 0..500 {
            let inputs = gas(f64::from(k % 70));
            first.step(&inputs);
            second.step(&inputs);
        }
        assert_eq!(first, second);
    }
}
