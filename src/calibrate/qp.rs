//! A small dense front end to the clarabel interior-point solver.
//!
//! Every optimisation in calibration is a convex quadratic programme in
//! clarabel's standard form:
//!
//! ```text
//! minimise    ½ xᵀ P x + qᵀ x
//! subject to  A x + s = b,   s ∈ K,
//! ```
//!
//! with `P = Pᵀ ⪰ 0` and `K` a product of the zero cone (equality rows,
//! `s = 0`) and the non-negative orthant (inequality rows, `s ≥ 0`, i.e.
//! `aᵢᵀ x ≤ bᵢ`). The problems here have at most a few dozen variables, so they
//! are built densely and converted to clarabel's compressed-column matrices.
//!
//! Each constraint row carries a label. After a solve, [`QpSolution::binding`]
//! names the rows that matter: for a solved problem the active inequalities
//! (zero slack, positive multiplier); for a primal-infeasible problem an
//! irreducible infeasible subset of rows found by a deletion filter (clarabel's
//! Farkas certificate `z` is an interior point of the dual cone and so weights
//! every row, including harmless ones, and cannot name the culprits alone).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use serde::Serialize;

/// Whether a constraint row is an equality or a `≤` inequality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// `aᵀx = b`.
    Equal,
    /// `aᵀx ≤ b`.
    AtMost,
}

/// One labelled linear constraint row.
#[derive(Debug, Clone)]
pub struct Row {
    /// Coefficients `a` (length n).
    pub a: Vec<f64>,
    /// Right-hand side `b`.
    pub b: f64,
    /// Equality or inequality.
    pub kind: RowKind,
    /// Human-readable name used when the row binds.
    pub label: String,
}

/// A dense convex QP: minimise ½xᵀPx + qᵀx subject to labelled linear rows.
#[derive(Debug, Clone)]
pub struct QpProblem {
    /// Number of decision variables.
    pub n: usize,
    /// Hessian, dense row-major n×n, symmetric positive semidefinite.
    pub p: Vec<Vec<f64>>,
    /// Linear cost, length n.
    pub q: Vec<f64>,
    /// Constraint rows.
    pub rows: Vec<Row>,
}

/// Solver outcome, mirroring [`clarabel::solver::SolverStatus`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum QpStatus {
    /// Solved to full accuracy.
    Solved,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Constraints cannot all hold.
    PrimalInfeasible,
    /// Constraints cannot all hold (reduced accuracy certificate).
    AlmostPrimalInfeasible,
    /// Objective unbounded below.
    DualInfeasible,
    /// Objective unbounded below (reduced accuracy certificate).
    AlmostDualInfeasible,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical failure inside the solver.
    NumericalError,
    /// The solver stopped making progress.
    InsufficientProgress,
    /// The problem data were rejected before solving (dimension mismatch, NaN).
    BadData,
}

impl QpStatus {
    /// True for `Solved` and `AlmostSolved`.
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Solved | QpStatus::AlmostSolved)
    }

    /// True for a (possibly reduced-accuracy) primal infeasibility certificate.
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            QpStatus::PrimalInfeasible | QpStatus::AlmostPrimalInfeasible
        )
    }

    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => QpStatus::PrimalInfeasible,
            SolverStatus::AlmostPrimalInfeasible => QpStatus::AlmostPrimalInfeasible,
            SolverStatus::DualInfeasible => QpStatus::DualInfeasible,
            SolverStatus::AlmostDualInfeasible => QpStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => QpStatus::MaxIterations,
            SolverStatus::MaxTime => QpStatus::MaxTime,
            SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
            _ => QpStatus::NumericalError,
        }
    }
}

impl std::fmt::Display for QpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// The result of [`QpProblem::solve`].
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// Solver status.
    pub status: QpStatus,
    /// Primal solution (a certificate, not a solution, unless solved).
    pub x: Vec<f64>,
    /// ½xᵀPx + qᵀx at `x`.
    pub objective: f64,
    /// Labels of the binding rows (see the module doc), deduplicated, in row order.
    pub binding: Vec<String>,
    /// Interior-point iterations used.
    pub iterations: u32,
}

/// Clarabel's raw output, rows in cone order.
struct Raw {
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    /// `order[k]` is the index in `QpProblem::rows` of cone row `k`.
    order: Vec<usize>,
    iterations: u32,
}

/// Convert a dense matrix to clarabel's CSC form, keeping only non-zeros and,
/// when `upper_only`, only the upper triangle (clarabel's convention for P).
fn to_csc(
    rows: usize,
    cols: usize,
    dense: &dyn Fn(usize, usize) -> f64,
    upper_only: bool,
) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(cols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..cols {
        let last = if upper_only { (j + 1).min(rows) } else { rows };
        for i in 0..last {
            let v = dense(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}

impl QpProblem {
    /// An unconstrained problem with zero cost over `n` variables.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            p: vec![vec![0.0; n]; n],
            q: vec![0.0; n],
            rows: Vec::new(),
        }
    }

    /// Add `½ w (jᵀx + r0)²` to the objective (a weighted least-squares residual).
    pub fn add_square(&mut self, w: f64, j: &[f64], r0: f64) {
        for (i, ji) in j.iter().enumerate() {
            for (k, jk) in j.iter().enumerate() {
                self.p[i][k] += w * ji * jk;
            }
            self.q[i] += w * ji * r0;
        }
    }

    /// Add the row `aᵀx ≤ b`.
    pub fn at_most(&mut self, a: Vec<f64>, b: f64, label: impl Into<String>) {
        self.rows.push(Row {
            a,
            b,
            kind: RowKind::AtMost,
            label: label.into(),
        });
    }

    /// Add the row `aᵀx = b`.
    pub fn equal(&mut self, a: Vec<f64>, b: f64, label: impl Into<String>) {
        self.rows.push(Row {
            a,
            b,
            kind: RowKind::Equal,
            label: label.into(),
        });
    }

    /// Bound variable `i` to `lo ≤ xᵢ ≤ hi` (two labelled rows; an equality when lo == hi).
    pub fn bound(&mut self, i: usize, lo: f64, hi: f64, name: &str) {
        let mut e = vec![0.0; self.n];
        e[i] = 1.0;
        if lo == hi {
            self.equal(e, lo, format!("{name} fixed at {lo}"));
            return;
        }
        let mut neg = e.clone();
        neg[i] = -1.0;
        self.at_most(e, hi, format!("{name} ≤ {hi}"));
        self.at_most(neg, -lo, format!("{name} ≥ {lo}"));
    }

    /// Solve with clarabel (quiet, default tolerances). Never panics: bad data
    /// comes back as [`QpStatus::BadData`].
    pub fn solve(&self) -> QpSolution {
        let (status, raw) = self.solve_raw();
        let Some(raw) = raw else {
            return QpSolution {
                status,
                x: vec![f64::NAN; self.n],
                objective: f64::NAN,
                binding: Vec::new(),
                iterations: 0,
            };
        };
        let objective = if status.is_solved() {
            self.objective(&raw.x)
        } else {
            f64::NAN
        };
        let mut rows: Vec<usize> = Vec::new();
        if status.is_solved() {
            for (k, &row) in raw.order.iter().enumerate() {
                let r = &self.rows[row];
                // Active: an inequality at its limit with a positive multiplier.
                if r.kind == RowKind::AtMost
                    && raw.s[k] <= 1e-6 * (1.0 + r.b.abs())
                    && raw.z[k] > 1e-7
                {
                    rows.push(row);
                }
            }
            rows.sort_unstable();
        } else if status.is_infeasible() {
            rows = self.conflicting_rows();
        }
        let mut binding: Vec<String> = Vec::new();
        for row in rows {
            let label = &self.rows[row].label;
            if !binding.contains(label) {
                binding.push(label.clone());
            }
        }
        QpSolution {
            status,
            x: raw.x,
            objective,
            binding,
            iterations: raw.iterations,
        }
    }

    /// One clarabel solve; `None` when the data were rejected.
    fn solve_raw(&self) -> (QpStatus, Option<Raw>) {
        let n = self.n;
        let finite = self
            .p
            .iter()
            .flatten()
            .chain(&self.q)
            .all(|v| v.is_finite())
            && self
                .rows
                .iter()
                .all(|r| r.b.is_finite() && r.a.iter().all(|v| v.is_finite()));
        if !finite
            || self.p.len() != n
            || self.p.iter().any(|r| r.len() != n)
            || self.q.len() != n
            || self.rows.iter().any(|r| r.a.len() != n)
        {
            return (QpStatus::BadData, None);
        }
        // Equalities first (zero cone), then inequalities (non-negative cone).
        let order: Vec<usize> = (0..self.rows.len())
            .filter(|&i| self.rows[i].kind == RowKind::Equal)
            .chain((0..self.rows.len()).filter(|&i| self.rows[i].kind == RowKind::AtMost))
            .collect();
        let n_eq = order
            .iter()
            .filter(|&&i| self.rows[i].kind == RowKind::Equal)
            .count();
        let m = order.len();
        // Symmetrise P so that the upper triangle is the average of both halves.
        let p = to_csc(n, n, &|i, j| 0.5 * (self.p[i][j] + self.p[j][i]), true);
        let a = to_csc(m, n, &|i, j| self.rows[order[i]].a[j], false);
        let b: Vec<f64> = order.iter().map(|&i| self.rows[i].b).collect();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        if n_eq > 0 {
            cones.push(ZeroConeT(n_eq));
        }
        if m > n_eq {
            cones.push(NonnegativeConeT(m - n_eq));
        }
        let settings = DefaultSettings::<f64> {
            verbose: false,
            ..DefaultSettings::default()
        };
        let Ok(mut solver) = DefaultSolver::new(&p, &self.q, &a, &b, &cones, settings) else {
            return (QpStatus::BadData, None);
        };
        solver.solve();
        let sol = &solver.solution;
        let raw = Raw {
            x: sol.x.clone(),
            s: sol.s.clone(),
            z: sol.z.clone(),
            order,
            iterations: sol.iterations,
        };
        (QpStatus::from_clarabel(sol.status), Some(raw))
    }

    /// An irreducible infeasible subset of the rows, by the deletion filter
    /// (Chinneck): drop each row in turn and keep it out when the rest stays
    /// infeasible. The rows left cannot all hold, but any proper subset can.
    /// Each test is a feasibility problem (P = 0, q = 0); the problems here
    /// are small, so the O(m) solves are cheap.
    fn conflicting_rows(&self) -> Vec<usize> {
        let mut keep: Vec<bool> = vec![true; self.rows.len()];
        for i in 0..self.rows.len() {
            keep[i] = false;
            let mut trial = QpProblem::new(self.n);
            trial.rows = (0..self.rows.len())
                .filter(|&j| keep[j])
                .map(|j| self.rows[j].clone())
                .collect();
            if !trial.solve_status().is_infeasible() {
                keep[i] = true;
            }
        }
        (0..self.rows.len()).filter(|&i| keep[i]).collect()
    }

    /// Status of the feasibility problem (no objective) over the same rows.
    fn solve_status(&self) -> QpStatus {
        let mut plain = self.clone();
        plain.p = vec![vec![0.0; self.n]; self.n];
        plain.q = vec![0.0; self.n];
        plain.solve_raw().0
    }

    /// ½xᵀPx + qᵀx.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let mut v = 0.0;
        for i in 0..self.n {
            v += self.q[i] * x[i];
            for j in 0..self.n {
                v += 0.5 * x[i] * self.p[i][j] * x[j];
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½(6x² + 4y²) − x − 4y s.t. x − 2y = 0, |x|,|y| ≤ 1 (clarabel's example).
    /// By hand: x = 2y, cost ½(24y² + 4y²) − 6y = 14y² − 6y → y = 3/14, x = 3/7;
    /// the bounds are inactive.
    #[test]
    fn equality_constrained_qp_matches_hand_solution() {
        let mut qp = QpProblem::new(2);
        qp.p = vec![vec![6.0, 0.0], vec![0.0, 4.0]];
        qp.q = vec![-1.0, -4.0];
        qp.equal(vec![1.0, -2.0], 0.0, "x = 2y");
        qp.bound(0, -1.0, 1.0, "x");
        qp.bound(1, -1.0, 1.0, "y");
        let s = qp.solve();
        assert_eq!(s.status, QpStatus::Solved);
        assert!((s.x[0] - 3.0 / 7.0).abs() < 1e-7, "{:?}", s.x);
        assert!((s.x[1] - 3.0 / 14.0).abs() < 1e-7, "{:?}", s.x);
        assert!(s.binding.is_empty(), "{:?}", s.binding);
    }

    /// min ½(x − 3)² s.t. x ≤ 1: the bound is active, x = 1, multiplier 2.
    #[test]
    fn active_bound_is_reported_as_binding() {
        let mut qp = QpProblem::new(1);
        qp.add_square(1.0, &[1.0], -3.0);
        qp.bound(0, -5.0, 1.0, "x");
        let s = qp.solve();
        assert_eq!(s.status, QpStatus::Solved);
        assert!((s.x[0] - 1.0).abs() < 1e-7);
        assert_eq!(s.binding, vec!["x ≤ 1".to_string()]);
        // Objective ½(x−3)² − ½·9 (constant dropped) = ½·4 − 4.5 = −2.5.
        assert!((s.objective + 2.5).abs() < 1e-6);
    }

    /// x ≥ 2 and x ≤ 1 cannot both hold: status and both rows are reported.
    #[test]
    fn infeasible_problem_names_conflicting_rows() {
        let mut qp = QpProblem::new(2);
        qp.add_square(1.0, &[1.0, 0.0], 0.0);
        qp.add_square(1.0, &[0.0, 1.0], 0.0);
        qp.at_most(vec![-1.0, 0.0], -2.0, "x ≥ 2");
        qp.at_most(vec![1.0, 0.0], 1.0, "x ≤ 1");
        qp.bound(1, -1.0, 1.0, "y");
        let s = qp.solve();
        assert!(s.status.is_infeasible(), "{:?}", s.status);
        assert!(s.binding.contains(&"x ≥ 2".to_string()), "{:?}", s.binding);
        assert!(s.binding.contains(&"x ≤ 1".to_string()), "{:?}", s.binding);
        assert!(
            !s.binding.iter().any(|l| l.starts_with('y')),
            "{:?}",
            s.binding
        );
    }

    #[test]
    fn nan_data_is_reported_not_panicked() {
        let mut qp = QpProblem::new(1);
        qp.q[0] = f64::NAN;
        assert_eq!(qp.solve().status, QpStatus::BadData);
    }
}
