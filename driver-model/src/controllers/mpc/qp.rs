//! One pedal's quadratic program, solved by Clarabel: built once, its data updated in place every sample.
//!
//! The decision is the pedal's position at each of the `moves` moves, as a fraction of the full stroke:
//!
//! ```text
//! minimise   ½ uᵀ P u + qᵀ u
//! subject to u_j <= upper_j                      (100 %, or less while the pedal must be off or released)
//!            u_j >= 0
//!            u_j - u_{j-1} <= rise_j              (press rate; u_{-1} is the pedal now)
//!            u_{j-1} - u_j <= fall_j              (release rate)
//! ```
//!
//! **Warm start by the active set.** From one sample to the next the program's data move a little and the
//! constraints that hold with equality (the active set) rarely change. Each solve first takes the last
//! solution's active set, solves the equality-constrained program it defines (one small dense KKT system) and
//! checks the optimality conditions: every constraint met and every active constraint's multiplier >= 0. For
//! a convex program these are sufficient, so a point that passes is *the* optimum (exact, where Clarabel's is
//! within its tolerances) and Clarabel is not called. A point that fails says which constraint to change (a
//! negative multiplier's is released, else the most violated one added); up to [`MAX_EXCHANGES`] such changes
//! are tried, each checked alike, before the program goes to Clarabel, whose solution gives the next active
//! set. The guess is part of the MPC's state.
//!
//! The constraint matrix never changes; `P`, `q` and the right-hand side `b` are overwritten every sample
//! (Clarabel's `update_P`, `update_q`, `update_b`, which need presolve off and keep the sparsity pattern: `P`
//! is stored as its full upper triangle, so every entry may take any value). Equilibration is off as well:
//! Clarabel would otherwise keep the scaling of the data it was built with, and the data here are already in
//! fractions of the stroke and weights of order one.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpOutcome {
    /// Clarabel returned `Solved` and the solution is finite.
    Solved,
    /// Anything else: Clarabel's status (or "non-finite solution").
    Failed(&'static str),
}

/// The failure when the solver refuses the sample's data.
const UPDATE_REFUSED: &str = "data update refused";
/// The failure when Clarabel says solved but the solution is not finite.
const NON_FINITE: &str = "non-finite solution";

/// Every Clarabel status, so that a failure name read back from an FMU state becomes the same `&'static str`.
const STATUSES: [SolverStatus; 12] = [
    SolverStatus::Unsolved,
    SolverStatus::Solved,
    SolverStatus::PrimalInfeasible,
    SolverStatus::DualInfeasible,
    SolverStatus::AlmostSolved,
    SolverStatus::AlmostPrimalInfeasible,
    SolverStatus::AlmostDualInfeasible,
    SolverStatus::MaxIterations,
    SolverStatus::MaxTime,
    SolverStatus::NumericalError,
    SolverStatus::InsufficientProgress,
    SolverStatus::CallbackTerminated,
];

/// The failure name `name` as the one `&'static str` a [`QpOutcome::Failed`] carries.
fn known_failure(name: &str) -> Option<&'static str> {
    STATUSES
        .iter()
        .map(|status| status_name(*status))
        .chain([UPDATE_REFUSED, NON_FINITE])
        .find(|known| *known == name)
}

/// A failure's name, `None` for none. (An alias, so that serde's derive sees no `'static` borrow in a field of
/// this type: [`failure_name`] gives the `&'static str` back from the solver's own names.)
pub type FailureName = Option<&'static str>;

/// (De)serializes a [`FailureName`] for an FMU state; a name no solve gives is refused.
pub mod failure_name {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// The name as text.
    pub fn serialize<S: Serializer>(
        name: &Option<&'static str>,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        name.serialize(serializer)
    }

    /// The name back as the solver's own `&'static str`.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<&'static str>, D::Error> {
        match Option::<String>::deserialize(deserializer)? {
            None => Ok(None),
            Some(name) => super::known_failure(&name)
                .map(Some)
                .ok_or_else(|| D::Error::custom(format!("unknown solver status {name:?}"))),
        }
    }
}

impl QpOutcome {
    /// The failure's name, `None` when solved.
    fn failure(self) -> Option<&'static str> {
        match self {
            QpOutcome::Solved => None,
            QpOutcome::Failed(name) => Some(name),
        }
    }
}

impl serde::Serialize for QpOutcome {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        failure_name::serialize(&self.failure(), serializer)
    }
}

impl<'de> serde::Deserialize<'de> for QpOutcome {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(failure_name::deserialize(deserializer)?.map_or(QpOutcome::Solved, QpOutcome::Failed))
    }
}

/// The name of a Clarabel status, for the warning (no allocation).
fn status_name(status: SolverStatus) -> &'static str {
    match status {
        SolverStatus::Unsolved => "Unsolved",
        SolverStatus::Solved => "Solved",
        SolverStatus::PrimalInfeasible => "PrimalInfeasible",
        SolverStatus::DualInfeasible => "DualInfeasible",
        SolverStatus::AlmostSolved => "AlmostSolved",
        SolverStatus::AlmostPrimalInfeasible => "AlmostPrimalInfeasible",
        SolverStatus::AlmostDualInfeasible => "AlmostDualInfeasible",
        SolverStatus::MaxIterations => "MaxIterations",
        SolverStatus::MaxTime => "MaxTime",
        SolverStatus::NumericalError => "NumericalError",
        SolverStatus::InsufficientProgress => "InsufficientProgress",
        SolverStatus::CallbackTerminated => "CallbackTerminated",
    }
}

/// Index of `P[i][j]` (i <= j) in the column-major upper triangle.
pub fn upper_index(i: usize, j: usize) -> usize {
    debug_assert!(i <= j);
    j * (j + 1) / 2 + i
}

/// The program's right-hand side for one sample, as fractions of the stroke.
#[derive(Debug, Clone, PartialEq)]
pub struct PedalBounds {
    /// Largest position at each move.
    pub upper: Vec<f64>,
    /// Largest rise into each move (into move 0: from the pedal now).
    pub rise: Vec<f64>,
    /// Largest fall into each move.
    pub fall: Vec<f64>,
    /// The pedal now.
    pub now: f64,
}

impl PedalBounds {
    /// Bounds for `moves` moves, all open (100 %, any rate), pedal at 0.
    pub fn open(moves: usize) -> Self {
        Self {
            upper: vec![1.0; moves],
            rise: vec![1.0; moves],
            fall: vec![1.0; moves],
            now: 0.0,
        }
    }
}

/// A constraint's multiplier below this is taken as negative: the active-set guess fails.
const DUAL_TOLERANCE: f64 = 1e-9;
/// A constraint violated by more than this [fraction of the stroke] fails the active-set guess.
const PRIMAL_TOLERANCE: f64 = 1e-9;
/// A KKT pivot below this times the largest entry is taken as singular (dependent active constraints).
const PIVOT_TOLERANCE: f64 = 1e-12;
/// How many times the active set may change by one constraint before Clarabel solves the program: a sample's
/// data move little, so an optimum a few exchanges away is found by small KKT solves (each a few
/// microseconds); beyond them Clarabel's interior point is the surer way.
const MAX_EXCHANGES: usize = 8;

/// What an active set's equality-constrained point says.
enum Verdict {
    /// It is the program's optimum.
    Optimal,
    /// This active constraint's multiplier is negative: the constraint should be released.
    Release(usize),
    /// This inactive constraint is violated: it should be active.
    Add(usize),
    /// The set's system cannot be solved (dependent constraints, too many, not finite).
    Unsolvable,
}

/// The program and its solver.
pub struct PedalQp {
    moves: usize,
    max_iterations: u32,
    solver: DefaultSolver<f64>,
    /// The constraint matrix, dense row-major (4 moves x moves), for the active-set check.
    a_dense: Vec<f64>,
    /// The constraints active at the last solution (the warm start's guess); all false: none known.
    active: Vec<bool>,
    /// Whether `active` holds a guess (a solve has succeeded since construction or the last reset).
    warm: bool,
    /// Whether the last solve was the active set's (Clarabel not called).
    certified: bool,
    // Scratch for the active-set solve, sized once: the active rows, the KKT matrix and its right-hand side.
    rows: Vec<usize>,
    kkt: Vec<f64>,
    kkt_rhs: Vec<f64>,
    /// Clarabel's `b`, rebuilt from the bounds each sample.
    b: Vec<f64>,
    /// The last solution and its objective ½ uᵀ P u + qᵀ u.
    x: Vec<f64>,
    objective: f64,
    /// The data as last set (kept so that a clone can rebuild its solver).
    p_upper: Vec<f64>,
    q: Vec<f64>,
}

impl std::fmt::Debug for PedalQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PedalQp")
            .field("moves", &self.moves)
            .field("x", &self.x)
            .field("objective", &self.objective)
            .finish_non_exhaustive()
    }
}

impl Clone for PedalQp {
    /// A new solver on the same data (Clarabel's solver cannot be cloned).
    fn clone(&self) -> Self {
        let mut copy = Self::new(self.moves, self.max_iterations);
        copy.p_upper.copy_from_slice(&self.p_upper);
        copy.q.copy_from_slice(&self.q);
        copy.b.copy_from_slice(&self.b);
        copy.x.copy_from_slice(&self.x);
        copy.objective = self.objective;
        copy.active.copy_from_slice(&self.active);
        copy.warm = self.warm;
        copy.certified = self.certified;
        // The data were accepted by this program's solver, so the copy's (built alike) accepts them too.
        let _ = copy.push_data();
        copy
    }
}

fn settings(max_iterations: u32) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        // Data updates need the problem as given: no presolve, no zero dropping (the default), and our own
        // scaling rather than the first sample's equilibration.
        .presolve_enable(false)
        .equilibrate_enable(false)
        .max_iter(max_iterations)
        .max_threads(1)
        .tol_gap_abs(1e-6)
        .tol_gap_rel(1e-6)
        .tol_feas(1e-6)
        .direct_solve_method("qdldl".to_string())
        .build()
        .unwrap_or_default()
}

impl PedalQp {
    /// The program with `moves` moves (>= 1) and Clarabel's iteration limit `max_iterations` (>= 1).
    pub fn new(moves: usize, max_iterations: u32) -> Self {
        let moves = moves.max(1);
        let nnz_p = moves * (moves + 1) / 2;
        // P: the full upper triangle, column by column; the identity until the first update.
        let mut colptr = Vec::with_capacity(moves + 1);
        let mut rowval = Vec::with_capacity(nnz_p);
        let mut p_upper = vec![0.0; nnz_p];
        colptr.push(0);
        for j in 0..moves {
            for i in 0..=j {
                rowval.push(i);
            }
            p_upper[upper_index(j, j)] = 1.0;
            colptr.push(rowval.len());
        }
        let p = CscMatrix::new(moves, moves, colptr, rowval, p_upper.clone());
        let a = constraint_matrix(moves);
        let q = vec![0.0; moves];
        let bounds = PedalBounds::open(moves);
        let mut b = vec![0.0; 4 * moves];
        fill_rhs(&bounds, &mut b);
        let cones = [SupportedConeT::NonnegativeConeT(4 * moves)];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings(max_iterations.max(1)));
        // The dimensions are consistent by construction and the settings are Clarabel's own builder's.
        let solver = match solver {
            Ok(solver) => solver,
            Err(error) => unreachable!("a well-formed pedal program was refused: {error}"),
        };
        let mut a_dense = vec![0.0; 4 * moves * moves];
        for column in 0..moves {
            for index in a.colptr[column]..a.colptr[column + 1] {
                a_dense[a.rowval[index] * moves + column] = a.nzval[index];
            }
        }
        // At most `moves` independent active constraints: the KKT system is at most 2 moves square.
        let dimension = 2 * moves;
        Self {
            moves,
            max_iterations: max_iterations.max(1),
            solver,
            a_dense,
            active: vec![false; 4 * moves],
            warm: false,
            certified: false,
            rows: Vec::with_capacity(moves),
            kkt: vec![0.0; dimension * dimension],
            kkt_rhs: vec![0.0; dimension],
            b,
            x: vec![0.0; moves],
            objective: 0.0,
            p_upper,
            q,
        }
    }

    /// Number of moves.
    pub fn moves(&self) -> usize {
        self.moves
    }

    /// Overwrites the program's data: `p_upper` the upper triangle of P (see [`upper_index`]), `q`, and the
    /// bounds. Allocates nothing. Clarabel gets them when it is asked to solve (the active set may solve the
    /// program without it).
    pub fn set_data(&mut self, p_upper: &[f64], q: &[f64], bounds: &PedalBounds) {
        self.p_upper.copy_from_slice(p_upper);
        self.q.copy_from_slice(q);
        fill_rhs(bounds, &mut self.b);
    }

    /// Hands P, q and b to the solver.
    fn push_data(&mut self) -> QpOutcome {
        let updated = self
            .solver
            .update_P(&self.p_upper)
            .and_then(|()| self.solver.update_q(&self.q))
            .and_then(|()| self.solver.update_b(&self.b));
        match updated {
            Ok(()) => QpOutcome::Solved,
            Err(_) => QpOutcome::Failed(UPDATE_REFUSED),
        }
    }

    /// Solves the program as last set: by the last solution's active set when it passes the optimality
    /// check, else by Clarabel.
    pub fn solve(&mut self) -> QpOutcome {
        if self.warm && self.solve_active_set() {
            self.certified = true;
            return QpOutcome::Solved;
        }
        self.certified = false;
        if let QpOutcome::Failed(refused) = self.push_data() {
            return QpOutcome::Failed(refused);
        }
        self.solver.solve();
        let solution = &self.solver.solution;
        if solution.status != SolverStatus::Solved {
            return QpOutcome::Failed(status_name(solution.status));
        }
        if !solution.x.iter().all(|v| v.is_finite()) || !solution.obj_val.is_finite() {
            return QpOutcome::Failed(NON_FINITE);
        }
        self.x.copy_from_slice(&solution.x);
        self.objective = solution.obj_val;
        // Active: the multiplier outweighs the slack (complementarity makes one of them about 0).
        for ((active, z), s) in self.active.iter_mut().zip(&solution.z).zip(&solution.s) {
            *active = z > s;
        }
        self.warm = true;
        QpOutcome::Solved
    }

    /// The program solved by active sets, from the guess in `active`: each set's equality-constrained program is
    /// solved ([`Self::check_active_set`]); a set whose point is not optimal is changed by one constraint (the
    /// most negative multiplier's constraint released, else the most violated constraint added) and tried
    /// again, at most [`MAX_EXCHANGES`] times. True (and `x`, `objective` set) when a set's point passes the
    /// optimality check, i.e. it is the program's optimum; false: Clarabel is to solve it.
    fn solve_active_set(&mut self) -> bool {
        for _ in 0..=MAX_EXCHANGES {
            match self.check_active_set() {
                Verdict::Optimal => return true,
                Verdict::Release(row) => self.active[row] = false,
                Verdict::Add(row) => self.active[row] = true,
                Verdict::Unsolvable => return false,
            }
        }
        false
    }

    /// The equality-constrained program of the active set in `active`, solved by Gaussian elimination with
    /// partial pivoting on its KKT system `[P Aᵀ; A 0] [u; λ] = [-q; b]`: optimal (and `x`, `objective` set)
    /// when its point meets every constraint and every multiplier is >= 0, else what to change.
    fn check_active_set(&mut self) -> Verdict {
        let n = self.moves;
        self.rows.clear();
        for (row, &active) in self.active.iter().enumerate() {
            if active {
                if self.rows.len() == n {
                    // More active constraints than moves: dependent, not a system to solve.
                    return Verdict::Unsolvable;
                }
                self.rows.push(row);
            }
        }
        let d = n + self.rows.len();
        let kkt = &mut self.kkt[..d * d];
        kkt.fill(0.0);
        for j in 0..n {
            for i in 0..=j {
                let value = self.p_upper[upper_index(i, j)];
                kkt[i * d + j] = value;
                kkt[j * d + i] = value;
            }
        }
        for (k, &row) in self.rows.iter().enumerate() {
            for j in 0..n {
                let value = self.a_dense[row * n + j];
                kkt[(n + k) * d + j] = value;
                kkt[j * d + n + k] = value;
            }
        }
        let rhs = &mut self.kkt_rhs[..d];
        for (r, q) in rhs.iter_mut().zip(&self.q) {
            *r = -q;
        }
        for (k, &row) in self.rows.iter().enumerate() {
            rhs[n + k] = self.b[row];
        }
        if !solve_dense(kkt, rhs, d) {
            return Verdict::Unsolvable;
        }
        let (u, multipliers) = rhs.split_at(n);
        if !u.iter().chain(multipliers).all(|v| v.is_finite()) {
            return Verdict::Unsolvable;
        }
        let most_negative = multipliers
            .iter()
            .enumerate()
            .filter(|(_, &lambda)| lambda < -DUAL_TOLERANCE)
            .min_by(|(_, a), (_, b)| a.total_cmp(b));
        if let Some((k, _)) = most_negative {
            return Verdict::Release(self.rows[k]);
        }
        let most_violated = self
            .a_dense
            .chunks_exact(n)
            .zip(&self.b)
            .map(|(row, b)| row.iter().zip(u).map(|(a, u)| a * u).sum::<f64>() - b)
            .enumerate()
            .filter(|(_, excess)| *excess > PRIMAL_TOLERANCE)
            .max_by(|(_, a), (_, b)| a.total_cmp(b));
        if let Some((row, _)) = most_violated {
            return Verdict::Add(row);
        }
        let mut objective = 0.0;
        for j in 0..n {
            let mut p_u = 0.0;
            for (i, u_i) in u.iter().enumerate() {
                let (low, high) = if i <= j { (i, j) } else { (j, i) };
                p_u += self.p_upper[upper_index(low, high)] * u_i;
            }
            objective += u[j] * (0.5 * p_u + self.q[j]);
        }
        self.x.copy_from_slice(u);
        self.objective = objective;
        Verdict::Optimal
    }

    /// Forgets the active-set guess: the next solve is Clarabel's.
    pub fn forget_active_set(&mut self) {
        self.warm = false;
        self.active.fill(false);
    }

    /// The active-set guess (None: no guess), for an FMU state.
    pub fn active_set(&self) -> Option<&[bool]> {
        self.warm.then_some(&self.active[..])
    }

    /// Takes an active-set guess from [`Self::active_set`] of a program of the same size; refuses another
    /// size and then changes nothing.
    pub fn set_active_set(&mut self, active: Option<&[bool]>) -> Result<(), String> {
        match active {
            None => self.forget_active_set(),
            Some(active) if active.len() == self.active.len() => {
                self.active.copy_from_slice(active);
                self.warm = true;
            }
            Some(active) => {
                return Err(format!(
                    "an active set of {} constraints for a program with {}",
                    active.len(),
                    self.active.len()
                ))
            }
        }
        Ok(())
    }

    /// Whether the last solve was the active set's (Clarabel was not called).
    pub fn certified(&self) -> bool {
        self.certified
    }

    /// The last solution (fractions of the stroke).
    pub fn solution(&self) -> &[f64] {
        &self.x
    }

    /// Clarabel's iteration limit per solve.
    pub fn max_iterations(&self) -> u32 {
        self.max_iterations
    }

    /// Clarabel's iterations on the last solve (0 when the active set solved it).
    pub fn iterations(&self) -> u32 {
        if self.certified {
            0
        } else {
            self.solver.solution.iterations
        }
    }

    /// The last solution's ½ uᵀ P u + qᵀ u.
    pub fn objective(&self) -> f64 {
        self.objective
    }
}

/// The rows: upper bounds, lower bounds (0), rises, falls; every one "A u <= b".
fn constraint_matrix(moves: usize) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(moves + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..moves {
        let mut entry = |row: usize, value: f64| {
            rowval.push(row);
            nzval.push(value);
        };
        entry(j, 1.0);
        entry(moves + j, -1.0);
        entry(2 * moves + j, 1.0);
        if j + 1 < moves {
            entry(2 * moves + j + 1, -1.0);
        }
        entry(3 * moves + j, -1.0);
        if j + 1 < moves {
            entry(3 * moves + j + 1, 1.0);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(4 * moves, moves, colptr, rowval, nzval)
}

/// Solves the `d` x `d` system `matrix x = rhs` (row-major) in place by Gaussian elimination with partial
/// pivoting: `rhs` becomes x. False when a pivot is (relatively) zero.
fn solve_dense(matrix: &mut [f64], rhs: &mut [f64], d: usize) -> bool {
    let scale = matrix.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale <= 0.0 || !scale.is_finite() {
        return false;
    }
    for col in 0..d {
        let pivot_row = (col..d)
            .max_by(|&a, &b| {
                matrix[a * d + col]
                    .abs()
                    .total_cmp(&matrix[b * d + col].abs())
            })
            .unwrap_or(col);
        let pivot = matrix[pivot_row * d + col];
        if pivot.abs() <= PIVOT_TOLERANCE * scale {
            return false;
        }
        if pivot_row != col {
            for j in 0..d {
                matrix.swap(col * d + j, pivot_row * d + j);
            }
            rhs.swap(col, pivot_row);
        }
        for row in col + 1..d {
            let factor = matrix[row * d + col] / pivot;
            if factor == 0.0 {
                continue;
            }
            for j in col..d {
                matrix[row * d + j] -= factor * matrix[col * d + j];
            }
            rhs[row] -= factor * rhs[col];
        }
    }
    for row in (0..d).rev() {
        let mut value = rhs[row];
        for j in row + 1..d {
            value -= matrix[row * d + j] * rhs[j];
        }
        rhs[row] = value / matrix[row * d + row];
    }
    true
}

fn fill_rhs(bounds: &PedalBounds, b: &mut [f64]) {
    let moves = bounds.upper.len();
    for j in 0..moves {
        b[j] = bounds.upper[j];
        b[moves + j] = 0.0;
        b[2 * moves + j] = bounds.rise[j];
        b[3 * moves + j] = bounds.fall[j];
    }
    // Move 0 is measured from the pedal now: u_0 <= now + rise_0, -u_0 <= -now + fall_0.
    b[2 * moves] += bounds.now;
    b[3 * moves] -= bounds.now;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// minimise (u0 - 0.3)² + (u1 - 2)² + (u2 - 0.9)²: unconstrained at (0.3, 2, 0.9). The upper bound holds
    /// u1 at 1; the rise into move 1 (at most 0.5) then lifts u0 to 0.5, the fall into move 2 (at most 0.05)
    /// holds u2 at 0.95. KKT: multipliers 0.4 (rise), 0.1 (fall), 1.5 (upper bound), all positive.
    #[test]
    fn the_qp_finds_the_known_optimum_of_a_tiny_case() {
        let mut qp = PedalQp::new(3, 50);
        let mut p = vec![0.0; 6];
        for j in 0..3 {
            p[upper_index(j, j)] = 2.0;
        }
        let q = [-0.6, -4.0, -1.8];
        let bounds = PedalBounds {
            upper: vec![1.0, 1.0, 1.0],
            rise: vec![1.0, 0.5, 1.0],
            fall: vec![1.0, 1.0, 0.05],
            now: 0.2,
        };
        qp.set_data(&p, &q, &bounds);
        assert_eq!(qp.solve(), QpOutcome::Solved);
        let u = qp.solution();
        for (got, want) in u.iter().zip([0.5, 1.0, 0.95]) {
            assert!((got - want).abs() < 1e-6, "{u:?}");
        }
        // The objective is ½ uᵀ P u + qᵀ u at that point.
        let objective: f64 = u.iter().zip(q).map(|(u, q)| u * u + q * u).sum();
        assert!((qp.objective() - objective).abs() < 1e-6);
    }

    #[test]
    fn the_same_solver_takes_new_data_each_sample() {
        let mut qp = PedalQp::new(2, 50);
        let p = [2.0, 0.0, 2.0];
        for target in [0.1, 0.6, 0.35] {
            let q = [-2.0 * target, -2.0 * target];
            qp.set_data(&p, &q, &PedalBounds::open(2));
            assert_eq!(qp.solve(), QpOutcome::Solved);
            assert!((qp.solution()[1] - target).abs() < 1e-6);
        }
    }

    #[test]
    fn an_iteration_limit_of_one_is_reported_as_a_failure() {
        let mut qp = PedalQp::new(3, 1);
        let p = [2.0, 0.0, 2.0, 0.0, 0.0, 2.0];
        qp.set_data(&p, &[-1.0, -4.0, 3.0], &PedalBounds::open(3));
        assert_eq!(qp.solve(), QpOutcome::Failed("MaxIterations"));
    }

    /// The tiny case of the first test, solved again with slightly moved data: the active set (the upper bound
    /// on u1, the rise into move 1, the fall into move 2) stays, so the warm start solves it without Clarabel,
    /// exactly; data that move the optimum off a bound go back to Clarabel.
    #[test]
    fn the_last_active_set_solves_the_next_program_when_it_still_holds() {
        let mut qp = PedalQp::new(3, 50);
        let mut p = vec![0.0; 6];
        for j in 0..3 {
            p[upper_index(j, j)] = 2.0;
        }
        let bounds = PedalBounds {
            upper: vec![1.0, 1.0, 1.0],
            rise: vec![1.0, 0.5, 1.0],
            fall: vec![1.0, 1.0, 0.05],
            now: 0.2,
        };
        qp.set_data(&p, &[-0.6, -4.0, -1.8], &bounds);
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!(!qp.certified(), "the first solve is Clarabel's");
        // Same active set: u = (0.5, 1, 0.95) still; the objective moves with q.
        let q = [-0.62, -4.1, -1.85];
        qp.set_data(&p, &q, &bounds);
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!(qp.certified(), "the active set still holds");
        assert_eq!(qp.iterations(), 0);
        for (got, want) in qp.solution().iter().zip([0.5, 1.0, 0.95]) {
            assert!((got - want).abs() < 1e-12, "{:?}", qp.solution());
        }
        let objective: f64 = [0.5, 1.0, 0.95]
            .iter()
            .zip(q)
            .map(|(u, q)| u * u + q * u)
            .sum();
        assert!((qp.objective() - objective).abs() < 1e-12);
        // Unconstrained optimum inside: the old active set's multipliers turn negative; releasing those
        // constraints one at a time finds the (empty) new set, exactly, without Clarabel.
        qp.set_data(&p, &[-0.6, -0.8, -0.8], &bounds);
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!(qp.certified(), "the exchanges find the new active set");
        for (got, want) in qp.solution().iter().zip([0.3, 0.4, 0.4]) {
            assert!((got - want).abs() < 1e-12, "{:?}", qp.solution());
        }
        // And that (empty) active set then solves the next interior case.
        qp.set_data(&p, &[-0.62, -0.82, -0.8], &bounds);
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert!(qp.certified());
        for (got, want) in qp.solution().iter().zip([0.31, 0.41, 0.4]) {
            assert!((got - want).abs() < 1e-12, "{:?}", qp.solution());
        }
    }

    /// Random programs of 8 moves, each solved warm (from the last one's active set) and by a fresh Clarabel:
    /// the same optimum, whichever solved it, and the warm path certifies most of them.
    #[test]
    fn the_warm_path_finds_clarabels_optimum_on_random_programs() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1_u64 << 53) as f64
        };
        let moves = 8;
        let mut warm = PedalQp::new(moves, 50);
        let mut certified = 0;
        let mut q_base: Vec<f64> = (0..moves).map(|_| -2.0 * uniform()).collect();
        for _ in 0..400 {
            // P = L Lᵀ + 0.1 I with small off-diagonal coupling, as a prediction's Hessian is.
            let mut p = vec![0.0; moves * (moves + 1) / 2];
            for j in 0..moves {
                for i in 0..=j {
                    p[upper_index(i, j)] = if i == j {
                        1.0 + uniform()
                    } else {
                        0.1 * (uniform() - 0.5)
                    };
                }
            }
            // q drifts, as from one sample to the next, with an occasional jump.
            let jump = uniform() < 0.05;
            for q in &mut q_base {
                *q += if jump { 2.0 } else { 0.2 } * (uniform() - 0.5);
            }
            // Feasible always: holding the pedal where it is (at most 0.5) meets every bound.
            let bounds = PedalBounds {
                upper: (0..moves)
                    .map(|_| if uniform() < 0.1 { 0.6 } else { 1.0 })
                    .collect(),
                rise: (0..moves).map(|_| 0.05 + 0.3 * uniform()).collect(),
                fall: (0..moves).map(|_| 0.05 + 0.3 * uniform()).collect(),
                now: 0.5 * uniform(),
            };
            warm.set_data(&p, &q_base, &bounds);
            let mut fresh = PedalQp::new(moves, 50);
            fresh.set_data(&p, &q_base, &bounds);
            assert_eq!(warm.solve(), QpOutcome::Solved);
            assert_eq!(fresh.solve(), QpOutcome::Solved);
            assert!(!fresh.certified());
            certified += usize::from(warm.certified());
            // Clarabel's point is within its tolerances (1e-6 on the gap: about 1e-4 on a pedal near a
            // weakly held bound), the certified one exact.
            for (a, b) in warm.solution().iter().zip(fresh.solution()) {
                assert!(
                    (a - b).abs() < 1e-3,
                    "{:?} vs {:?}",
                    warm.solution(),
                    fresh.solution()
                );
            }
            // The exact optimum is never worse than Clarabel's point (which may be infeasible by 1e-6 at
            // most), nor far better.
            let gap = fresh.objective() - warm.objective();
            assert!(
                (-1e-6..1e-4).contains(&gap),
                "{} vs {}",
                warm.objective(),
                fresh.objective()
            );
        }
        assert!(certified > 200, "{certified} of 400 certified");
    }

    #[test]
    fn a_clone_solves_alike() {
        let mut qp = PedalQp::new(2, 50);
        qp.set_data(&[2.0, 0.5, 2.0], &[-1.0, -0.4], &PedalBounds::open(2));
        let mut copy = qp.clone();
        assert_eq!(qp.solve(), QpOutcome::Solved);
        assert_eq!(copy.solve(), QpOutcome::Solved);
        assert_eq!(qp.solution(), copy.solution());
    }
}
