//! The contact and joint-limit solve of one step, by projected Gauss–Seidel on
//! the Delassus matrix (Stewart & Trinkle 1996; Anitescu & Potra 1997), in named
//! phases:
//!
//! 1. [`ReducedArticulation::assemble_rows`]: the rows — per contact a normal
//!    row and two friction rows (world z, x, y), per joint past (or about to
//!    pass) a bound a limit row — and each row's target velocity b;
//! 2. [`ReducedArticulation::jacobian_rows`]: the rows' Jacobian J and
//!    Z = L⁻ᵀJᵀ from the factorised mass matrix;
//! 3. [`delassus`] A = J H⁻¹ Jᵀ = Z D⁻¹ Zᵀ and [`free_row_velocities`]
//!    w₀ = J u*;
//! 4. [`warm_start`]: each row's impulse from the last step's, by contact key;
//! 5. [`gauss_seidel`]: sweeps over the rows, each normal and limit row
//!    projected onto λ ≥ 0 and each contact's friction pair onto the Coulomb
//!    disc by [`friction_block`];
//! 6. [`ReducedArticulation::apply_impulses`]: u⁺ = u* + H⁻¹Jᵀλ;
//! 7. [`ReducedArticulation::record_outputs`]: the floor's force on every body
//!    and the warm-start memory.

use super::ReducedArticulation;
use super::contacts::{BodyContact, Contact, ContactKey, row_target};
use nalgebra::Vector3;

/// One constraint row's bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RowKind {
    /// Contact normal (its two friction rows follow it).
    Normal,
    /// Friction row (the first or second tangent).
    Tangent,
    /// Joint-limit row of joint `joint` (model joint order), at its upper bound
    /// (the row is −q̇) or its lower one (+q̇).
    Limit { joint: usize, upper: bool },
}

/// The warm-start memory of one step: each contact's (normal, tangent x,
/// tangent y) impulse by key, and each active limit's impulse by (joint, upper).
pub(super) type ContactMemory = Vec<(ContactKey, [f64; 3])>;
/// See [`ContactMemory`].
pub(super) type LimitMemory = Vec<((usize, bool), f64)>;

/// The assembled constraint problem of one step: find λ with
/// w = w₀ + A λ, 0 ≤ λ_n ⊥ (w_n − b) ≥ 0 per normal and limit row, and per
/// contact |λ_t| ≤ μ λ_n with λ_t opposite the slip when sliding.
#[derive(Debug, Clone, Copy)]
pub(super) struct RowProblem<'a> {
    /// Delassus matrix A (rows × rows, row-major, symmetric).
    pub(super) a: &'a [f64],
    /// Row velocities without constraint impulses, w₀ = J u*.
    pub(super) w0: &'a [f64],
    /// Target velocity b of each row (0 for friction rows).
    pub(super) target: &'a [f64],
    /// Number of contacts; rows 3c, 3c+1, 3c+2 are contact c's, the rest are
    /// limit rows.
    pub(super) contacts: usize,
    /// Coulomb friction coefficient μ.
    pub(super) mu: f64,
    /// Sweeps at most.
    pub(super) max_iterations: usize,
    /// A sweep whose largest row-velocity change is below this ends the solve.
    pub(super) tolerance_mps: f64,
}

impl RowProblem<'_> {
    fn rows(&self) -> usize {
        self.w0.len()
    }
}

/// A = Z D⁻¹ Zᵀ, with Z (`rows` × `n`, row-major) and D⁻¹ (`inv_d`, length n):
/// the Delassus matrix J H⁻¹ Jᵀ when Z = L⁻ᵀJᵀ and H = LᵀDL. Into `a`
/// (rows × rows, both triangles).
pub(super) fn delassus(z: &[f64], inv_d: &[f64], rows: usize, n: usize, a: &mut Vec<f64>) {
    a.resize(rows * rows, 0.0);
    for r in 0..rows {
        for s in r..rows {
            let mut acc = 0.0;
            for k in 0..n {
                acc += z[r * n + k] * z[s * n + k] * inv_d[k];
            }
            a[r * rows + s] = acc;
            a[s * rows + r] = acc;
        }
    }
}

/// w₀ = J u for J (`rows` × `n`, row-major), into `w0`.
pub(super) fn free_row_velocities(
    jac: &[f64],
    u: &[f64],
    rows: usize,
    n: usize,
    w0: &mut Vec<f64>,
) {
    w0.clear();
    for r in 0..rows {
        w0.push((0..n).map(|k| jac[r * n + k] * u[k]).sum());
    }
}

/// The initial impulses: each contact's from the memory under its key, each
/// limit row's under its (joint, upper); zero for a row not in the memory.
pub(super) fn warm_start(
    contacts: &[Contact],
    row_kind: &[RowKind],
    warm: &ContactMemory,
    warm_limits: &LimitMemory,
    lambda: &mut Vec<f64>,
) {
    let rows = row_kind.len();
    let nc = contacts.len();
    lambda.clear();
    lambda.resize(rows, 0.0);
    for (ci, c) in contacts.iter().enumerate() {
        if let Some((_, l)) = warm.iter().find(|(k, _)| *k == c.key) {
            lambda[3 * ci..3 * ci + 3].copy_from_slice(l);
        }
    }
    for r in 3 * nc..rows {
        if let RowKind::Limit { joint, upper } = row_kind[r] {
            if let Some((_, l)) = warm_limits.iter().find(|(k, _)| *k == (joint, upper)) {
                lambda[r] = *l;
            }
        }
    }
}

/// One contact's friction impulse (λ_t1, λ_t2) given its 2×2 Delassus block
/// (a11, a12; a12, a22), the slip velocity without its own friction
/// w_f = (wf1, wf2) and the disc radius `bound` = μ λ_n.
///
/// The impulse is the minimiser of the contact's share of the step's kinetic
/// energy, ½ λᵀ A_tt λ + λᵀ w_f over the disc |λ| ≤ μλ_n (the discrete
/// maximal-dissipation principle, Stewart & Trinkle 1996; Anitescu & Potra
/// 1997). Sticking: λ_t = −A_tt⁻¹ w_f, the impulse that zeroes the slip, if it
/// lies in the disc. Otherwise sliding on the circle: the disc-constrained
/// minimiser (a trust-region subproblem, Moré & Sorensen 1983) is
/// λ_t(ν) = −(A_tt + ν I)⁻¹ w_f with ν > 0 such that |λ_t| = μλ_n, found by
/// Newton's method on the secular equation 1/|λ_t(ν)| − 1/(μλ_n) = 0 (monotone
/// from ν = 0); the slip it leaves, w_f + A_tt λ_t = −ν λ_t, is exactly
/// opposite the impulse. Because each block step minimises the same convex
/// function exactly, Gauss–Seidel over the contacts is block coordinate
/// descent and converges where the friction rows are degenerate (several
/// contacts on one body) — an approximate projection (a radial clamp, or a few
/// fixed-point passes towards the slip direction) is not a descent step and
/// can cycle, letting such a body creep below the friction limit
/// (docs/validation.md). No normal impulse (`bound` ≤ 0): no friction.
pub(super) fn friction_block(
    (a11, a12, a22): (f64, f64, f64),
    (wf1, wf2): (f64, f64),
    bound: f64,
) -> (f64, f64) {
    let det = a11 * a22 - a12 * a12;
    let (mut n1, mut n2) = if det > 1e-14 * (a11 * a22).max(1e-300) {
        (
            -(a22 * wf1 - a12 * wf2) / det,
            -(-a12 * wf1 + a11 * wf2) / det,
        )
    } else {
        (-wf1 / a11.max(1e-300), -wf2 / a22.max(1e-300))
    };
    if bound <= 0.0 {
        // no normal impulse (a speculative or separating point): no friction
        n1 = 0.0;
        n2 = 0.0;
    } else if n1 * n1 + n2 * n2 > bound * bound {
        // λ(ν) = −(A + νI)⁻¹ w_f; Newton on φ(ν) = 1/|λ(ν)| − 1/bound, with
        // φ'(ν) = λᵀ (A + νI)⁻¹ λ / |λ|³, increasing ν monotonically to the root
        let scale = (a11 + a22).abs().max(1e-300);
        let mut nu = 0.0_f64;
        for _ in 0..50 {
            let (b11, b22) = (a11 + nu, a22 + nu);
            let det = b11 * b22 - a12 * a12;
            if !(det > 1e-14 * (b11 * b22).abs().max(1e-300)) {
                // singular at ν (a degenerate block): step off it
                nu = if nu > 0.0 { 2.0 * nu } else { 1e-12 * scale };
                continue;
            }
            let l1 = -(b22 * wf1 - a12 * wf2) / det;
            let l2 = -(-a12 * wf1 + b11 * wf2) / det;
            let norm = (l1 * l1 + l2 * l2).sqrt();
            n1 = l1;
            n2 = l2;
            if norm <= 1e-300 || (norm - bound).abs() <= 1e-12 * bound {
                break;
            }
            // q = λᵀ (A + νI)⁻¹ λ
            let (m1, m2) = ((b22 * l1 - a12 * l2) / det, (-a12 * l1 + b11 * l2) / det);
            let q = l1 * m1 + l2 * m2;
            let phi = 1.0 / norm - 1.0 / bound;
            nu = (nu - phi * norm * norm * norm / q.max(1e-300)).max(0.0);
        }
        let norm = (n1 * n1 + n2 * n2).sqrt();
        if norm > bound {
            n1 *= bound / norm;
            n2 *= bound / norm;
        }
    }
    (n1, n2)
}

/// Projected Gauss–Seidel on `p` from the impulses in `lambda` (the warm
/// start): per sweep, each contact's normal row (λ_n ≥ 0), then its friction
/// pair ([`friction_block`]), then every limit row (λ ≥ 0); stops after a sweep
/// whose largest row-velocity change is below the tolerance, or after
/// `max_iterations` sweeps. `w` ends as the row velocities w₀ + Aλ. Returns the
/// number of sweeps.
pub(super) fn gauss_seidel(p: &RowProblem<'_>, lambda: &mut [f64], w: &mut Vec<f64>) -> usize {
    let rows = p.rows();
    let a_mat = p.a;
    w.clear();
    w.extend_from_slice(p.w0);
    for r in 0..rows {
        for s in 0..rows {
            w[r] += a_mat[r * rows + s] * lambda[s];
        }
    }
    let mut sweeps = 0;
    for _ in 0..p.max_iterations {
        sweeps += 1;
        let mut change = 0.0f64;
        let update = |r: usize, delta: f64, lambda: &mut [f64], w: &mut [f64]| {
            if delta == 0.0 {
                return;
            }
            lambda[r] += delta;
            for s in 0..rows {
                w[s] += a_mat[s * rows + r] * delta;
            }
        };
        for ci in 0..p.contacts {
            let r = 3 * ci;
            // normal
            let ann = a_mat[r * rows + r];
            if ann <= 1e-12 {
                // a point on a welded base: no velocity to constrain
                continue;
            }
            let ln = lambda[r];
            let new_n = (ln - (w[r] - p.target[r]) / ann).max(0.0);
            change = change.max(((new_n - ln) * ann).abs());
            update(r, new_n - ln, lambda, w);
            // friction: the contact's 2×2 block, inside the disc |λ_t| ≤ μ λ_n
            let (t1, t2) = (r + 1, r + 2);
            let (a11, a12, a22) = (
                a_mat[t1 * rows + t1],
                a_mat[t1 * rows + t2],
                a_mat[t2 * rows + t2],
            );
            let (l1, l2) = (lambda[t1], lambda[t2]);
            // the contact's slip velocity without its own friction
            let wf1 = w[t1] - (a11 * l1 + a12 * l2);
            let wf2 = w[t2] - (a12 * l1 + a22 * l2);
            let (n1, n2) = friction_block((a11, a12, a22), (wf1, wf2), p.mu * lambda[r]);
            change = change
                .max(((n1 - l1) * a11).abs())
                .max(((n2 - l2) * a22).abs());
            update(t1, n1 - l1, lambda, w);
            update(t2, n2 - l2, lambda, w);
        }
        for r in 3 * p.contacts..rows {
            let arr = a_mat[r * rows + r];
            if arr <= 1e-12 {
                continue;
            }
            let l = lambda[r];
            let new = (l - (w[r] - p.target[r]) / arr).max(0.0);
            change = change.max(((new - l) * arr).abs());
            update(r, new - l, lambda, w);
        }
        if change < p.tolerance_mps {
            break;
        }
    }
    sweeps
}

impl ReducedArticulation {
    /// Phase 1: the contact candidates and, per joint past a bound or predicted
    /// (at u*) to pass it in this step, a limit row; the rows' kinds and target
    /// velocities into `row_kind`, `row_target`. Returns the number of rows.
    pub(super) fn assemble_rows(&mut self, dt_s: f64) -> usize {
        self.collect_contacts(dt_s);
        self.row_kind.clear();
        self.row_target.clear();
        let n = self.n;
        let b = self.base_dofs;
        let nc = self.contacts.len();
        let mut rows = 3 * nc;
        let cp = self.contact;
        for ci in 0..nc {
            let z = self.contacts[ci].point_world_m.z;
            let target = row_target(&cp, -z, cp.slop_m, dt_s);
            self.row_kind
                .extend([RowKind::Normal, RowKind::Tangent, RowKind::Tangent]);
            self.row_target.extend([target, 0.0, 0.0]);
        }
        for k in 0..(n - b) {
            let (lo, hi) = self.limits[k];
            let q = self.q[k];
            let q_next = q + dt_s * self.u_free[b + k];
            for (bound, sign) in [(lo, 1.0), (hi, -1.0)] {
                let Some(bound) = bound else { continue };
                // signed gap: > 0 inside the range
                let gap = sign * (q - bound);
                let gap_next = sign * (q_next - bound);
                if gap_next < 0.0 || gap < 0.0 {
                    // no slop on limits: they hold to the solver's correction
                    let target = row_target(&cp, -gap, 0.0, dt_s);
                    self.row_kind.push(RowKind::Limit {
                        joint: k,
                        upper: sign < 0.0,
                    });
                    self.row_target.push(target);
                    rows += 1;
                }
            }
        }
        rows
    }

    /// Phase 2: the Jacobian J of the `rows` rows (contact rows: the contact
    /// point's velocity along world z, x, y; limit rows: ±q̇) into `jac`, and
    /// Z = L⁻ᵀJᵀ (row by row) into `z`, from the factorised mass matrix.
    pub(super) fn jacobian_rows(&mut self, rows: usize) {
        let n = self.n;
        let b = self.base_dofs;
        let nc = self.contacts.len();
        self.jac.resize(rows * n, 0.0);
        self.z.resize(rows * n, 0.0);
        let mut jac = std::mem::take(&mut self.jac);
        for ci in 0..nc {
            let c = self.contacts[ci];
            for (r, e) in [Vector3::z(), Vector3::x(), Vector3::y()]
                .iter()
                .enumerate()
            {
                let row = 3 * ci + r;
                self.point_row(
                    c.body,
                    &c.point_world_m,
                    e,
                    &mut jac[row * n..(row + 1) * n],
                );
            }
        }
        for r in 3 * nc..rows {
            let row = &mut jac[r * n..(r + 1) * n];
            row.iter_mut().for_each(|x| *x = 0.0);
            if let RowKind::Limit { joint, upper } = self.row_kind[r] {
                row[b + joint] = if upper { -1.0 } else { 1.0 };
            }
        }
        let mut z = std::mem::take(&mut self.z);
        z.copy_from_slice(&jac);
        for r in 0..rows {
            self.solve_lt(&mut z[r * n..(r + 1) * n]);
        }
        self.jac = jac;
        self.z = z;
    }

    /// Phase 3: A = Z D⁻¹ Zᵀ into `delassus` and w₀ = J u* into `w0`.
    pub(super) fn delassus_and_free_velocities(&mut self, rows: usize) {
        let n = self.n;
        for k in 0..n {
            self.inv_d[k] = 1.0 / self.h_factor[k * n + k];
        }
        delassus(&self.z, &self.inv_d, rows, n, &mut self.delassus);
        free_row_velocities(&self.jac, &self.u_free, rows, n, &mut self.w0);
    }

    /// Phases 4 and 5: warm start, then Gauss–Seidel; the impulses into
    /// `lambda`, the sweeps into `sweeps`.
    pub(super) fn solve_rows(&mut self) {
        warm_start(
            &self.contacts,
            &self.row_kind,
            &self.warm,
            &self.warm_limits,
            &mut self.lambda,
        );
        let problem = RowProblem {
            a: &self.delassus,
            w0: &self.w0,
            target: &self.row_target,
            contacts: self.contacts.len(),
            mu: self.contact.friction,
            max_iterations: self.contact.max_iterations,
            tolerance_mps: self.contact.tolerance_mps,
        };
        self.sweeps = gauss_seidel(&problem, &mut self.lambda, &mut self.w);
    }

    /// Phase 6: u⁺ = u* + H⁻¹ Jᵀ λ = u* + L⁻¹ D⁻¹ (Σ_r Z_r λ_r), into `u_free`.
    pub(super) fn apply_impulses(&mut self, rows: usize) {
        let n = self.n;
        let mut du = std::mem::take(&mut self.du);
        du.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..rows {
            let l = self.lambda[r];
            if l != 0.0 {
                for k in 0..n {
                    du[k] += self.z[r * n + k] * l;
                }
            }
        }
        self.solve_dl(&mut du);
        for k in 0..n {
            self.u_free[k] += du[k];
        }
        self.du = du;
    }

    /// Phase 7: the floor's force on each body (impulses / dt, impulse-weighted
    /// point) into `contacts_out` (reset by the caller), and the warm-start
    /// memory of every contact and limit row.
    pub(super) fn record_outputs(&mut self, dt_s: f64, rows: usize) {
        let nc = self.contacts.len();
        self.warm.clear();
        for ci in 0..nc {
            let c = self.contacts[ci];
            let l = [
                self.lambda[3 * ci],
                self.lambda[3 * ci + 1],
                self.lambda[3 * ci + 2],
            ];
            self.warm.push((c.key, l));
            let out = &mut self.contacts_out[c.body];
            out.force_world_n += Vector3::new(l[1], l[2], l[0]) / dt_s;
            out.point_world_m += c.point_world_m * l[0];
            out.normal_impulse_ns += l[0];
        }
        for out in &mut self.contacts_out {
            if out.normal_impulse_ns > 0.0 {
                out.point_world_m /= out.normal_impulse_ns;
            }
        }
        self.warm_limits.clear();
        for r in 3 * nc..rows {
            if let RowKind::Limit { joint, upper } = self.row_kind[r] {
                self.warm_limits.push(((joint, upper), self.lambda[r]));
            }
        }
    }

    /// The constraint solve at the current kinematics and u*: the phases above;
    /// with no row, no impulse and an empty warm-start memory.
    pub(super) fn solve_constraints(&mut self, dt_s: f64) {
        let rows = self.assemble_rows(dt_s);
        self.contacts_out
            .iter_mut()
            .for_each(|c| *c = BodyContact::default());
        if rows == 0 {
            self.sweeps = 0;
            self.warm.clear();
            self.warm_limits.clear();
            return;
        }
        self.jacobian_rows(rows);
        self.delassus_and_free_velocities(rows);
        self.solve_rows();
        self.apply_impulses(rows);
        self.record_outputs(dt_s, rows);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    /// One contact of a free point mass m (A = I/m), rows (normal, t1, t2).
    fn point_mass_problem(m: f64, mu: f64, w0: [f64; 3]) -> (Vec<f64>, [f64; 3], usize) {
        let a: Vec<f64> = (0..9)
            .map(|i| if i % 4 == 0 { 1.0 / m } else { 0.0 })
            .collect();
        let target = [0.0; 3];
        let p = RowProblem {
            a: &a,
            w0: &w0,
            target: &target,
            contacts: 1,
            mu,
            max_iterations: 50,
            tolerance_mps: 1e-9,
        };
        let mut lambda = vec![0.0; 3];
        let mut w = Vec::new();
        let sweeps = gauss_seidel(&p, &mut lambda, &mut w);
        (lambda, [w[0], w[1], w[2]], sweeps)
    }

    #[test]
    fn a_single_contact_stops_the_normal_approach_with_impulse_m_v() {
        // 2 kg point approaching the floor at 0.3 m/s: λ_n = m v, the normal
        // velocity after the step is the target 0, no friction without slip
        let (lambda, w, _) = point_mass_problem(2.0, 0.5, [-0.3, 0.0, 0.0]);
        assert!((lambda[0] - 0.6).abs() < TOL, "λ_n = {}", lambda[0]);
        assert!(lambda[1].abs() < TOL && lambda[2].abs() < TOL);
        assert!(w[0].abs() < TOL);
        // a separating point gets no impulse at all
        let (lambda, w, _) = point_mass_problem(2.0, 0.5, [0.3, 0.1, 0.0]);
        assert_eq!(lambda, vec![0.0; 3]);
        assert_eq!(w, [0.3, 0.1, 0.0]);
    }

    #[test]
    fn a_sliding_contact_gets_mu_lambda_n_against_its_slip_and_a_slow_one_sticks() {
        // slip 1 m/s along x, approach 0.3 m/s, μ = 0.5: sticking would need
        // m·1 = 2 N s > μ λ_n = 0.3 N s, so it slides with λ_t = −μ m v_n x̂
        let (lambda, w, _) = point_mass_problem(2.0, 0.5, [-0.3, 1.0, 0.0]);
        assert!((lambda[0] - 0.6).abs() < TOL);
        assert!((lambda[1] + 0.3).abs() < TOL, "λ_t1 = {}", lambda[1]);
        assert!(lambda[2].abs() < TOL);
        assert!((w[1] - (1.0 - 0.3 / 2.0)).abs() < TOL);
        // slip 0.1 m/s: sticking needs 0.2 N s ≤ 0.3 N s, so the slip stops
        let (lambda, w, _) = point_mass_problem(2.0, 0.5, [-0.3, 0.1, 0.0]);
        assert!((lambda[1] + 0.2).abs() < TOL);
        assert!(w[1].abs() < TOL);
    }

    #[test]
    /// The sliding impulse minimises ½ λᵀAλ + λᵀw over the disc: no point of
    /// the circle (sampled every 0.01°) does better, for anisotropic and for
    /// singular blocks (a rigid body's contact whose two rows coincide).
    fn friction_block_minimises_the_energy_over_the_disc() {
        let energy = |a: (f64, f64, f64), w: (f64, f64), l: (f64, f64)| {
            0.5 * (a.0 * l.0 * l.0 + 2.0 * a.1 * l.0 * l.1 + a.2 * l.1 * l.1)
                + l.0 * w.0
                + l.1 * w.1
        };
        for (a, w, bound) in [
            ((0.8, 0.3, 0.2), (1.0, 2.0), 0.4),
            ((2.0, -0.9, 0.5), (-0.3, 0.7), 0.05),
            ((1.0, 1.0, 1.0), (0.5, -0.2), 0.1),
            ((0.5, 0.0, 1e-9), (0.0, 1.0), 0.3),
        ] {
            let l = friction_block(a, w, bound);
            assert!(
                ((l.0 * l.0 + l.1 * l.1).sqrt() - bound).abs() < 1e-9 * bound,
                "{l:?}"
            );
            let best = (0..36_000)
                .map(|k| {
                    let t = (k as f64) * std::f64::consts::TAU / 36_000.0;
                    energy(a, w, (bound * t.cos(), bound * t.sin()))
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                energy(a, w, l) <= best + 1e-12,
                "{a:?} {w:?}: {} vs {best}",
                energy(a, w, l)
            );
        }
    }

    #[test]
    fn friction_block_projects_onto_the_coulomb_disc() {
        let iso = (0.5, 0.0, 0.5);
        // inside the disc: the sticking impulse −A⁻¹ w_f
        let (n1, n2) = friction_block(iso, (0.1, -0.2), 1.0);
        assert!((n1 + 0.2).abs() < TOL && (n2 - 0.4).abs() < TOL);
        // outside: on the circle, opposite the slip (isotropic: exactly)
        let (n1, n2) = friction_block(iso, (3.0, 4.0), 0.5);
        assert!(((n1 * n1 + n2 * n2).sqrt() - 0.5).abs() < TOL);
        assert!((n1 + 0.3).abs() < TOL && (n2 + 0.4).abs() < TOL);
        // no normal impulse: no friction
        assert_eq!(friction_block(iso, (3.0, 4.0), 0.0), (0.0, 0.0));
        // anisotropic block: on the circle, and dissipating (λ_t · w_t < 0 for
        // the slip it leaves)
        let aniso = (0.8, 0.3, 0.2);
        let (wf1, wf2) = (1.0, 2.0);
        let (n1, n2) = friction_block(aniso, (wf1, wf2), 0.4);
        assert!(((n1 * n1 + n2 * n2).sqrt() - 0.4).abs() < 1e-9);
        let (w1, w2) = (wf1 + 0.8 * n1 + 0.3 * n2, wf2 + 0.3 * n1 + 0.2 * n2);
        assert!(n1 * w1 + n2 * w2 < 0.0);
        // and more nearly opposite the slip it leaves than the radial projection
        // of the sticking impulse onto the circle is
        let cos = |a: (f64, f64), b: (f64, f64)| {
            (a.0 * b.0 + a.1 * b.1) / ((a.0 * a.0 + a.1 * a.1) * (b.0 * b.0 + b.1 * b.1)).sqrt()
        };
        let leaves = |l: (f64, f64)| (wf1 + 0.8 * l.0 + 0.3 * l.1, wf2 + 0.3 * l.0 + 0.2 * l.1);
        let det = 0.8 * 0.2 - 0.3 * 0.3;
        let stick = (
            -(0.2 * wf1 - 0.3 * wf2) / det,
            -(-0.3 * wf1 + 0.8 * wf2) / det,
        );
        let scale = 0.4 / (stick.0 * stick.0 + stick.1 * stick.1).sqrt();
        let radial = (stick.0 * scale, stick.1 * scale);
        let c_block = cos((n1, n2), leaves((n1, n2)));
        let c_radial = cos(radial, leaves(radial));
        assert!(c_block < c_radial, "cos {c_block} vs radial {c_radial}");
        assert!(
            c_block < -1.0 + 1e-9,
            "exactly opposite the slip it leaves: cos = {c_block}"
        );
    }

    #[test]
    fn warm_start_reuses_last_steps_impulses_by_key_and_converges_in_one_sweep() {
        let contacts = [
            Contact {
                key: (3, 0, 0),
                body: 3,
                point_world_m: Vector3::zeros(),
            },
            Contact {
                key: (5, 1, 2),
                body: 5,
                point_world_m: Vector3::zeros(),
            },
        ];
        let kinds = [
            RowKind::Normal,
            RowKind::Tangent,
            RowKind::Tangent,
            RowKind::Normal,
            RowKind::Tangent,
            RowKind::Tangent,
            RowKind::Limit {
                joint: 2,
                upper: true,
            },
        ];
        let warm = vec![((9, 9, 9), [7.0; 3]), ((5, 1, 2), [1.0, 0.1, -0.2])];
        let warm_limits = vec![((2, true), 0.5), ((2, false), 9.0)];
        let mut lambda = Vec::new();
        warm_start(&contacts, &kinds, &warm, &warm_limits, &mut lambda);
        assert_eq!(lambda, [0.0, 0.0, 0.0, 1.0, 0.1, -0.2, 0.5]);

        // a converged impulse as warm start: the first sweep changes nothing
        let (solution, _, cold_sweeps) = point_mass_problem(2.0, 0.5, [-0.3, 1.0, 0.0]);
        assert!(cold_sweeps >= 2);
        let a: Vec<f64> = (0..9).map(|i| if i % 4 == 0 { 0.5 } else { 0.0 }).collect();
        let (w0, target) = ([-0.3, 1.0, 0.0], [0.0; 3]);
        let p = RowProblem {
            a: &a,
            w0: &w0,
            target: &target,
            contacts: 1,
            mu: 0.5,
            max_iterations: 50,
            tolerance_mps: 1e-9,
        };
        let mut lambda = solution.clone();
        let mut w = Vec::new();
        assert_eq!(gauss_seidel(&p, &mut lambda, &mut w), 1);
        assert_eq!(lambda, solution);
    }

    #[test]
    fn delassus_of_an_identity_factor_is_z_d_inverse_z_transpose() {
        // Z rows (1, 2) and (0, 1), D⁻¹ = diag(1/2, 1/4): A = Z D⁻¹ Zᵀ by hand
        let z = [1.0, 2.0, 0.0, 1.0];
        let inv_d = [0.5, 0.25];
        let mut a = Vec::new();
        delassus(&z, &inv_d, 2, 2, &mut a);
        assert_eq!(a, [0.5 + 1.0, 0.5, 0.5, 0.25]);
        let mut w0 = Vec::new();
        free_row_velocities(&z, &[3.0, -1.0], 2, 2, &mut w0);
        assert_eq!(w0, [1.0, -1.0]);
    }
}
