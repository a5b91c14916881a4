//! A model file at a finer sample time: the same model stepped `parts` times per sample with the input held
//! gives the original model's step, so a vehicle can run it at, say, 10 ms and see its pedals change and move
//! its speed between the model's samples instead of holding both over each sample.
//!
//! `A_f` is the principal `parts`-th root of `A` (binomial series of `(I + (A - I))^(1/parts)`), and the inputs,
//! the offsets and the drag gain become `(I + A_f + ... + A_f^(parts-1))^-1` times the original (the zero-order
//! hold of the input over the fine samples). The driveline's times stay what they are in seconds.

use nalgebra::DMatrix;

use crate::identified::IdentifiedModel;

/// Terms of the binomial series at most.
const MAX_TERMS: usize = 4000;

/// The principal `parts`-th root of `a`, if the series converges and the root reproduces `a`.
fn principal_root(a: &DMatrix<f64>, parts: usize) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let alpha = 1.0 / parts as f64;
    let d = a - DMatrix::identity(n, n);
    let mut root = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    let mut coefficient = 1.0;
    let mut converged = false;
    for k in 0..MAX_TERMS {
        coefficient *= (alpha - k as f64) / (k + 1) as f64;
        term = &term * &d;
        let contribution = term.amax() * coefficient.abs();
        if !contribution.is_finite() {
            return None;
        }
        root += &term * coefficient;
        if contribution < 1e-16 * root.amax().max(1.0) {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }
    let mut back = DMatrix::identity(n, n);
    for _ in 0..parts {
        back = &back * &root;
    }
    ((back - a).amax() < 1e-9 * a.amax().max(1.0)).then_some(root)
}

/// `model` at `1 / parts` of its sample time, or `None` when `A` has no principal root the series finds (a
/// pole at or below 0, or too near it) or the result is not a valid model file. `parts` of 1 gives the model.
pub fn resampled(model: &IdentifiedModel, parts: usize) -> Option<IdentifiedModel> {
    if parts <= 1 {
        return Some(model.clone());
    }
    let n = model.state_count();
    let linear = &model.linear;
    let a = DMatrix::from_fn(n, n, |i, j| linear.a[i][j]);
    let root = principal_root(&a, parts)?;
    let mut sum = DMatrix::zeros(n, n);
    let mut power = DMatrix::identity(n, n);
    for _ in 0..parts {
        sum += &power;
        power = &power * &root;
    }
    let inverse = sum.try_inverse()?;
    let apply = |v: &[f64]| -> Vec<f64> {
        if v.is_empty() {
            return Vec::new();
        }
        let column = nalgebra::DVector::from_column_slice(v);
        (&inverse * column).iter().copied().collect()
    };
    let mut fine = model.clone();
    fine.sample_time_s = model.sample_time_s / parts as f64;
    fine.linear.a = (0..n)
        .map(|i| root.row(i).iter().copied().collect())
        .collect();
    let b_columns: Vec<Vec<f64>> = (0..crate::identified::INPUT_COUNT)
        .map(|m| apply(&linear.b.iter().map(|row| row[m]).collect::<Vec<_>>()))
        .collect();
    fine.linear.b = (0..n)
        .map(|i| b_columns.iter().map(|column| column[i]).collect())
        .collect();
    fine.linear.state_offset = apply(&linear.state_offset);
    fine.linear.speed_squared = apply(&linear.speed_squared);
    fine.validate().ok()?;
    Some(fine)
}

/// The number of fine samples per model sample that makes them at most `max_step_s` long.
pub fn parts_for(model: &IdentifiedModel, max_step_s: f64) -> usize {
    // A NaN or non-positive step cannot split a sample: run the model as it is.
    if max_step_s.is_nan() || max_step_s <= 0.0 || model.sample_time_s <= max_step_s {
        return 1;
    }
    (model.sample_time_s / max_step_s - 1e-9).ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identified::tiny_model;

    /// Runs the linear part from `x0` with constant inputs for `steps` steps.
    fn run(model: &IdentifiedModel, u: [f64; 2], steps: usize) -> Vec<f64> {
        let n = model.state_count();
        let mut x = model.linear.initial_state.clone();
        for _ in 0..steps {
            let next: Vec<f64> = (0..n)
                .map(|i| {
                    (0..n).map(|j| model.linear.a[i][j] * x[j]).sum::<f64>()
                        + model.linear.b[i][0] * u[0]
                        + model.linear.b[i][1] * u[1]
                        + model.linear.state_offset[i]
                })
                .collect();
            x = next;
        }
        x
    }

    fn two_state() -> IdentifiedModel {
        let mut model = tiny_model();
        model.linear.a = vec![vec![1.0, 0.05], vec![0.0, 0.6]];
        model.linear.b = vec![vec![0.002, -0.03], vec![0.4, 0.0]];
        model.linear.c = vec![vec![1.0, 0.0]];
        model.linear.state_offset = vec![-0.004, 0.0];
        model.linear.initial_state = vec![0.0, 0.0];
        model.linear.floor_direction = vec![1.0, 0.0];
        model
    }

    #[test]
    fn ten_fine_steps_with_the_input_held_give_one_model_step() {
        let model = two_state();
        let fine = resampled(&model, 10).unwrap();
        assert!((fine.sample_time_s - 0.01).abs() < 1e-15);
        let coarse = run(&model, [40.0, 0.0], 7);
        let fine_run = run(&fine, [40.0, 0.0], 70);
        for (c, f) in coarse.iter().zip(&fine_run) {
            assert!(
                (c - f).abs() < 1e-9 * c.abs().max(1.0),
                "{coarse:?} vs {fine_run:?}"
            );
        }
    }

    #[test]
    fn a_pole_at_zero_has_no_root_and_one_part_is_the_model() {
        let mut model = two_state();
        model.linear.a[1][1] = 0.0;
        assert!(resampled(&model, 10).is_none());
        assert_eq!(resampled(&model, 1), Some(model));
    }

    #[test]
    fn parts_make_the_fine_step_at_most_the_limit() {
        let model = two_state();
        assert_eq!(parts_for(&model, 0.01), 10);
        assert_eq!(parts_for(&model, 0.03), 4);
        assert_eq!(parts_for(&model, 0.5), 1);
    }
}
