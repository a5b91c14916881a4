//! Small numerical helpers of the analyses: a smoothed derivative, quantiles, the shortest half (a robust
//! centre) and non-negative least squares for a handful of unknowns.

use nalgebra::{DMatrix, DVector};

/// The rate of change of `values` sampled every `sample_time_s`, as the central difference over
/// `half_window` samples either side (one-sided at the ends).
pub fn derivative(values: &[f64], sample_time_s: f64, half_window: usize) -> Vec<f64> {
    let n = values.len();
    let h = half_window.max(1);
    (0..n)
        .map(|k| {
            let lo = k.saturating_sub(h);
            let hi = (k + h).min(n.saturating_sub(1));
            if hi > lo {
                (values[hi] - values[lo]) / ((hi - lo) as f64 * sample_time_s)
            } else {
                0.0
            }
        })
        .collect()
}

/// The `q`-quantile (0-1) of `values` by linear interpolation; `None` for no values.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let position = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lower = position.floor() as usize;
    let upper = position.ceil() as usize;
    let fraction = position - lower as f64;
    Some(sorted[lower] + (sorted[upper] - sorted[lower]) * fraction)
}

/// The median of `values`.
pub fn median(values: &[f64]) -> Option<f64> {
    quantile(values, 0.5)
}

/// The middle of the shortest interval holding half of `values` (Rousseeuw's shorth): the value most samples
/// crowd around, unmoved by a tail of outliers on one side (a slipping torque converter, a shift).
pub fn shorth(values: &[f64]) -> Option<f64> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let h = n / 2 + 1;
    let mut best = (f64::INFINITY, 0);
    for start in 0..=(n - h) {
        let width = sorted[start + h - 1] - sorted[start];
        if width < best.0 {
            best = (width, start);
        }
    }
    median(&sorted[best.1..best.1 + h])
}

/// Least squares `min |A x - b|` with `x >= 0`, for a few unknowns: every subset of free unknowns is solved
/// and the best feasible solution kept (exact, and deterministic). `None` when `A` has no rows.
pub fn non_negative_least_squares(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let columns = a.ncols();
    if a.nrows() == 0 || columns == 0 || columns > 8 {
        return None;
    }
    let mut best: Option<(f64, DVector<f64>)> = None;
    for mask in 0u32..(1 << columns) {
        let free: Vec<usize> = (0..columns).filter(|c| mask & (1 << c) != 0).collect();
        let mut x = DVector::zeros(columns);
        if !free.is_empty() {
            let sub = DMatrix::from_fn(a.nrows(), free.len(), |r, c| a[(r, free[c])]);
            let Ok(solution) = sub.clone().svd(true, true).solve(b, 1e-12) else {
                continue;
            };
            if solution.iter().any(|v| *v < 0.0 || !v.is_finite()) {
                continue;
            }
            for (i, &c) in free.iter().enumerate() {
                x[c] = solution[i];
            }
        }
        let residual = (a * &x - b).norm_squared();
        if best.as_ref().is_none_or(|(r, _)| residual < *r) {
            best = Some((residual, x));
        }
    }
    best.map(|(_, x)| x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_derivative_of_a_ramp_is_its_slope() {
        let ramp: Vec<f64> = (0..20).map(|k| 2.0 * k as f64 * 0.1).collect();
        for rate in derivative(&ramp, 0.1, 3) {
            assert!((rate - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn quantiles_interpolate_between_samples() {
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(quantile(&[0.0, 10.0], 0.25), Some(2.5));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn the_shorth_ignores_a_one_sided_tail() {
        // Most samples at 10, a third of them spread above it (converter slip).
        let mut values = vec![10.0; 20];
        values.extend((1..=10).map(|k| 10.0 + k as f64));
        let centre = shorth(&values).unwrap();
        assert!((centre - 10.0).abs() < 1e-12, "{centre}");
        assert!(median(&values).unwrap() >= 10.0);
    }

    #[test]
    fn non_negative_least_squares_clamps_a_negative_unknown_to_zero() {
        // b = 2 x0 - 1 x1 would fit exactly; with x1 >= 0 the best is x1 = 0.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = DVector::from_row_slice(&[2.0, -1.0, 1.0]);
        let x = non_negative_least_squares(&a, &b).unwrap();
        assert!(x[1] == 0.0 && (x[0] - 1.5).abs() < 1e-12, "{x}");
    }
}
