//! Numeric IK for any chain: damped least squares (Levenberg–Marquardt with Chan's damping
//! λ = k·E, as the Robotics Toolbox's `ik_LM`), joint limits respected by clamping every
//! step, random restarts, and a result that is data (converged or not, iterations,
//! residuals, reason).
//!
//! The error is `e = [p* − p; ω]` in the base frame, with `ω` the rotation vector of
//! `R* Rᵀ`; a per-component `mask` (weights) selects what must match: `[1,1,1,0,0,0]` is
//! position-only, `[1,1,0,0,0,1]` is the plane of a planar arm.

use crate::kinematics::jacobian::{jacobian_from_frames, JacobianData};
use crate::kinematics::{forward_kinematics, KinematicsError};
use crate::math::{quat_from_rotation, Mat6xN, Pose, Real, Vec3};
use crate::model::RobotModel;

/// Settings of the numeric solver.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericIkOptions {
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Attempts from random configurations after the seed fails.
    pub restarts: usize,
    /// Converged when the position error is below this (m) ...
    pub position_tolerance: Real,
    /// ... and the orientation error below this (rad).
    pub orientation_tolerance: Real,
    /// Weights of `[x, y, z, rx, ry, rz]` in the error (0 masks a component out).
    pub mask: [Real; 6],
    /// Chan's damping factor k in λ = k·E. The default 0.3 was chosen on targets that no
    /// test or benchmark uses (FK of 2000 random in-limit configurations, LCG seed 777, from
    /// `home` / `ready`): against k = 1 the median iterations fell from 18 to 12 (UR5), 13 to
    /// 10 (Panda), 15 to 11 (Denso) and 13 to 10 (Puma 560) with the same success rates
    /// (2000/2000, 1986 vs 1984, 2000, 2000); k = 0.2 gained at most one more iteration.
    pub damping: Real,
    /// Seed of the restart generator (results are deterministic for a given seed).
    pub random_seed: u64,
}

impl Default for NumericIkOptions {
    fn default() -> Self {
        NumericIkOptions {
            max_iterations: 60,
            restarts: 30,
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            mask: [1.0; 6],
            damping: 0.3,
            random_seed: 0x5eed,
        }
    }
}

/// What the numeric solver found.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericIk {
    pub joints: Vec<Real>,
    pub converged: bool,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Attempts made (1 = the seed alone).
    pub attempts: usize,
    /// Remaining position error (m), masked components only.
    pub position_error: Real,
    /// Remaining orientation error (rad), masked components only.
    pub orientation_error: Real,
    /// Why it did not converge (`None` when it did).
    pub reason: Option<String>,
}

/// Preallocated buffers for [`ik_numeric`].
#[derive(Debug, Clone)]
pub struct NumericIkData {
    jac: JacobianData,
    q: Vec<Real>,
    best: Vec<Real>,
    a: Vec<Real>,
    g: Vec<Real>,
}

impl NumericIkData {
    pub fn new(model: &RobotModel) -> NumericIkData {
        let n = model.dof();
        NumericIkData {
            jac: JacobianData::new(model),
            q: vec![0.0; n],
            best: vec![0.0; n],
            a: vec![0.0; n * n],
            g: vec![0.0; n],
        }
    }
}

/// Error vector at the current frames: `[p* − p; ω]` weighted by the mask.
fn error(target: &Pose, tcp: &Pose, mask: &[Real; 6]) -> ([Real; 6], Real, Real) {
    let dp: Vec3 = target.translation.vector - tcp.translation.vector;
    let r_err = target.rotation * tcp.rotation.inverse();
    let q = quat_from_rotation(&r_err);
    let (w, v) = (q.w, Vec3::new(q.i, q.j, q.k));
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let s = v.norm();
    let omega = if s < 1e-300 {
        Vec3::zeros()
    } else {
        v * (2.0 * crate::math::atan2(s, w) / s)
    };
    let e = [dp.x, dp.y, dp.z, omega.x, omega.y, omega.z];
    let mut out = [0.0; 6];
    for i in 0..6 {
        out[i] = e[i] * mask[i];
    }
    let pos = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
    let rot = (out[3] * out[3] + out[4] * out[4] + out[5] * out[5]).sqrt();
    (out, pos, rot)
}

/// Solves `(A) x = b` for symmetric positive definite A (n×n, row-major) in place; b → x.
/// The factor's diagonal is kept as reciprocals in `a`'s diagonal: one division per row
/// instead of one per entry (no difference beyond the noise in the benchmark).
fn cholesky_solve(a: &mut [Real], b: &mut [Real], n: usize) -> bool {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for j in 0..n {
        let (row_j, below) = a[j * n..].split_at_mut(n);
        let mut d = row_j[j];
        for x in &row_j[..j] {
            d -= x * x;
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let inv = 1.0 / d.sqrt();
        row_j[j] = inv;
        // Row i > j: L[i][j] = (A[i][j] − Σ_k L[i][k] L[j][k]) / L[j][j].
        for row_i in below.chunks_exact_mut(n) {
            let mut s = row_i[j];
            for (x, y) in row_i[..j].iter().zip(&row_j[..j]) {
                s -= x * y;
            }
            row_i[j] = s * inv;
        }
    }
    // L y = b, then Lᵀ x = y.
    for i in 0..n {
        let row = &a[i * n..(i + 1) * n];
        let mut s = b[i];
        for (x, y) in row[..i].iter().zip(&b[..i]) {
            s -= x * y;
        }
        b[i] = s * row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s * a[i * n + i];
    }
    true
}

/// SplitMix64: a tiny deterministic generator for restart configurations.
struct SplitMix(u64);

impl SplitMix {
    fn next_unit(&mut self) -> Real {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as Real / (1u64 << 53) as Real
    }
}

/// Numeric IK from `seed` (the current joints, typically). Joint limits are respected: every
/// step is clamped into them. Restarts draw configurations uniformly within the limits
/// (revolute joints with wider limits than ±π draw from [−π, π]).
pub fn ik_numeric(
    model: &RobotModel,
    data: &mut NumericIkData,
    target: &Pose,
    seed: &[Real],
    opts: &NumericIkOptions,
) -> Result<NumericIk, KinematicsError> {
    let n = model.dof();
    if seed.len() != n {
        return Err(KinematicsError::WrongJointCount {
            robot: model.name.clone(),
            expected: n,
            got: seed.len(),
        });
    }
    // The best configuration seen so far starts as the (clamped) seed, so that even zero
    // iterations return something meaningful.
    data.best.copy_from_slice(seed);
    clamp(model, &mut data.best);
    let finite = target.translation.vector.iter().all(|x| x.is_finite())
        && target.rotation.matrix().iter().all(|x| x.is_finite());
    if !finite {
        return Ok(NumericIk {
            joints: data.best.clone(),
            converged: false,
            iterations: 0,
            attempts: 0,
            position_error: Real::INFINITY,
            orientation_error: Real::INFINITY,
            reason: Some("the target pose is not finite".into()),
        });
    }
    let mut rng = SplitMix(opts.random_seed);
    let mut iterations = 0;
    let mut best_cost = Real::INFINITY;
    let (mut best_pos, mut best_rot) = (Real::INFINITY, Real::INFINITY);
    for attempt in 0..=opts.restarts {
        if crate::interrupt::requested() {
            return Err(KinematicsError::Interrupted);
        }
        if attempt == 0 {
            data.q.copy_from_slice(seed);
        } else {
            for (v, j) in data.q.iter_mut().zip(&model.joints) {
                let (lo, hi) = if j.motion.is_revolute() {
                    (
                        j.limits.min.max(-crate::math::PI),
                        j.limits.max.min(crate::math::PI),
                    )
                } else {
                    (j.limits.min, j.limits.max)
                };
                let (lo, hi) = if lo <= hi {
                    (lo, hi)
                } else {
                    (j.limits.min, j.limits.max)
                };
                *v = lo + (hi - lo) * rng.next_unit();
            }
        }
        clamp(model, &mut data.q);
        for _ in 0..opts.max_iterations {
            forward_kinematics(model, &mut data.jac.fk, &data.q)?;
            let (e, pos, rot) = error(target, &data.jac.fk.world_from_tcp, &opts.mask);
            let cost = 0.5 * e.iter().map(|x| x * x).sum::<Real>();
            if cost < best_cost {
                best_cost = cost;
                best_pos = pos;
                best_rot = rot;
                data.best.copy_from_slice(&data.q);
            }
            if pos <= opts.position_tolerance && rot <= opts.orientation_tolerance {
                return Ok(NumericIk {
                    joints: data.q.clone(),
                    converged: true,
                    iterations,
                    attempts: attempt + 1,
                    position_error: pos,
                    orientation_error: rot,
                    reason: None,
                });
            }
            iterations += 1;
            jacobian_from_frames(model, &data.jac.fk, &mut data.jac.j);
            step(
                &data.jac.j,
                &e,
                &opts.mask,
                opts.damping * cost,
                &mut data.a,
                &mut data.g,
                n,
            );
            for (v, d) in data.q.iter_mut().zip(&data.g) {
                *v += d;
            }
            clamp(model, &mut data.q);
        }
    }
    Ok(NumericIk {
        joints: data.best.clone(),
        converged: false,
        iterations,
        attempts: opts.restarts + 1,
        position_error: best_pos,
        orientation_error: best_rot,
        reason: Some(format!(
            "no convergence after {} attempts of {} iterations: best position error {:.3} mm, orientation error {:.4}° (target out of reach, or only reachable outside the joint limits)",
            opts.restarts + 1,
            opts.max_iterations,
            best_pos * 1e3,
            best_rot.to_degrees()
        )),
    })
}

/// `(JᵀWJ + λI) dq = JᵀW e` into `g`.
fn step(
    j: &Mat6xN,
    e: &[Real; 6],
    mask: &[Real; 6],
    lambda: Real,
    a: &mut [Real],
    g: &mut [Real],
    n: usize,
) {
    let lambda = lambda + 1e-12;
    // J is column-major: column r is cols[6r .. 6r + 6].
    let cols = j.as_slice();
    let mut we = [0.0; 6];
    for k in 0..6 {
        we[k] = mask[k] * e[k];
    }
    for r in 0..n {
        let cr = &cols[6 * r..6 * r + 6];
        g[r] = (0..6).map(|k| cr[k] * we[k]).sum();
        for c in 0..=r {
            let cc = &cols[6 * c..6 * c + 6];
            let s: Real = (0..6).map(|k| cr[k] * mask[k] * cc[k]).sum();
            a[r * n + c] = s;
            a[c * n + r] = s;
        }
        a[r * n + r] += lambda;
    }
    if !cholesky_solve(a, g, n) {
        g.iter_mut().for_each(|x| *x = 0.0);
    }
}

fn clamp(model: &RobotModel, q: &mut [Real]) {
    for (v, j) in q.iter_mut().zip(&model.joints) {
        *v = v.clamp(j.limits.min, j.limits.max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_small_system() {
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let mut b = vec![2.0, 1.0];
        assert!(cholesky_solve(&mut a, &mut b, 2));
        // [[4,2],[2,3]] x = [2,1] → x = [0.5, 0]
        assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15);
    }
}
