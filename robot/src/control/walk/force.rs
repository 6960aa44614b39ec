//! Stance-force distribution: which ground reaction each stance foot is told to
//! push, so that together they give the body the wrench the walk wants with the
//! least joint torque.
//!
//! The walk's reference distribution (its stance weights w_i, Σ w_i = 1) gives
//! foot i the share f_i^ref = w_i F of the total force F; together those push
//! the net wrench (F, M_ref = Σ r_i × f_i^ref) on the body. With two or more
//! feet on the ground many other force sets push the same wrench: they differ
//! by internal forces (the feet squeezing or spreading against the floor),
//! which move nothing but change every joint torque. This module picks, by a
//! small convex quadratic programme (clarabel),
//!
//! ```text
//! minimise   W (‖Σ f_i − F‖² / s² + ‖Σ r_i × f_i − M_ref‖² / (s ℓ)²)        (net wrench)
//!          + w_τ Σ ‖A_i f_i‖² / (s ℓ)²                                     (joint torque)
//!          + w_r Σ ‖f_i − f_i^ref‖² / s²                                   (stay near the reference)
//! subject to f_z,i ≥ 0,  |f_x,i|, |f_y,i| ≤ μ f_z,i                        (friction pyramid)
//!            |A_i f_i|_k ≤ ρ τ_max,k                                       (effort, where the model gives one)
//! ```
//!
//! with τ_i = −A_i f_i the joint torques of leg i for foot force f_i
//! (A_i = J_iᵀ R_wbᵀ, J_i the foot Jacobian in the base frame), s = |F| and
//! ℓ the lever scale (the mean foot distance from the base origin), W =
//! [`WRENCH_WEIGHT`]. The joint
//! torque term is the paper's winding loss (τ/(G k_t))² R up to a constant, so
//! minimising it minimises the copper loss of the stance feed-forward.
//! Moments are taken about the base origin; since Σ (f_i − f_i^ref) ≈ 0 the
//! point does not matter. When the programme fails (infeasible torque
//! limits, a solver error) the reference distribution is used.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Weight of the net-wrench residual (-): far above the torque weights in use, so
/// that the distribution changes the internal forces and keeps the net wrench
/// (the body's motion) unless the effort bounds leave no other way.
pub const WRENCH_WEIGHT: f64 = 1e3;

/// One stance foot as the distribution sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceFoot {
    /// Foot point relative to the base origin, world axes (m).
    pub r_m: Vector3<f64>,
    /// A = Jᵀ R_wbᵀ: joint torques of the leg τ = −A f for a world-frame foot force f (m).
    pub torque_map_m: Matrix3<f64>,
    /// The reference force of this foot, world (N).
    pub reference_n: Vector3<f64>,
    /// Bound on each joint's |τ| from the feed-forward (N m); infinite: none.
    pub torque_bound_nm: [f64; 3],
}

/// Weights and limits of the distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistributionWeights {
    /// w_τ: weight of the joint torques against the net-wrench residual (-); 0: the reference.
    pub torque_weight: f64,
    /// w_r: weight of the departure from the reference (-).
    pub reference_weight: f64,
    /// μ: friction coefficient of the pyramid (-).
    pub friction_coefficient: f64,
}

/// The distributed forces (world, N), one per foot, or `None` when the
/// programme did not solve (the caller then keeps the reference).
pub fn distribute(feet: &[StanceFoot], weights: &DistributionWeights) -> Option<Vec<Vector3<f64>>> {
    let n = feet.len();
    if n == 0 || weights.torque_weight <= 0.0 {
        return None;
    }
    let force: Vector3<f64> = feet.iter().map(|f| f.reference_n).sum();
    let moment: Vector3<f64> = feet.iter().map(|f| f.r_m.cross(&f.reference_n)).sum();
    let s = force.norm().max(1e-6);
    let lever = (feet.iter().map(|f| f.r_m.norm()).sum::<f64>() / n as f64).max(1e-3);
    let nv = 3 * n;
    // Least-squares rows, each a block row over the variables.
    let mut p = DMatrix::<f64>::zeros(nv, nv);
    let mut q = DVector::<f64>::zeros(nv);
    // net force: Σ f_i − F
    let mut g = DMatrix::<f64>::zeros(3, nv);
    let mut h = DMatrix::<f64>::zeros(3, nv);
    for (i, foot) in feet.iter().enumerate() {
        g.view_mut((0, 3 * i), (3, 3))
            .copy_from(&Matrix3::identity());
        h.view_mut((0, 3 * i), (3, 3))
            .copy_from(&foot.r_m.cross_matrix());
    }
    let wf = WRENCH_WEIGHT / (s * s);
    let wm = WRENCH_WEIGHT / (s * lever).powi(2);
    p += wf * g.transpose() * &g + wm * h.transpose() * &h;
    q -= wf * g.transpose() * force + wm * h.transpose() * moment;
    let wt = weights.torque_weight / (s * lever).powi(2);
    let wr = weights.reference_weight / (s * s);
    for (i, foot) in feet.iter().enumerate() {
        let a = foot.torque_map_m;
        let block = wt * a.transpose() * a + wr * Matrix3::identity();
        let mut view = p.view_mut((3 * i, 3 * i), (3, 3));
        view += block;
        let mut qv = q.rows_mut(3 * i, 3);
        qv -= wr * foot.reference_n;
    }
    // Inequalities A x ≤ b (clarabel: A x + s = b, s ≥ 0).
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    let mu = weights.friction_coefficient;
    for (i, foot) in feet.iter().enumerate() {
        let (x, y, z) = (3 * i, 3 * i + 1, 3 * i + 2);
        rows.push((vec![(z, -1.0)], 0.0));
        for axis in [x, y] {
            rows.push((vec![(axis, 1.0), (z, -mu)], 0.0));
            rows.push((vec![(axis, -1.0), (z, -mu)], 0.0));
        }
        for k in 0..3 {
            let bound = foot.torque_bound_nm[k];
            if bound.is_finite() {
                let row: Vec<(usize, f64)> = (0..3)
                    .map(|c| (3 * i + c, foot.torque_map_m[(k, c)]))
                    .collect();
                let neg: Vec<(usize, f64)> = row.iter().map(|&(c, v)| (c, -v)).collect();
                rows.push((row, bound));
                rows.push((neg, bound));
            }
        }
    }
    let m = rows.len();
    // clarabel takes the upper triangle of P
    let p_rows: Vec<Vec<f64>> = (0..nv)
        .map(|i| (0..nv).map(|j| 0.5 * (p[(i, j)] + p[(j, i)])).collect())
        .collect();
    let p_csc = CscMatrix::from(p_rows.iter().map(|r| r.iter())).to_triu();
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    for (r, (entries, _)) in rows.iter().enumerate() {
        for &(c, v) in entries {
            ri.push(r);
            ci.push(c);
            vals.push(v);
        }
    }
    let a_csc = CscMatrix::new_from_triplets(m, nv, ri, ci, vals);
    let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
    let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(m)];
    let settings = DefaultSettings::<f64> {
        verbose: false,
        ..DefaultSettings::default()
    };
    let q_vec: Vec<f64> = q.iter().copied().collect();
    let mut solver = DefaultSolver::new(&p_csc, &q_vec, &a_csc, &b, &cones, settings).ok()?;
    solver.solve();
    let sol = &solver.solution;
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) || sol.x.iter().any(|v| !v.is_finite())
    {
        return None;
    }
    Some(
        (0..n)
            .map(|i| Vector3::new(sol.x[3 * i], sol.x[3 * i + 1], sol.x[3 * i + 2]))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(torque_weight: f64) -> DistributionWeights {
        DistributionWeights {
            torque_weight,
            reference_weight: 1e-4,
            friction_coefficient: 0.8,
        }
    }

    /// Two feet under a body, each leg a planar lever whose joint torque is the
    /// foot force times its lever: A = [[0, 0, ℓ_z], …]. The net wrench stays the
    /// reference's and the torque drops by the squeeze the closed form predicts.
    #[test]
    fn internal_forces_cut_the_torque_and_keep_the_net_wrench() {
        // One joint per leg that matters: τ = a f_z ∓ b f_x (lever a horizontal,
        // b vertical, mirrored for the second leg); the two feet at ±0.3 m in x.
        let (a, b) = (0.15, 0.3);
        let leg = |sign: f64| {
            let mut m = Matrix3::zeros();
            m[(1, 0)] = -b * sign;
            m[(1, 2)] = a;
            m
        };
        let feet = [
            StanceFoot {
                r_m: Vector3::new(0.3, 0.0, -0.3),
                torque_map_m: leg(1.0),
                reference_n: Vector3::new(0.0, 0.0, 50.0),
                torque_bound_nm: [f64::INFINITY; 3],
            },
            StanceFoot {
                r_m: Vector3::new(-0.3, 0.0, -0.3),
                torque_map_m: leg(-1.0),
                reference_n: Vector3::new(0.0, 0.0, 50.0),
                torque_bound_nm: [f64::INFINITY; 3],
            },
        ];
        assert!(distribute(&feet, &weights(0.0)).is_none());
        let f = distribute(&feet, &weights(1.0)).expect("solves");
        let net: Vector3<f64> = f.iter().sum();
        assert!((net - Vector3::new(0.0, 0.0, 100.0)).norm() < 0.5, "{net}");
        let moment: Vector3<f64> = feet.iter().zip(&f).map(|(ft, f)| ft.r_m.cross(f)).sum();
        assert!(moment.norm() < 0.2, "{moment}");
        // τ = 50 a ∓ f_x b: zero at f_x = ±50 a / b = ±25 N (the feet spread).
        let tau: Vec<f64> = feet
            .iter()
            .zip(&f)
            .map(|(ft, f)| (ft.torque_map_m * f).norm())
            .collect();
        assert!(tau.iter().all(|t| *t < 0.5), "{tau:?} {f:?}");
        assert!(
            (f[0].x - 25.0).abs() < 1.0 && (f[1].x + 25.0).abs() < 1.0,
            "{f:?}"
        );
        // friction: μ = 0.2 allows only 10 N of squeeze
        let tight = DistributionWeights {
            friction_coefficient: 0.2,
            ..weights(1.0)
        };
        let f = distribute(&feet, &tight).expect("solves");
        assert!(f.iter().all(|f| f.x.abs() <= 0.2 * f.z + 1e-3), "{f:?}");
    }

    /// A torque bound the reference breaks is met by the distribution.
    #[test]
    fn the_effort_bound_holds() {
        let mut m = Matrix3::zeros();
        m[(1, 2)] = 0.2;
        m[(1, 0)] = -0.3;
        let mut m2 = Matrix3::zeros();
        m2[(1, 2)] = 0.2;
        m2[(1, 0)] = 0.3;
        let feet = [
            StanceFoot {
                r_m: Vector3::new(0.3, 0.0, -0.3),
                torque_map_m: m,
                reference_n: Vector3::new(0.0, 0.0, 100.0),
                torque_bound_nm: [f64::INFINITY, 5.0, f64::INFINITY],
            },
            StanceFoot {
                r_m: Vector3::new(-0.3, 0.0, -0.3),
                torque_map_m: m2,
                reference_n: Vector3::new(0.0, 0.0, 100.0),
                torque_bound_nm: [f64::INFINITY, 5.0, f64::INFINITY],
            },
        ];
        // the reference asks 20 N m of each leg
        let f = distribute(&feet, &weights(1e-6)).expect("solves");
        for (ft, f) in feet.iter().zip(&f) {
            assert!((ft.torque_map_m * f)[1].abs() <= 5.0 + 1e-3, "{f}");
        }
        let net: Vector3<f64> = f.iter().sum();
        assert!((net.z - 200.0).abs() < 1.0, "{net}");
    }
}
