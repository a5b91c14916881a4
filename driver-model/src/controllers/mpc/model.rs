//! The MPC's prediction model: the identified time-varying linear model of the simplified vehicle (thesis
//! section 3.1.3), read from the same [`IdentifiedModel`] file, as the MPC and its observer step it.
//!
//! ```text
//! x(k+1) = A x(k) + b_gas f(c(k)) G(n(k)) (gas(k) + u0) + b_brake (brake(k) + w(k)) + s y(k)² + e
//! y(k)   = V(n(k)) (C x(k) + d)
//! ```
//!
//! The air drag term `s y²` (`speed_squared`, empty in models without it) is the one nonlinearity: the
//! prediction takes its tangent at a nominal speed (the desired speed), the observer its value at the
//! estimate.
//!
//! with the symbols of [`vehicle_ident::identified`]; `w` is the observer's integrating disturbance (grade, mass
//! and model error), which enters where the grade does, as brake pedal. The inputs over a model sample are the
//! averages of the pedals the driver holds in it (the driver samples faster than the model).

use serde::{Deserialize, Serialize};

use vehicle_ident::identified::{GearScaling, IdentifiedModel, INPUT_COUNT};
use vehicle_ident::GearSelector;

/// rpm per rad/s.
const RPM_PER_RAD_PER_S: f64 = 30.0 / std::f64::consts::PI;

/// What the gearbox does over a stretch of time, as far as the model is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GearPhase {
    /// The engaged gear, or the last engaged one while the clutch is open (its output scale still applies).
    pub gear: u8,
    /// Whether the clutch is closed (f(c) = 1: the gas acts).
    pub traction: bool,
}

/// The model's matrices, per-gear scales and driveline, laid out for stepping without allocation.
#[derive(Debug, Clone)]
pub struct PredictionModel {
    n: usize,
    /// A, row-major n x n.
    a: Vec<f64>,
    b_gas: Vec<f64>,
    b_brake: Vec<f64>,
    /// s: the state update's gain on the squared speed (empty: none).
    speed_squared: Vec<f64>,
    c: Vec<f64>,
    e: Vec<f64>,
    d: f64,
    gas_offset_pct: f64,
    /// A direction v with C v = 1: the state moves along it to set the speed (floor, initial state).
    unit_output: Vec<f64>,
    initial_state: Vec<f64>,
    scaling: GearScaling,
    /// Per gear (index gear - 1): G(n), the gas input's scale.
    gas_scale: Vec<f64>,
    /// Per gear: V(n), the output scale.
    output_scale: Vec<f64>,
    /// Per gear: engine speed per vehicle speed [rpm per m/s] (eq. 3.4).
    input_rpm_per_mps: Vec<f64>,
    ratios: Vec<f64>,
    selector: GearSelector,
    sample_time_s: f64,
    clutch_time_s: f64,
    shift_lockout_s: f64,
}

impl PredictionModel {
    /// The model of a (validated) model file.
    pub fn new(model: &IdentifiedModel) -> Self {
        let linear = &model.linear;
        let n = model.state_count();
        let a = linear.a.iter().flatten().copied().collect();
        let column = |j: usize| -> Vec<f64> { linear.b.iter().map(|row| row[j]).collect() };
        debug_assert_eq!(INPUT_COUNT, 2);
        let c = linear.c[0].clone();
        let unit_output = linear.unit_output();
        let driveline = &model.driveline;
        let gears = driveline.gear_ratios.len();
        let scales: Vec<f64> = (1..=gears)
            .map(|gear| driveline.output_scale(gear as u8))
            .collect();
        let (output_scale, gas_scale) = match model.gear_scaling {
            GearScaling::Output | GearScaling::OutputContinuous => (scales, vec![1.0; gears]),
            GearScaling::GasInput => (vec![1.0; gears], scales.iter().map(|v| 1.0 / v).collect()),
        };
        Self {
            n,
            a,
            b_gas: column(0),
            b_brake: column(1),
            speed_squared: linear.speed_squared.clone(),
            c,
            e: linear.state_offset.clone(),
            d: linear.output_offset,
            gas_offset_pct: linear.gas_offset_pct,
            unit_output,
            initial_state: linear.initial_state.clone(),
            scaling: model.gear_scaling,
            gas_scale,
            output_scale,
            input_rpm_per_mps: driveline
                .gear_ratios
                .iter()
                .map(|r| r * driveline.final_drive / driveline.tyre_radius_m * RPM_PER_RAD_PER_S)
                .collect(),
            ratios: driveline.gear_ratios.clone(),
            selector: GearSelector {
                upshift_engine_speed_rpm: driveline.upshift_engine_speed_rpm,
                downshift_engine_speed_rpm: driveline.downshift_engine_speed_rpm,
                lowest_gear: driveline.lowest_gear,
            },
            sample_time_s: model.sample_time_s,
            clutch_time_s: driveline.clutch_time_s,
            shift_lockout_s: driveline.shift_lockout_s,
        }
    }

    /// The same model at `1 / parts` of its sample time, for an observer that runs at the driver's sample
    /// time: `A_d` is the principal `parts`-th root of `A` (binomial series of `(I + (A - I))^(1/parts)`), and
    /// the inputs, offsets and drag gain are rescaled so that `parts` sub-samples with the input held give the
    /// model's own step: `B_d = (I + A_d + ... + A_d^(parts-1))^-1 B`. `None` when the series does not converge
    /// (a pole too far from 1: negative or near 0) or the root does not reproduce `A`.
    pub fn resampled(&self, parts: usize) -> Option<Self> {
        if parts <= 1 {
            return Some(self.clone());
        }
        let n = self.n;
        let root = principal_root(&self.a, n, parts)?;
        let mut power = identity(n);
        let mut sum = vec![0.0; n * n];
        for _ in 0..parts {
            for (s, p) in sum.iter_mut().zip(&power) {
                *s += p;
            }
            power = multiply(&power, &root, n);
        }
        let inverse = invert(&sum, n)?;
        let apply = |v: &[f64]| -> Vec<f64> {
            if v.is_empty() {
                return Vec::new();
            }
            (0..n)
                .map(|i| (0..n).map(|j| inverse[i * n + j] * v[j]).sum())
                .collect()
        };
        let mut resampled = self.clone();
        resampled.b_gas = apply(&self.b_gas);
        resampled.b_brake = apply(&self.b_brake);
        resampled.e = apply(&self.e);
        resampled.speed_squared = apply(&self.speed_squared);
        resampled.a = root;
        resampled.sample_time_s = self.sample_time_s / parts as f64;
        Some(resampled)
    }

    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.n
    }

    /// The model's sample time \[s\].
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// How long a shift's clutch stays open \[s\].
    pub fn clutch_time_s(&self) -> f64 {
        self.clutch_time_s
    }

    /// How long after a shift the next may start \[s\].
    pub fn shift_lockout_s(&self) -> f64 {
        self.shift_lockout_s
    }

    /// The lowest gear (the start gear).
    pub fn lowest_gear(&self) -> u8 {
        self.selector.lowest_gear
    }

    /// The highest gear.
    pub fn top_gear(&self) -> u8 {
        u8::try_from(self.ratios.len()).unwrap_or(u8::MAX)
    }

    /// A perceived gear number as one of the model's gears (a truck with more gears than the model: its top).
    pub fn model_gear(&self, gear: i32) -> u8 {
        u8::try_from(gear.clamp(1, i32::from(self.top_gear()))).unwrap_or(1)
    }

    /// The gear the selector (thesis Alg. 1) picks from `gear` at `speed_mps`.
    pub fn selected_gear(&self, gear: u8, speed_mps: f64) -> u8 {
        let slot = usize::from(gear) - 1;
        self.selector
            .select(&self.ratios, gear, speed_mps * self.input_rpm_per_mps[slot])
    }

    /// The factor on the gas pedal in `phase`: f(c) G(n).
    pub fn gas_factor(&self, phase: GearPhase) -> f64 {
        if phase.traction {
            self.gas_scale[usize::from(phase.gear) - 1]
        } else {
            0.0
        }
    }

    /// The engine drag as a gas pedal offset u0 [%] (negative), added to the gas before the gear's factor.
    pub fn gas_offset_pct(&self) -> f64 {
        self.gas_offset_pct
    }

    /// V(n) in `gear`.
    pub fn output_scale(&self, gear: u8) -> f64 {
        self.output_scale[usize::from(gear) - 1]
    }

    /// Whether the state is rescaled when a gear engages (GearScaling::OutputContinuous).
    pub fn rescales_at_shifts(&self) -> bool {
        self.scaling == GearScaling::OutputContinuous
    }

    /// `x_next = A x + b_gas gas_in + b_brake brake_in (+ e when `affine`)`; `gas_in` already carries the gear
    /// factor and the gas offset, `brake_in` the disturbance.
    pub fn step(&self, x: &[f64], x_next: &mut [f64], gas_in: f64, brake_in: f64, affine: bool) {
        let n = self.n;
        for (i, next) in x_next.iter_mut().enumerate() {
            let row = &self.a[i * n..(i + 1) * n];
            let ax: f64 = row.iter().zip(x).map(|(a, x)| a * x).sum();
            let offset = if affine { self.e[i] } else { 0.0 };
            *next = ax + self.b_gas[i] * gas_in + self.b_brake[i] * brake_in + offset;
        }
    }

    /// Adds the air drag term to `x_next` (after [`Self::step`] from `x`): its tangent at `nominal_mps`,
    /// `s (2 ν y - ν²)` with `y` the speed of `x` in `gear`; only the linear part `2 ν s y` when not `affine`
    /// (a sensitivity). With `nominal_mps` the speed of `x` itself this is the exact `s y²`.
    pub fn add_speed_squared(
        &self,
        x: &[f64],
        x_next: &mut [f64],
        gear: u8,
        nominal_mps: f64,
        affine: bool,
    ) {
        if self.speed_squared.is_empty() {
            return;
        }
        let y = self.output(x, gear, affine);
        let term = if affine {
            2.0 * nominal_mps * y - nominal_mps * nominal_mps
        } else {
            2.0 * nominal_mps * y
        };
        for (next, gain) in x_next.iter_mut().zip(&self.speed_squared) {
            *next += gain * term;
        }
    }

    /// Adds the air drag's Jacobian at `speed_mps` in `gear` to a row-major n x n matrix: `2 v s V(n) C`.
    pub fn add_speed_squared_jacobian(&self, jacobian: &mut [f64], gear: u8, speed_mps: f64) {
        let n = self.n;
        let scale = 2.0 * speed_mps * self.output_scale(gear);
        for (i, gain) in self.speed_squared.iter().enumerate() {
            for (j, c) in self.c.iter().enumerate() {
                jacobian[i * n + j] += scale * gain * c;
            }
        }
    }

    /// C x (+ d when `affine`): the normalised speed [m/s].
    pub fn normalised_output(&self, x: &[f64], affine: bool) -> f64 {
        let cx: f64 = self.c.iter().zip(x).map(|(c, x)| c * x).sum();
        if affine {
            cx + self.d
        } else {
            cx
        }
    }

    /// The speed in `gear` [m/s]: V(n) (C x + d) (without d when not `affine`).
    pub fn output(&self, x: &[f64], gear: u8, affine: bool) -> f64 {
        self.output_scale(gear) * self.normalised_output(x, affine)
    }

    /// C, the output row before the gear's scale.
    pub fn output_coefficients(&self) -> &[f64] {
        &self.c
    }

    /// s, the state update's gain on the squared speed (empty: none).
    pub fn speed_squared_gain(&self) -> &[f64] {
        &self.speed_squared
    }

    /// The row of y = h x in `gear`: V(n) C, into `h`.
    pub fn output_row(&self, gear: u8, h: &mut [f64]) {
        let scale = self.output_scale(gear);
        for (h, c) in h.iter_mut().zip(&self.c) {
            *h = scale * c;
        }
    }

    /// A column of the state update: the gas input's.
    pub fn gas_column(&self) -> &[f64] {
        &self.b_gas
    }

    /// A column of the state update: the brake input's (where the disturbance enters).
    pub fn brake_column(&self) -> &[f64] {
        &self.b_brake
    }

    /// The state matrix A, row-major.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Moves `x` along the unit-output direction so that the speed in `gear` becomes `speed_mps`.
    pub fn set_speed(&self, x: &mut [f64], gear: u8, speed_mps: f64) {
        let wanted = speed_mps / self.output_scale(gear);
        let shift = wanted - self.normalised_output(x, true);
        for (x, v) in x.iter_mut().zip(&self.unit_output) {
            *x += v * shift;
        }
    }

    /// Holds the speed at >= 0 the way the simplified vehicle does (moving the state along the floor direction).
    pub fn apply_floor(&self, x: &mut [f64]) {
        let y = self.normalised_output(x, true);
        if y < 0.0 {
            for (x, v) in x.iter_mut().zip(&self.unit_output) {
                *x -= v * y;
            }
        }
    }

    /// Keeps the speed through a gear change (GearScaling::OutputContinuous): C x + d scaled by V(old) / V(new);
    /// without d when not `affine` (a sensitivity).
    pub fn rescale_for_gear_change(&self, x: &mut [f64], old_gear: u8, new_gear: u8, affine: bool) {
        let scale = self.output_scale(old_gear) / self.output_scale(new_gear);
        let shift = if affine { (scale - 1.0) * self.d } else { 0.0 };
        for (x, w) in x.iter_mut().zip(&self.unit_output) {
            *x = scale * *x + shift * w;
        }
    }

    /// The model's rest state (pedals released, standing), as the file gives it.
    pub fn initial_state(&self) -> &[f64] {
        &self.initial_state
    }
}

fn identity(n: usize) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

fn multiply(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for l in 0..n {
            let a_il = a[i * n + l];
            for j in 0..n {
                c[i * n + j] += a_il * b[l * n + j];
            }
        }
    }
    c
}

fn max_abs(m: &[f64]) -> f64 {
    m.iter().fold(0.0, |acc, v| acc.max(v.abs()))
}

/// `A^(1/parts)` by the binomial series of `(I + D)^(1/parts)`, `D = A - I`; checked by raising it back.
fn principal_root(a: &[f64], n: usize, parts: usize) -> Option<Vec<f64>> {
    let alpha = 1.0 / parts as f64;
    let mut d = a.to_vec();
    for i in 0..n {
        d[i * n + i] -= 1.0;
    }
    let mut root = identity(n);
    let mut term = identity(n);
    let mut coefficient = 1.0;
    let mut converged = false;
    for k in 0..2000 {
        coefficient *= (alpha - k as f64) / (k + 1) as f64;
        // term = D^(k+1) (the coefficient is kept apart so that the powers stay comparable).
        term = multiply(&term, &d, n);
        let contribution = max_abs(&term) * coefficient.abs();
        if !contribution.is_finite() {
            return None;
        }
        for (r, t) in root.iter_mut().zip(&term) {
            *r += coefficient * t;
        }
        if contribution < 1e-16 * max_abs(&root).max(1.0) {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let mut back = identity(n);
    for _ in 0..parts {
        back = multiply(&back, &root, n);
    }
    let error = back
        .iter()
        .zip(a)
        .fold(0.0, |acc: f64, (b, a)| acc.max((b - a).abs()));
    (error < 1e-9 * max_abs(a).max(1.0)).then_some(root)
}

/// The inverse of an n x n matrix (Gauss-Jordan with partial pivoting); `None` if it is singular.
fn invert(m: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut a = m.to_vec();
    let mut inverse = identity(n);
    for column in 0..n {
        let pivot = (column..n)
            .max_by(|&x, &y| a[x * n + column].abs().total_cmp(&a[y * n + column].abs()))?;
        let value = a[pivot * n + column];
        if value.abs() < 1e-300 || !value.is_finite() {
            return None;
        }
        for j in 0..n {
            a.swap(column * n + j, pivot * n + j);
            inverse.swap(column * n + j, pivot * n + j);
        }
        for j in 0..n {
            a[column * n + j] /= value;
            inverse[column * n + j] /= value;
        }
        for row in 0..n {
            if row != column {
                let factor = a[row * n + column];
                for j in 0..n {
                    a[row * n + j] -= factor * a[column * n + j];
                    inverse[row * n + j] -= factor * inverse[column * n + j];
                }
            }
        }
    }
    Some(inverse)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use vehicle_ident::identified::{Driveline, LinearModel, Provenance, FORMAT_VERSION};

    /// A first-order model at 0.1 s: speed(k+1) = speed(k) + 0.001 G(n) gas - 0.005 brake, the GRS900 ratios,
    /// identified in 2nd gear with the gas scaled by the gear.
    pub(crate) fn integrator_model() -> IdentifiedModel {
        IdentifiedModel {
            format_version: FORMAT_VERSION,
            description: "integrator".into(),
            sample_time_s: 0.1,
            gear_scaling: GearScaling::GasInput,
            grade_as_brake_pct: 196.2,
            linear: LinearModel {
                a: vec![vec![1.0]],
                b: vec![vec![0.001, -0.005]],
                speed_squared: Vec::new(),
                c: vec![vec![1.0]],
                state_offset: vec![0.0],
                output_offset: 0.0,
                gas_offset_pct: 0.0,
                initial_state: vec![0.0],
                floor_direction: vec![1.0],
            },
            driveline: Driveline {
                // The GRS900 ratios of the reference truck.
                gear_ratios: vec![
                    11.27, 9.14, 7.17, 5.81, 4.62, 3.75, 3.01, 2.44, 1.91, 1.55, 1.28, 1.00,
                ],
                identification_gear: 2,
                identification_gear_ratio: 9.14,
                final_drive: 2.64,
                tyre_radius_m: 0.492,
                idle_speed_rpm: 600.0,
                lowest_gear: 2,
                upshift_engine_speed_rpm: 1600.0,
                downshift_engine_speed_rpm: 900.0,
                clutch_time_s: 0.5,
                shift_lockout_s: 1.5,
            },
            provenance: Provenance {
                command: "test".into(),
                truck_parameters: BTreeMap::new(),
                method: "hand-written".into(),
                fits: Vec::new(),
            },
        }
    }

    #[test]
    fn gas_acts_less_in_a_higher_gear_and_not_at_all_with_the_clutch_open() {
        let model = PredictionModel::new(&integrator_model());
        let in_second = model.gas_factor(GearPhase {
            gear: 2,
            traction: true,
        });
        let in_twelfth = model.gas_factor(GearPhase {
            gear: 12,
            traction: true,
        });
        assert_eq!(in_second, 1.0);
        assert!((in_twelfth - 1.0 / 9.14).abs() < 1e-12);
        assert_eq!(
            model.gas_factor(GearPhase {
                gear: 5,
                traction: false
            }),
            0.0
        );
    }

    #[test]
    fn a_resampled_model_run_five_times_is_the_model_run_once() {
        // Two poles, 1.0 and 0.6 (the shape of the shipped model), an offset and a drag-free input.
        let mut file = integrator_model();
        file.linear.a = vec![vec![1.6, 1.0], vec![-0.6, 0.0]];
        file.linear.b = vec![vec![0.0008, -0.002], vec![-0.0002, 0.0]];
        file.linear.c = vec![vec![1.0, 0.0]];
        file.linear.state_offset = vec![-0.004, 0.0];
        file.linear.initial_state = vec![0.0, 0.0];
        file.linear.floor_direction = vec![1.0, 0.0];
        let model = PredictionModel::new(&file);
        let fine = model.resampled(5).expect("poles near 1 have a fifth root");
        assert!((fine.sample_time_s() - 0.02).abs() < 1e-15);
        let x0 = [3.0, -1.0];
        let (mut coarse, mut x) = (vec![0.0; 2], x0.to_vec());
        model.step(&x0, &mut coarse, 40.0, 10.0, true);
        let mut next = vec![0.0; 2];
        for _ in 0..5 {
            fine.step(&x, &mut next, 40.0, 10.0, true);
            x.copy_from_slice(&next);
        }
        for (f, c) in x.iter().zip(&coarse) {
            assert!((f - c).abs() < 1e-10, "{x:?} vs {coarse:?}");
        }
    }

    #[test]
    fn a_pole_far_from_one_has_no_resampled_model() {
        let mut file = integrator_model();
        file.linear.a = vec![vec![-0.5]];
        assert!(PredictionModel::new(&file).resampled(5).is_none());
    }

    #[test]
    fn set_speed_and_floor_move_the_output_one_for_one() {
        let model = PredictionModel::new(&integrator_model());
        let mut x = vec![0.3];
        model.set_speed(&mut x, 6, 12.5);
        assert!((model.output(&x, 6, true) - 12.5).abs() < 1e-12);
        let mut below = vec![-0.2];
        model.apply_floor(&mut below);
        assert_eq!(model.output(&below, 6, true), 0.0);
    }
}
