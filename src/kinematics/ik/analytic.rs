//! Closed-form IK: planar 2R / 3R (the lecture's law of cosines), 6R with a spherical wrist,
//! and 6R with three parallel axes (UR family), all on the zero-configuration geometry.
//!
//! The 6R solvers decompose the problem into Paden–Kahan subproblems (see
//! [`crate::kinematics::subproblems`]):
//!
//! * **Spherical wrist** (axes 4, 5, 6 meet in W; axes 2 ∥ 3): q1 from SP4 (the wrist point's
//!   component along axis 2 is fixed), q3 from SP3 (distance shoulder–wrist, elbow up/down),
//!   q2 from SP1, then q4, q5 from SP2 (wrist flip) and q6 from SP1.
//! * **Three parallel** (axes 2 ∥ 3 ∥ 4, axes 5 and 6 meet in P): q1 from SP4 on P, q5 from
//!   SP4 on the last axis, θ = q2 + q3 + q4 and q6 from SP1, then the planar 2R of axes 2–4
//!   by SP3 / SP1.
//!
//! Each gives up to 2 × 2 × 2 = 8 solutions.
//!
//! **Every solution is checked against forward kinematics before it is returned**
//! ([`super::IK_POSITION_TOLERANCE`], [`super::IK_ORIENTATION_TOLERANCE`]):
//!
//! * first the target itself: finite, and no farther from axis 1 than twice a bound on the
//!   robot's reach plus 1 m (the sum of the distances between consecutive joint axes and the
//!   TCP, a bound no configuration can exceed); beyond that it is unreachable at once (a
//!   target 1e155 m away overflowed the squares of the subproblems and came back as eight
//!   "solutions" near the origin);
//! * the specialised 6R paths (every shipped arm) then carry a certificate made of numbers
//!   they compute anyway, instead of a forward kinematics per solution (≈ 200 ns each, more
//!   than the whole solve's budget for eight): the target rotation is orthonormal, the
//!   rotors of q1, q2, q3 are unit, the one SP1 that closes the arm (q2) leaves no residual
//!   — the arm's other equations are forward computations, so with it the wrist point
//!   (spherical wrist) or the point on axes 5 and 6 (three parallel axes) of the solution is
//!   the target's, to the residual — and the wrist's Euler matrix has unit first row and
//!   column, so the Euler angles reproduce it and the solution's rotation is the target's.
//!   A point and the rotation fix the pose. If any number fails, the general solver runs;
//! * the general solvers (near the wrist singularity, non-orthogonal wrists) and the
//!   planar ones check each solution with a full forward kinematics of the product of
//!   exponentials and drop those that miss; none left is an error, never a wrong answer.

use super::config::{turn_of, Config, Elbow, Shoulder, Wrist};
use super::geometry::{intersection, ZeroGeometry};
use super::{IkError, IkSolution, Structure};
use crate::kinematics::subproblems::{
    rotate, rotate_by, sp1, sp1_rotor, sp2_rotors, sp3_rotors, sp4_rotors, Rotor, Sp3Fixed,
};
use crate::math::{atan2, transform_point, wrap_angle, Pose, Real, Rotation, Vec3, PI};
use crate::model::RobotModel;

/// How 2π-equivalent joint values are reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expand {
    /// One solution per configuration branch: each joint wrapped to (−π, π] if that is
    /// inside its limits, else the 2π-equivalent inside the limits closest to 0.
    OnePerBranch,
    /// Every combination of 2π-equivalent joint values inside the limits is its own solution,
    /// at most [`MAX_EXPANDED`] per branch (then the values nearest zero).
    AllTurns,
}

/// Most solutions a closed-form solver produces before 2π expansion.
const MAX_BRANCHES: usize = 8;
/// Most joints of a closed-form structure.
const MAX_DOF: usize = 6;
/// Most 2π-equivalent values of one joint (see [`turn_range`]).
const MAX_TURNS: usize = 17;
/// Most 2π-equivalent solutions [`Expand::AllTurns`] lists per branch (4⁶: every joint of
/// a 6-axis arm over four turns); beyond it, the turns nearest zero.
pub const MAX_EXPANDED: usize = 4096;

#[derive(Debug, Clone, Copy)]
struct Branch {
    q: [Real; 6],
    shoulder: Option<Shoulder>,
    elbow: Option<Elbow>,
    wrist: Option<Wrist>,
}

/// What a branch solver found: `n` branches, and whether two of them may be equal modulo
/// 2π (a double root: the general solvers always say so; the specialised ones only when
/// two roots of a subproblem lie within [`DOUBLE_ROOT_CHORD`] of each other, since
/// otherwise every pair of branches differs in the joint of the root that tells them apart
/// by at least that much).
#[derive(Debug, Clone, Copy)]
struct Found {
    n: usize,
    may_repeat: bool,
}

/// Two roots closer than this chord (≈ rad) may give equal solutions (the duplicate test
/// itself uses 1e-9 rad).
const DOUBLE_ROOT_CHORD: Real = 1e-8;

/// Whether two rotors are within [`DOUBLE_ROOT_CHORD`] of each other.
fn near(a: Rotor, b: Rotor) -> bool {
    let (dc, ds) = (a.c - b.c, a.s - b.s);
    dc * dc + ds * ds < DOUBLE_ROOT_CHORD * DOUBLE_ROOT_CHORD
}

/// A robot's closed-form solver with its geometry, built once per robot.
#[derive(Debug, Clone)]
pub struct AnalyticIk {
    pub structure: Structure,
    g: ZeroGeometry,
    /// Spherical wrist: W; three parallel: the intersection of axes 5 and 6.
    wrist_point: Vec3,
    /// Unit direction "in front of" axis 1 (h1 × h2, signed so that q = 0 is front).
    front: Vec3,
    /// "Up" used for elbow labels.
    up: Vec3,
    /// Constant geometry the 6R solvers would otherwise recompute per target.
    pre: Precomputed,
    robot: String,
    dof: usize,
    /// No configuration puts the TCP farther than this from `p[0]` (m).
    reach_bound: Real,
}

impl AnalyticIk {
    /// The closed-form solver for `model`: the structure the robot file names
    /// (`[robot] ik = ...`) or else the one detected from its geometry. An error when there
    /// is none, or when the named structure does not fit the geometry.
    pub fn new(model: &RobotModel) -> Result<AnalyticIk, IkError> {
        let g = ZeroGeometry::of(model);
        let detected = Structure::detect(&g);
        let wanted = match model.ik.as_deref() {
            None => detected,
            Some(name) => Structure::parse(name).unwrap_or(Structure::General),
        };
        if wanted != detected && wanted != Structure::General {
            return Err(IkError::StructureMismatch {
                robot: model.name.clone(),
                named: wanted.name(),
                detected: detected.name(),
            });
        }
        Self::with_structure(model, g, wanted).ok_or_else(|| IkError::NoClosedForm {
            robot: model.name.clone(),
            structure: wanted.name(),
        })
    }

    /// A solver for a structure named by the robot file; `None` if the geometry does not fit.
    pub fn with_structure(
        model: &RobotModel,
        g: ZeroGeometry,
        structure: Structure,
    ) -> Option<AnalyticIk> {
        if structure == Structure::General || Structure::detect(&g) != structure {
            return None;
        }
        let (h, p) = (&g.h, &g.p);
        let wrist_point = match structure {
            Structure::SphericalWrist => intersection(&p[3], &h[3], &p[4], &h[4])?,
            Structure::ThreeParallel => intersection(&p[4], &h[4], &p[5], &h[5])?,
            _ => g.m.translation.vector,
        };
        let mut front = if h.len() > 1 {
            h[0].cross(&h[1])
        } else {
            Vec3::zeros()
        };
        if front.norm() > 1e-9 {
            front.normalize_mut();
            if front.dot(&(wrist_point - p[0])) < 0.0 {
                front = -front;
            }
        }
        let up = Vec3::z();
        let pre = Precomputed::of(&g, &wrist_point);
        // Each joint turns what follows about its own axis: the distance between consecutive
        // axis points (and from the last to the TCP) never changes.
        let reach_bound = g.p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<Real>()
            + g.p
                .last()
                .map(|p| (g.m.translation.vector - p).norm())
                .unwrap_or(0.0);
        Some(AnalyticIk {
            reach_bound,
            structure,
            g,
            wrist_point,
            front,
            up,
            pre,
            robot: model.name.clone(),
            dof: model.dof(),
        })
    }

    /// All closed-form solutions for `world_from_tcp = target`, appended to `out` (cleared first).
    pub fn solve(
        &self,
        model: &RobotModel,
        target: &Pose,
        expand: Expand,
        out: &mut Vec<IkSolution>,
    ) -> Result<(), IkError> {
        self.solve_with(model, target, expand, out, true)
    }

    /// [`Self::solve`] as it was before every answer was checked: no range guard on the
    /// target, no forward-kinematics certificate. Only for the benchmark that measures what
    /// the checks cost; its answers are not guaranteed (a target 1e155 m away gets eight).
    #[doc(hidden)]
    pub fn solve_unverified(
        &self,
        model: &RobotModel,
        target: &Pose,
        expand: Expand,
        out: &mut Vec<IkSolution>,
    ) -> Result<(), IkError> {
        self.solve_with(model, target, expand, out, false)
    }

    fn solve_with(
        &self,
        model: &RobotModel,
        target: &Pose,
        expand: Expand,
        out: &mut Vec<IkSolution>,
        verify: bool,
    ) -> Result<(), IkError> {
        if verify {
            if let Err(e) = self.check_target(target) {
                out.clear();
                return Err(e);
            }
        }
        let mut branches = [Branch {
            q: [0.0; 6],
            shoulder: None,
            elbow: None,
            wrist: None,
        }; MAX_BRANCHES];
        let found = match self.branches(target, &mut branches, verify) {
            Ok(found) => found,
            Err(e) => {
                out.clear();
                return Err(e);
            }
        };
        // The solutions overwrite those already in `out`, reusing their buffers: a caller
        // that keeps `out` between calls allocates nothing per solve.
        let mut used = 0;
        for (i, b) in branches[..found.n].iter().enumerate() {
            if found.may_repeat && self.repeats_earlier(&branches[..i], b) {
                continue; // a tangent root produced the same solution twice
            }
            used = expand_turns(model, b, &b.q[..self.dof], expand, out, used);
        }
        out.truncate(used);
        Ok(())
    }

    /// Only the solution closest to `reference`: the same as [`super::closest`] over
    /// [`Self::solve`] with [`Expand::AllTurns`] (weighted distance Σ wᵢ(qᵢ − refᵢ)²,
    /// weights default to 1; solutions inside the limits first; over every 2π-equivalent),
    /// without listing the equivalents: the distance is a sum over joints, so each joint
    /// takes its own nearest equivalent inside the limits. Written into `out`, reusing its
    /// buffers (no allocation once `out` has held a solution).
    pub fn solve_closest(
        &self,
        model: &RobotModel,
        target: &Pose,
        reference: &[Real],
        weights: Option<&[Real]>,
        out: &mut IkSolution,
    ) -> Result<(), IkError> {
        let mut branches = [Branch {
            q: [0.0; 6],
            shoulder: None,
            elbow: None,
            wrist: None,
        }; MAX_BRANCHES];
        self.check_target(target)?;
        let found = self.branches(target, &mut branches, true)?;
        let dof = self.dof;
        // (within limits, distance, joints, branch) of the best so far.
        let mut best: Option<(bool, Real, [Real; MAX_DOF], usize)> = None;
        for (i, b) in branches[..found.n].iter().enumerate() {
            if found.may_repeat && self.repeats_earlier(&branches[..i], b) {
                continue;
            }
            let mut q = [0.0; MAX_DOF];
            let mut within = true;
            for (d, (j, &v)) in model.joints.iter().zip(&b.q[..dof]).enumerate() {
                if !j.motion.is_revolute() {
                    q[d] = v;
                    continue;
                }
                // A joint without a reference value does not count (weight 0).
                let (r, w) = match reference.get(d) {
                    Some(&r) => (r, weights.and_then(|w| w.get(d)).copied().unwrap_or(1.0)),
                    None => (0.0, 0.0),
                };
                match nearest_turn(j, v, r, w) {
                    Some(x) => q[d] = x,
                    None => within = false,
                }
            }
            if !within {
                // No equivalent of some joint inside its limits: the branch as it is.
                q[..dof].copy_from_slice(&b.q[..dof]);
            }
            let within = within
                && model
                    .joints
                    .iter()
                    .zip(&q[..dof])
                    .all(|(j, v)| j.limits.contains(*v));
            let dist = super::joint_distance(&q[..dof], reference, weights);
            let better = match &best {
                None => true,
                Some((bw, bd, _, _)) => (within && !bw) || (within == *bw && dist < *bd),
            };
            if better {
                best = Some((within, dist, q, i));
            }
        }
        // `branches` found at least one solution, so `best` is set.
        let Some((within, _, q, i)) = best else {
            return Err(IkError::NoClosedForm {
                robot: self.robot.clone(),
                structure: self.structure.name(),
            });
        };
        let b = &branches[i];
        out.joints.clear();
        out.joints.extend_from_slice(&q[..dof]);
        out.within_limits = within;
        out.config.shoulder = b.shoulder;
        out.config.elbow = b.elbow;
        out.config.wrist = b.wrist;
        out.config.turns.clear();
        out.config
            .turns
            .extend(q[..dof].iter().map(|v| turn_of(*v)));
        Ok(())
    }

    /// Whether `b` equals one of `earlier` modulo 2π (a tangent root found twice). Branch
    /// joint values are wrapped, so their differences lie in (−2π, 2π).
    fn repeats_earlier(&self, earlier: &[Branch], b: &Branch) -> bool {
        earlier
            .iter()
            .any(|e| same_mod_2pi(&e.q[..self.dof], &b.q[..self.dof]))
    }

    /// The target is finite and not absurdly far (see the module doc): beyond twice the
    /// reach bound plus 1 m it is unreachable whatever the structure.
    fn check_target(&self, target: &Pose) -> Result<(), IkError> {
        let t = target.translation.vector;
        let finite = t.iter().all(|x| x.is_finite())
            && target.rotation.matrix().iter().all(|x| x.is_finite());
        if !finite {
            return Err(IkError::InvalidTarget {
                robot: self.robot.clone(),
                message: "the target pose is not finite".into(),
            });
        }
        let d = robust_norm(&(t - self.g.p[0]));
        if d > 2.0 * self.reach_bound + 1.0 {
            return Err(IkError::BeyondReach {
                robot: self.robot.clone(),
                distance: d - self.reach_bound,
                reach: self.reach_bound,
            });
        }
        Ok(())
    }

    /// The configuration branches for `target` (before 2π expansion) into `out`; with
    /// `verify`, every branch satisfies forward kinematics (see the module doc).
    fn branches(
        &self,
        target: &Pose,
        out: &mut [Branch; MAX_BRANCHES],
        verify: bool,
    ) -> Result<Found, IkError> {
        let general = |n| Found {
            n,
            may_repeat: true,
        };
        // The fast paths need an orthonormal target rotation for their certificate.
        let fast_ok = !verify || orthonormal(&target.rotation);
        let found = match self.structure {
            Structure::Planar2R => general(self.planar(target, out, false)?),
            Structure::Planar3R => general(self.planar(target, out, true)?),
            Structure::SphericalWrist => match (&self.pre.fast, fast_ok) {
                (Some(f), true) => match self.spherical_fast(f, target, out, verify)? {
                    Some(found) => return Ok(found),
                    None => general(self.spherical(target, out)?),
                },
                _ => general(self.spherical(target, out)?),
            },
            Structure::ThreeParallel => match (&self.pre.fast, fast_ok) {
                (Some(f), true) => match self.three_parallel_fast(f, target, out, verify)? {
                    Some(found) => return Ok(found),
                    None => general(self.three_parallel(target, out)?),
                },
                _ => general(self.three_parallel(target, out)?),
            },
            Structure::General => {
                return Err(IkError::NoClosedForm {
                    robot: self.robot.clone(),
                    structure: self.structure.name(),
                })
            }
        };
        if !verify {
            return Ok(found);
        }
        // The general and planar solvers: a full forward kinematics of each branch.
        let mut kept = 0;
        let mut worst: Real = 0.0;
        for i in 0..found.n {
            let miss = self.fk_miss(&out[i].q[..self.dof], target);
            if miss <= 1.0 {
                out[kept] = out[i];
                kept += 1;
            } else {
                worst = worst.max(miss);
            }
        }
        if kept == 0 {
            return Err(IkError::Unverified {
                robot: self.robot.clone(),
                residual: worst,
            });
        }
        Ok(Found { n: kept, ..found })
    }

    /// How far forward kinematics of `q` misses `target`, in units of the tolerances (≤ 1:
    /// a solution); planar 2R arms position only. Product of exponentials on the zero
    /// geometry: `T(q) = e^{[S1]q1} ⋯ e^{[Sn]qn} M`.
    fn fk_miss(&self, q: &[Real], target: &Pose) -> Real {
        let (h, p) = (&self.g.h, &self.g.p);
        let mut rot = Rotation::identity();
        let mut t = Vec3::zeros();
        for ((hi, pi), qi) in h.iter().zip(p).zip(q) {
            let ri = Rotation::from_axis_angle(&nalgebra::Unit::new_unchecked(*hi), *qi);
            t += rot * (pi - ri * pi);
            rot *= ri;
        }
        let m = &self.g.m;
        let pos = rot * m.translation.vector + t;
        let dp = robust_norm(&(pos - target.translation.vector)) / super::IK_POSITION_TOLERANCE;
        if self.structure == Structure::Planar2R {
            return if dp.is_nan() { Real::INFINITY } else { dp };
        }
        let r = rot * m.rotation;
        let dr = (r.matrix() - target.rotation.matrix()).amax() / super::IK_ORIENTATION_TOLERANCE;
        let miss = dp.max(dr);
        if miss.is_nan() {
            Real::INFINITY
        } else {
            miss
        }
    }

    fn elbow_label(
        &self,
        axis: &Vec3,
        shoulder_to_wrist: &Vec3,
        shoulder_to_elbow: &Vec3,
    ) -> Elbow {
        // Work in the arm's plane (⟂ the shoulder axis): lateral offsets do not count.
        let u = &(shoulder_to_wrist - axis * axis.dot(shoulder_to_wrist));
        let e = &(shoulder_to_elbow - axis * axis.dot(shoulder_to_elbow));
        let e_perp = e - u * (u.dot(e) / u.norm_squared().max(1e-300));
        // "Up" is +z of the base unless the arm's plane is (nearly) horizontal: then it is the
        // counter-clockwise side of the shoulder→wrist ray seen along the joint axis.
        let up = if axis.dot(&self.up).abs() > 0.9 {
            axis.cross(u)
        } else {
            self.up
        };
        if e_perp.dot(&up) >= 0.0 {
            Elbow::Up
        } else {
            Elbow::Down
        }
    }

    fn shoulder_label(&self, x: &Vec3) -> Shoulder {
        if self.front.dot(&(x - self.g.p[0])) >= 0.0 {
            Shoulder::Front
        } else {
            Shoulder::Back
        }
    }

    /// The wrist label from axis 6 after joint 5, `h6 = R(h5, q5) h6(0)`.
    fn wrist_label(&self, h6: &Vec3) -> Wrist {
        let h = &self.g.h;
        if h[4].dot(&h[3].cross(h6)) >= 0.0 {
            Wrist::NoFlip
        } else {
            Wrist::Flip
        }
    }

    /// Planar 2R (and the first two links of 3R) by the lecture's law-of-cosines formulas.
    fn planar(
        &self,
        target: &Pose,
        out: &mut [Branch; MAX_BRANCHES],
        with_orientation: bool,
    ) -> Result<usize, IkError> {
        let g = &self.g;
        let k = g.h[0];
        let origin = g.p[0];
        let perp = |v: Vec3| v - k * k.dot(&v);
        let ex_raw = perp(g.p[1] - origin);
        let l1 = ex_raw.norm();
        let ex = ex_raw / l1.max(1e-300);
        let ey = k.cross(&ex);
        let tcp0 = g.m.translation.vector;
        let ang = |v: &Vec3| atan2(v.dot(&ey), v.dot(&ex));
        let t = target.translation.vector;
        let off = k.dot(&(t - tcp0));
        if off.abs() > 1e-9 {
            return Err(IkError::OffPlane {
                robot: self.robot.clone(),
                distance: off.abs(),
            });
        }
        // End point the 2R part must reach, and the total rotation Φ for 3R.
        let (goal, link2_end0, phi) = if with_orientation {
            let rel: Rotation = target.rotation * g.m.rotation.inverse();
            let probe = ex;
            let moved = rel * probe;
            let phi = sp1(&k, &probe, &moved);
            let tilt = (moved - rotate(&k, phi, &probe))
                .norm()
                .max((rel * k - k).norm());
            if tilt > 1e-9 {
                return Err(IkError::OrientationOffPlane {
                    robot: self.robot.clone(),
                    angle: tilt,
                });
            }
            let link3 = tcp0 - g.p[2];
            (t - rotate(&k, phi, &link3), g.p[2], phi)
        } else {
            (t, tcp0, 0.0)
        };
        let v2 = perp(link2_end0 - g.p[1]);
        let l2 = v2.norm();
        let delta2 = ang(&v2); // link 2's angle relative to link 1 at q = 0
        let rel = perp(goal - origin);
        let (x1, x2) = (rel.dot(&ex), rel.dot(&ey));
        let r2 = x1 * x1 + x2 * x2;
        let r = r2.sqrt();
        let (reach, inner) = (l1 + l2, (l1 - l2).abs());
        if r > reach * (1.0 + 1e-12) {
            return Err(IkError::BeyondReach {
                robot: self.robot.clone(),
                distance: r - reach,
                reach,
            });
        }
        if r < inner * (1.0 - 1e-12) {
            return Err(IkError::InsideInnerBoundary {
                robot: self.robot.clone(),
                distance: inner - r,
                min: inner,
            });
        }
        // Lecture 3.2.3.1: α = atan2(x2, x1), β = acos((l1² + r² − l2²) / (2 l1 r)),
        // φ = acos((l1² + l2² − r²) / (2 l1 l2)); elbow down q1 = α − β, q2 = π − φ;
        // elbow up (the exercise) q1 = α + β, q2 = −(π − φ).
        let alpha = atan2(x2, x1);
        let beta = ((l1 * l1 + r2 - l2 * l2) / (2.0 * l1 * r.max(1e-300)))
            .clamp(-1.0, 1.0)
            .acos();
        let fi = ((l1 * l1 + l2 * l2 - r2) / (2.0 * l1 * l2))
            .clamp(-1.0, 1.0)
            .acos();
        let mut n = 0;
        for (elbow, q1, q2) in [
            (Elbow::Up, alpha + beta, -(PI - fi)),
            (Elbow::Down, alpha - beta, PI - fi),
        ] {
            let q2 = q2 - delta2;
            let mut q = [0.0; 6];
            q[0] = wrap_angle(q1);
            q[1] = wrap_angle(q2);
            if with_orientation {
                q[2] = wrap_angle(phi - q1 - q2);
            }
            out[n] = Branch {
                q,
                shoulder: None,
                elbow: Some(elbow),
                wrist: None,
            };
            n += 1;
        }
        Ok(n)
    }

    fn spherical(&self, target: &Pose, out: &mut [Branch; MAX_BRANCHES]) -> Result<usize, IkError> {
        let (h, p) = (&self.g.h, &self.g.p);
        let pre = &self.pre;
        let w0 = self.wrist_point;
        let wt = transform_point(target, &pre.wrist_in_tcp);
        let r06: Rotation = target.rotation * pre.tcp0_rotation_inv;
        // Rw = R03ᵀ R06 is only ever applied to h6 and to the probe ⟂ h6.
        let (r06_h6, r06_probe) = (r06 * h[5], r06 * pre.probe6);
        // q1: h2 · R(h1, −q1)(Wt − P1) = h2 · (W0 − P1)
        let r1 = sp4_rotors(&h[1], &h[0], &(wt - p[0]), pre.wrist_along_h2);
        if r1.n == 0 {
            return Err(self.shoulder_error(&wt, &w0));
        }
        let mut n = 0;
        let mut elbow_excess: Real = Real::INFINITY;
        for &t1 in &r1.rotors[..r1.n] {
            let q1 = -t1.angle();
            let x = p[0] + rotate_by(&h[0], t1, &(wt - p[0]));
            let x_rel = x - p[1];
            // q3: ‖R(h3, q3)(W0 − P3) + (P3 − P2)‖ = ‖X − P2‖
            let r3 = sp3_rotors(&h[2], &pre.w0_from_p3, &pre.p2_from_p3, x_rel.norm());
            if r3.n == 0 {
                elbow_excess = elbow_excess.min(r3.excess);
                continue;
            }
            let shoulder = self.shoulder_label(&x);
            let (h6_1, probe_1) = (
                rotate_by(&h[0], t1, &r06_h6),
                rotate_by(&h[0], t1, &r06_probe),
            );
            for &t3 in &r3.rotors[..r3.n] {
                let q3 = t3.angle();
                let y = p[2] + rotate_by(&h[2], t3, &pre.w0_from_p3);
                let t2 = sp1_rotor(&h[1], &(y - p[1]), &x_rel);
                let q2 = t2.angle();
                let elbow_pt = rotate_by(&h[1], t2, &pre.p3_from_p2);
                let elbow = self.elbow_label(&h[1], &x_rel, &elbow_pt);
                // Wrist: R(h4,q4) R(h5,q5) R(h6,q6) = R03ᵀ R06 = R(h3,−q3) R(h2,−q2) R(h1,−q1) R06
                let back = |v: &Vec3| rotate_by(&h[2], t3.inv(), &rotate_by(&h[1], t2.inv(), v));
                let (v, rw_probe) = (back(&h6_1), back(&probe_1));
                let (nw, sols) = sp2_rotors(&h[3], &h[4], &v, &h[5]);
                for &(t4, t5) in &sols[..nw] {
                    // q6 from R(h6, q6) = R(h5, −q5) R(h4, −q4) Rw, probing ⟂ h6.
                    let lhs = rotate_by(&h[4], t5.inv(), &rotate_by(&h[3], t4, &rw_probe));
                    let q6 = sp1(&h[5], &pre.probe6, &lhs);
                    if n < MAX_BRANCHES {
                        out[n] = Branch {
                            q: [q1, q2, q3, -t4.angle(), t5.angle(), q6].map(wrap_angle),
                            shoulder: Some(shoulder),
                            elbow: Some(elbow),
                            wrist: Some(self.wrist_label(&rotate_by(&h[4], t5, &h[5]))),
                        };
                        n += 1;
                    }
                }
            }
        }
        if n == 0 {
            return Err(self.elbow_error(elbow_excess));
        }
        Ok(n)
    }

    fn three_parallel(
        &self,
        target: &Pose,
        out: &mut [Branch; MAX_BRANCHES],
    ) -> Result<usize, IkError> {
        let (h, p) = (&self.g.h, &self.g.p);
        let pre = &self.pre;
        let a = h[1];
        let p56 = self.wrist_point;
        let pt = transform_point(target, &pre.wrist_in_tcp);
        let r06: Rotation = target.rotation * pre.tcp0_rotation_inv;
        let h6w = r06 * h[5];
        let r06_probe = r06 * pre.probe6;
        let r1 = sp4_rotors(&a, &h[0], &(pt - p[0]), pre.wrist_along_h2);
        if r1.n == 0 {
            return Err(self.shoulder_error(&pt, &p56));
        }
        let mut n = 0;
        let mut elbow_excess: Real = Real::INFINITY;
        for &t1 in &r1.rotors[..r1.n] {
            let q1 = -t1.angle();
            let x = p[0] + rotate_by(&h[0], t1, &(pt - p[0]));
            let shoulder = self.shoulder_label(&x);
            // R(h1, −q1) R06 = R(a, θ) R5 R6, applied to h6 and to the probe ⟂ h6.
            let h6_local = rotate_by(&h[0], t1, &h6w);
            let probe_local = rotate_by(&h[0], t1, &r06_probe);
            let r5 = sp4_rotors(&a, &h[4], &h[5], a.dot(&h6_local));
            for &t5 in &r5.rotors[..r5.n] {
                let q5 = t5.angle();
                let h6_after5 = rotate_by(&h[4], t5, &h[5]);
                let wrist = self.wrist_label(&h6_after5);
                let t_theta = if h6_after5.cross(&a).norm() > 1e-9 {
                    sp1_rotor(&a, &h6_after5, &h6_local)
                } else {
                    // Wrist singular (axis 6 ∥ axes 2–4): θ and q6 couple; choose q6 = 0.
                    let probe = pre.probe2;
                    let moved = rotate_by(&h[0], t1, &(r06 * probe));
                    sp1_rotor(&a, &rotate_by(&h[4], t5, &probe), &moved)
                };
                let theta = t_theta.angle();
                let lhs = rotate_by(&h[4], t5.inv(), &rotate_by(&a, t_theta.inv(), &probe_local));
                let q6 = sp1(&h[5], &pre.probe6, &lhs);
                // Planar 2R of axes 2, 3, 4: Z = R(a, q2)[(P3 − P2) + R(a, q3)(P4 − P3)].
                let z = x - p[1] - rotate_by(&a, t_theta, &pre.w0_from_p4);
                let r3 = sp3_rotors(&a, &pre.p4_from_p3, &pre.p2_from_p3, z.norm());
                if r3.n == 0 {
                    elbow_excess = elbow_excess.min(r3.excess);
                    continue;
                }
                for &t3 in &r3.rotors[..r3.n] {
                    let q3 = t3.angle();
                    let arm = pre.p3_from_p2 + rotate_by(&a, t3, &pre.p4_from_p3);
                    let t2 = sp1_rotor(&a, &arm, &z);
                    let q2 = t2.angle();
                    let q4 = theta - q2 - q3;
                    let elbow_pt = rotate_by(&a, t2, &pre.p3_from_p2);
                    if n < MAX_BRANCHES {
                        out[n] = Branch {
                            q: [q1, q2, q3, q4, q5, q6].map(wrap_angle),
                            shoulder: Some(shoulder),
                            elbow: Some(self.elbow_label(&a, &z, &elbow_pt)),
                            wrist: Some(wrist),
                        };
                        n += 1;
                    }
                }
            }
        }
        if n == 0 {
            if elbow_excess.is_finite() {
                return Err(self.elbow_error(elbow_excess));
            }
            return Err(IkError::OrientationUnreachable {
                robot: self.robot.clone(),
                angle: 0.0,
            });
        }
        Ok(n)
    }

    /// The spherical-wrist solver specialised by [`Fast6R`] (orthogonal wrist axes): q1, q3
    /// and q2 as in [`Self::spherical`], with the elbow's SP3 constants precomputed, then
    /// both wrist solutions at once from [`OrthoWrist::solve`]. `Ok(None)` when a branch is
    /// near the wrist singularity: the caller then runs the general solver.
    fn spherical_fast(
        &self,
        f: &Fast6R,
        target: &Pose,
        out: &mut [Branch; MAX_BRANCHES],
        verify: bool,
    ) -> Result<Option<Found>, IkError> {
        let (h, p) = (&self.g.h, &self.g.p);
        let pre = &self.pre;
        let wt = transform_point(target, &pre.wrist_in_tcp);
        let [g6, g5, gu] = f.wrist.targets(&target.rotation);
        // q1: h2 · R(h1, −q1)(Wt − P1) = h2 · (W0 − P1)
        let r1 = sp4_rotors(&h[1], &h[0], &(wt - p[0]), pre.wrist_along_h2);
        if r1.n == 0 {
            return Err(self.shoulder_error(&wt, &self.wrist_point));
        }
        let mut may_repeat = r1.n == 2 && near(r1.rotors[0], r1.rotors[1]);
        let mut n = 0;
        let mut elbow_excess: Real = Real::INFINITY;
        for &t1 in &r1.rotors[..r1.n] {
            let q1 = -t1.angle();
            let x = p[0] + rotate_by(&h[0], t1, &(wt - p[0]));
            let x_rel = x - p[1];
            // q3: ‖R(h3, q3)(W0 − P3) + (P3 − P2)‖ = ‖X − P2‖
            let r3 = f.elbow.solve(x_rel.norm_squared());
            if r3.n == 0 {
                elbow_excess = elbow_excess.min(r3.excess);
                continue;
            }
            may_repeat |= r3.n == 2 && near(r3.rotors[0], r3.rotors[1]);
            let shoulder = self.shoulder_label(&x);
            let v1 = rotate_by(&h[0], t1, &g6); // R(h1, −q1) R06 h6
            for (&t3, &q3) in r3.rotors[..r3.n].iter().zip(&r3.angles) {
                let y = p[2] + rotate_by(&h[2], t3, &pre.w0_from_p3);
                let t2 = sp1_rotor(&h[1], &(y - p[1]), &x_rel);
                // The certificate: R(h2, q2)(Y − P2) = X − P2 puts the wrist centre where
                // the target wants it (the rest is forward computation).
                if verify && !arm_closes(&[t1, t3, t2], &rotate_by(&h[1], t2, &(y - p[1])), &x_rel)
                {
                    return Ok(None);
                }
                let q2 = t2.angle();
                let elbow_pt = rotate_by(&h[1], t2, &pre.p3_from_p2);
                let elbow = self.elbow_label(&h[1], &x_rel, &elbow_pt);
                // Rw = R03ᵀ R06: Rw h6 = R(h3, −q3) R(h2, −q2) R(h1, −q1) R06 h6, and
                // R03 h4 = R(h1, q1) R(h2, q2) R(h3, q3) h4.
                let v = rotate_by(&h[2], t3.inv(), &rotate_by(&h[1], t2.inv(), &v1));
                let w = rotate_by(
                    &h[0],
                    t1.inv(),
                    &rotate_by(&h[1], t2, &rotate_by(&h[2], t3, &f.wrist.e1)),
                );
                let Some(pair) = f.wrist.solve(&v, &w, &g5, &gu, verify) else {
                    return Ok(None);
                };
                // The general solver's order: flip first, then no flip.
                for s in [&pair[1], &pair[0]] {
                    if n < MAX_BRANCHES {
                        out[n] = Branch {
                            q: [q1, q2, q3, s.first_angle, s.q5, s.q6].map(wrap_angle),
                            shoulder: Some(shoulder),
                            elbow: Some(elbow),
                            wrist: Some(s.wrist),
                        };
                        n += 1;
                    }
                }
            }
        }
        if n == 0 {
            return Err(self.elbow_error(elbow_excess));
        }
        Ok(Some(Found { n, may_repeat }))
    }

    /// The three-parallel solver specialised by [`Fast6R`]: after q1, the wrist
    /// `R(a, θ) R(h5, q5) R(h6, q6) = R(h1, −q1) R06` (θ = q2 + q3 + q4) gives both
    /// (θ, q5, q6) at once; then the planar 2R of axes 2–4 with the SP3 constants
    /// precomputed. `Ok(None)` near the wrist singularity (the general solver then runs).
    fn three_parallel_fast(
        &self,
        f: &Fast6R,
        target: &Pose,
        out: &mut [Branch; MAX_BRANCHES],
        verify: bool,
    ) -> Result<Option<Found>, IkError> {
        let (h, p) = (&self.g.h, &self.g.p);
        let pre = &self.pre;
        let a = h[1];
        let pt = transform_point(target, &pre.wrist_in_tcp);
        let [g6, g5, gu] = f.wrist.targets(&target.rotation);
        let r1 = sp4_rotors(&a, &h[0], &(pt - p[0]), pre.wrist_along_h2);
        if r1.n == 0 {
            return Err(self.shoulder_error(&pt, &self.wrist_point));
        }
        let mut may_repeat = r1.n == 2 && near(r1.rotors[0], r1.rotors[1]);
        let mut n = 0;
        let mut elbow_excess: Real = Real::INFINITY;
        for &t1 in &r1.rotors[..r1.n] {
            let q1 = -t1.angle();
            let x = p[0] + rotate_by(&h[0], t1, &(pt - p[0]));
            let shoulder = self.shoulder_label(&x);
            let v = rotate_by(&h[0], t1, &g6); // R(h1, −q1) R06 h6
            let w = rotate_by(&h[0], t1.inv(), &a); // R(h1, q1) a
            let Some(pair) = f.wrist.solve(&v, &w, &g5, &gu, verify) else {
                return Ok(None);
            };
            // The general solver's order: the q5 root φ + δ (no flip) first.
            for s in &pair {
                let theta = s.first_angle;
                // Planar 2R of axes 2, 3, 4: Z = R(a, q2)[(P3 − P2) + R(a, q3)(P4 − P3)].
                let z = x - p[1] - rotate_by(&a, s.first, &pre.w0_from_p4);
                let r3 = f.elbow.solve(z.norm_squared());
                if r3.n == 0 {
                    elbow_excess = elbow_excess.min(r3.excess);
                    continue;
                }
                may_repeat |= r3.n == 2 && near(r3.rotors[0], r3.rotors[1]);
                for (&t3, &q3) in r3.rotors[..r3.n].iter().zip(&r3.angles) {
                    let arm = pre.p3_from_p2 + rotate_by(&a, t3, &pre.p4_from_p3);
                    let t2 = sp1_rotor(&a, &arm, &z);
                    // The certificate: R(a, q2)·arm = z puts the point on axes 5 and 6
                    // where the target wants it (the rest is forward computation).
                    if verify && !arm_closes(&[t1, t3, t2, s.first], &rotate_by(&a, t2, &arm), &z) {
                        return Ok(None);
                    }
                    let q2 = t2.angle();
                    let elbow_pt = rotate_by(&a, t2, &pre.p3_from_p2);
                    if n < MAX_BRANCHES {
                        out[n] = Branch {
                            q: [q1, q2, q3, theta - q2 - q3, s.q5, s.q6].map(wrap_angle),
                            shoulder: Some(shoulder),
                            elbow: Some(self.elbow_label(&a, &z, &elbow_pt)),
                            wrist: Some(s.wrist),
                        };
                        n += 1;
                    }
                }
            }
        }
        if n == 0 {
            return Err(self.elbow_error(elbow_excess));
        }
        Ok(Some(Found { n, may_repeat }))
    }

    fn shoulder_error(&self, wt: &Vec3, w0: &Vec3) -> IkError {
        let (h, p) = (&self.g.h, &self.g.p);
        let dist = super::geometry::distance_to_axis(wt, &p[0], &h[0]);
        let offset = h[1].dot(&(w0 - p[0])).abs();
        IkError::InsideShoulderOffset {
            robot: self.robot.clone(),
            distance: (offset - dist).max(0.0),
            offset,
            what: "shoulder offset",
        }
    }

    fn elbow_error(&self, excess: Real) -> IkError {
        // SP3's excess is |c| − hypot(a, b) of ‖·‖² / 2; convert to a distance.
        let (h, p) = (&self.g.h, &self.g.p);
        let (a_len, b_len) = match self.structure {
            Structure::SphericalWrist => (
                super::geometry::distance_to_axis(&p[2], &p[1], &h[1]),
                super::geometry::distance_to_axis(&self.wrist_point, &p[2], &h[2]),
            ),
            _ => (
                super::geometry::distance_to_axis(&p[2], &p[1], &h[1]),
                super::geometry::distance_to_axis(&p[3], &p[2], &h[2]),
            ),
        };
        let reach = a_len + b_len;
        // ‖X−P2‖² = a² + b² − 2c ± 2ab; excess e in c means the squared distance misses by 2e.
        let distance = (reach * reach + 2.0 * excess).sqrt() - reach;
        IkError::BeyondReach {
            robot: self.robot.clone(),
            distance: distance.max(0.0),
            reach,
        }
    }
}

/// Constant geometry of the 6R solvers, computed once in [`AnalyticIk::new`] (zeros for
/// the planar ones). Points are named 1-based as in the module doc: `p3_from_p2` is
/// `P3 − P2` (the vector from P2 to P3), `w0` the wrist point at q = 0.
#[derive(Debug, Clone)]
struct Precomputed {
    /// The wrist point in the TCP frame at q = 0: `M⁻¹ W0` (the target maps it to Wt).
    wrist_in_tcp: Vec3,
    /// `R(M)ᵀ`: `R06 = R(target) R(M)ᵀ`.
    tcp0_rotation_inv: Rotation,
    /// `h2 · (W0 − P1)`, the wrist point's fixed component along axis 2 (SP4 for q1).
    wrist_along_h2: Real,
    /// A unit vector ⟂ h6 (probe for q6) and one ⟂ h2 (probe for the singular wrist).
    probe6: Vec3,
    probe2: Vec3,
    p3_from_p2: Vec3,
    p2_from_p3: Vec3,
    p4_from_p3: Vec3,
    w0_from_p3: Vec3,
    w0_from_p4: Vec3,
    /// The specialised 6R path, when the geometry allows it.
    fast: Option<Fast6R>,
}

impl Precomputed {
    fn of(g: &ZeroGeometry, w0: &Vec3) -> Precomputed {
        let (h, p) = (&g.h, &g.p);
        let point = |i: usize| p.get(i).copied().unwrap_or_else(Vec3::zeros);
        let axis = |i: usize| h.get(i).copied().unwrap_or_else(Vec3::z);
        Precomputed {
            wrist_in_tcp: transform_point(&g.m.inverse(), w0),
            tcp0_rotation_inv: g.m.rotation.inverse(),
            wrist_along_h2: axis(1).dot(&(w0 - point(0))),
            probe6: perpendicular(&axis(5)),
            probe2: perpendicular(&axis(1)),
            p3_from_p2: point(2) - point(1),
            p2_from_p3: point(1) - point(2),
            p4_from_p3: point(3) - point(2),
            w0_from_p3: w0 - point(2),
            w0_from_p4: w0 - point(3),
            fast: Fast6R::of(g, w0),
        }
    }
}

/// Constants of the specialised 6R solvers: the elbow's SP3 (distance from axis 2 to the
/// wrist point, only `d` changes per target) and an orthogonal wrist.
#[derive(Debug, Clone)]
struct Fast6R {
    elbow: Sp3Fixed,
    wrist: OrthoWrist,
}

impl Fast6R {
    /// `None` unless the robot is a 6R spherical-wrist or three-parallel arm whose wrist is
    /// orthogonal (h4 ⟂ h5 ⟂ h6, resp. a ⟂ h5 ⟂ h6); three-parallel arms also need axes 2,
    /// 3 and 4 pointing the same way (θ = q2 + q3 + q4).
    fn of(g: &ZeroGeometry, w0: &Vec3) -> Option<Fast6R> {
        let (h, p) = (&g.h, &g.p);
        match Structure::detect(g) {
            Structure::SphericalWrist => Some(Fast6R {
                elbow: Sp3Fixed::new(&h[2], &(w0 - p[2]), &(p[1] - p[2])),
                wrist: OrthoWrist::of(&h[3], &h[4], &h[5], &g.m)?,
            }),
            Structure::ThreeParallel => {
                let same_way = (h[1] - h[2]).norm() < 1e-12 && (h[1] - h[3]).norm() < 1e-12;
                same_way.then_some(())?;
                Some(Fast6R {
                    elbow: Sp3Fixed::new(&h[1], &(p[3] - p[2]), &(p[1] - p[2])),
                    wrist: OrthoWrist::of(&h[1], &h[4], &h[5], &g.m)?,
                })
            }
            _ => None,
        }
    }
}

/// Below this sine of the wrist bend (axis 6 against axis 4) the wrist's outer angles are
/// ill-conditioned for the Euler formulas: the general SP2 solver takes over.
const WRIST_FAST_MIN_SIN: Real = 1e-4;

/// A wrist `R(e1, α) R(e2, q5) R(h6, γ)` with e1 ⟂ e2 and h6 ⟂ e2 at q = 0, so that
/// h6 = R(e2, β) e1. In the frame E = (e1, e2, e3 = e1 × e2) it is an x-y-x Euler sequence:
/// `Eᵀ Rw E Ry(β) = Rx(α) Ry(q5 + β) Rx(γ)`, whose second solution is (α + π, −(q5 + β), γ + π):
/// both come from one matrix, with three `atan2`s.
#[derive(Debug, Clone)]
struct OrthoWrist {
    e1: Vec3,
    e2: Vec3,
    e3: Vec3,
    /// h6 = R(e2, β) e1.
    beta: Real,
    /// `R(M)ᵀ h6`, `R(M)ᵀ e2`, `R(M)ᵀ (h6 × e2)`: the columns f1, f2, f3 of E Ry(β) carried
    /// back through the TCP's zero rotation, so that R06 fⱼ = R(target) · these.
    m_f: [Vec3; 3],
}

/// One solution of [`OrthoWrist::solve`]: the first wrist angle (q4, or θ for the UR
/// family) as a rotor and an angle (not wrapped), q5 and q6 (not wrapped) and the label.
#[derive(Debug, Clone, Copy)]
struct WristSolution {
    first: Rotor,
    first_angle: Real,
    q5: Real,
    q6: Real,
    wrist: Wrist,
}

impl OrthoWrist {
    fn of(e1: &Vec3, e2: &Vec3, h6: &Vec3, m: &Pose) -> Option<OrthoWrist> {
        if e1.dot(e2).abs() > 1e-12 || e2.dot(h6).abs() > 1e-12 {
            return None;
        }
        let e3 = e1.cross(e2);
        let m_inv = m.rotation.inverse();
        Some(OrthoWrist {
            e1: *e1,
            e2: *e2,
            e3,
            beta: sp1(e2, e1, h6),
            m_f: [m_inv * h6, m_inv * e2, m_inv * h6.cross(e2)],
        })
    }

    /// `R06 fⱼ` for the target's rotation.
    fn targets(&self, r: &Rotation) -> [Vec3; 3] {
        self.m_f.map(|f| r * f)
    }

    /// Both solutions, [no flip, flip], from `v = Rw h6` (Rw = R_armᵀ R06), `w = R_arm e1`
    /// and `g = R06 f2`, `gu = R06 f3`: with M = Eᵀ Rw E Ry(β), M₁₁ = e1·v, M₂₁ = e2·v,
    /// M₃₁ = e3·v, M₁₂ = w·g, M₁₃ = w·gu, and Rx(α) Ry(b) Rx(γ) has M₁₁ = cos b,
    /// (M₂₁, M₃₁) = sin b (sin α, −cos α), (M₁₂, M₁₃) = sin b (sin γ, cos γ).
    /// `None` when sin b < [`WRIST_FAST_MIN_SIN`].
    ///
    /// With `verify`, also `None` unless M's first column and first row are unit (to
    /// [`UNIT_TOL`]): then M is a rotation as far as these entries show, and the angles
    /// reproduce it.
    fn solve(
        &self,
        v: &Vec3,
        w: &Vec3,
        g: &Vec3,
        gu: &Vec3,
        verify: bool,
    ) -> Option<[WristSolution; 2]> {
        let (m11, m21, m31) = (self.e1.dot(v), self.e2.dot(v), self.e3.dot(v));
        let (m12, m13) = (w.dot(g), w.dot(gu));
        let sb2 = m21 * m21 + m31 * m31;
        let sb = sb2.sqrt();
        if sb.is_nan() || sb < WRIST_FAST_MIN_SIN {
            return None;
        }
        if verify {
            let column = m11 * m11 + sb2 - 1.0;
            let row = m11 * m11 + m12 * m12 + m13 * m13 - 1.0;
            if !(column.abs() <= UNIT_TOL && row.abs() <= UNIT_TOL) {
                return None;
            }
        }
        let first = Rotor {
            c: -m31 / sb,
            s: m21 / sb,
        };
        let alpha = atan2(m21, -m31);
        let b = atan2(sb, m11);
        let gamma = atan2(m12, m13);
        // Label: h5 · (h4 × R(h5, q5) h6) = sin b, positive for the first solution.
        Some([
            WristSolution {
                first,
                first_angle: alpha,
                q5: b - self.beta,
                q6: gamma,
                wrist: Wrist::NoFlip,
            },
            WristSolution {
                first: Rotor {
                    c: -first.c,
                    s: -first.s,
                },
                first_angle: alpha + PI,
                q5: -b - self.beta,
                q6: gamma + PI,
                wrist: Wrist::Flip,
            },
        ])
    }
}

/// How far from 1 the squared norms of the certificate may be (rotors, the wrist matrix's
/// first row and column, the target rotation's columns).
const UNIT_TOL: Real = 1e-9;

/// The fast paths' certificate for one arm: the rotors are unit and the SP1 that closes
/// the arm leaves a residual within [`super::IK_POSITION_TOLERANCE`].
#[inline]
fn arm_closes(rotors: &[Rotor], moved: &Vec3, goal: &Vec3) -> bool {
    let tol = super::IK_POSITION_TOLERANCE;
    rotors
        .iter()
        .all(|r| (r.c * r.c + r.s * r.s - 1.0).abs() <= UNIT_TOL)
        && (moved - goal).norm_squared() <= tol * tol
}

/// Whether `r`'s columns are orthonormal to [`UNIT_TOL`] (a `Rotation` made from a
/// user's matrix is only checked to 1e-6).
fn orthonormal(r: &Rotation) -> bool {
    let m = r.matrix();
    let (a, b, c) = (m.column(0), m.column(1), m.column(2));
    [
        a.dot(&a) - 1.0,
        b.dot(&b) - 1.0,
        c.dot(&c) - 1.0,
        a.dot(&b),
        a.dot(&c),
        b.dot(&c),
    ]
    .iter()
    .all(|x| x.abs() <= UNIT_TOL)
}

/// `‖v‖` without overflow for huge components (scaled by the largest).
fn robust_norm(v: &Vec3) -> Real {
    let m = v.amax();
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    (v / m).norm() * m
}

/// A unit vector perpendicular to unit `k`.
fn perpendicular(k: &Vec3) -> Vec3 {
    let other = if k.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    k.cross(&other).normalize()
}

/// Whether two joint vectors are equal modulo 2π (to 1e-9 rad).
fn same_mod_2pi(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| {
        let d = (x - y).abs();
        d < 1e-9 || (d > PI && wrap_angle(x - y).abs() < 1e-9)
    })
}

/// The turns k for which `v + 2πk` lies inside the joint's limits (at most 17 of them);
/// empty (lo > hi) when there is none.
fn turn_range(j: &crate::model::Joint, v: Real) -> (i64, i64) {
    let lo = ceil_int((j.limits.min - v) / (2.0 * PI));
    let hi = floor_int((j.limits.max - v) / (2.0 * PI));
    (lo, hi.min(lo.saturating_add(16)))
}

/// `x.floor() as i64` by truncation (the baseline x86-64 target has no rounding
/// instruction, so `floor` is a library call); saturating as `as` is.
fn floor_int(x: Real) -> i64 {
    let t = x as i64;
    if (t as Real) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `x.ceil() as i64` (see [`floor_int`]).
fn ceil_int(x: Real) -> i64 {
    let t = x as i64;
    if (t as Real) < x {
        t.saturating_add(1)
    } else {
        t
    }
}

/// The 2π-equivalent of `v` inside the joint's limits that minimises `w (x − r)²` (the
/// lowest one on a tie, as the first of [`Expand::AllTurns`]' list); `None` when no
/// equivalent lies inside the limits.
fn nearest_turn(j: &crate::model::Joint, v: Real, r: Real, w: Real) -> Option<Real> {
    let at = |k: i64| v + 2.0 * PI * k as Real;
    if w > 0.0 && j.limits.max - j.limits.min < 32.0 * PI {
        // Common case without the turn range's divisions: the nearest equivalent of r is
        // inside the limits; an exact tie with its neighbour goes to the lower one.
        let t = (r - v) * (0.5 / PI);
        let k0 = if t >= 0.0 {
            (t + 0.5) as i64
        } else {
            -((0.5 - t) as i64)
        };
        let x = at(k0);
        if j.limits.contains(x) {
            let (below, above) = (at(k0 - 1), at(k0 + 1));
            let cost = |y: Real| (y - r) * (y - r);
            if j.limits.contains(below) && cost(below) <= cost(x) {
                return Some(below);
            }
            if j.limits.contains(above) && cost(above) < cost(x) {
                return Some(above);
            }
            return Some(x);
        }
    }
    let (lo, hi) = turn_range(j, v);
    if lo > hi {
        return None;
    }
    if w <= 0.0 {
        // Weight 0: every equivalent ties, the lowest wins; negative: the farthest wins.
        if w == 0.0 {
            return Some(at(lo));
        }
        let (a, b) = (at(lo), at(hi));
        return Some(if w * (b - r) * (b - r) < w * (a - r) * (a - r) {
            b
        } else {
            a
        });
    }
    // The cost is convex in x: the nearest equivalent of r if it is inside the limits (or
    // the one below it on an exact tie), else the nearest end of the turn range.
    let t = (r - v) / (2.0 * PI);
    let k0 = if t >= 0.0 {
        (t + 0.5) as i64
    } else {
        -((0.5 - t) as i64)
    };
    let k0 = k0.clamp(lo, hi);
    let x = at(k0);
    if k0 > lo {
        let below = at(k0 - 1);
        if w * (below - r) * (below - r) <= w * (x - r) * (x - r) {
            return Some(below);
        }
    }
    if k0 < hi {
        let above = at(k0 + 1);
        if w * (above - r) * (above - r) < w * (x - r) * (x - r) {
            return Some(above);
        }
    }
    Some(x)
}

/// [`Expand::OnePerBranch`]'s value of one joint: `v` (wrapped) if it is inside the limits
/// or no 2π-equivalent is, else the 2π-equivalent inside the limits closest to 0 (the
/// smaller one on a tie).
fn branch_value(j: &crate::model::Joint, v: Real) -> Real {
    if !j.motion.is_revolute() {
        return v;
    }
    // Inside the limits (and fewer than 16 turns above the lower one: turn_range then has
    // lo ≤ 0 ≤ hi): v itself, as below, without the divisions and roundings.
    if j.limits.contains(v) && v - j.limits.min < 32.0 * PI {
        return v;
    }
    // Outside the limits with both neighbouring equivalents outside too (the others are
    // farther): no equivalent inside, v itself, again without the divisions.
    if !j.limits.contains(v) && v + 2.0 * PI > j.limits.max && v - 2.0 * PI < j.limits.min {
        return v;
    }
    let (lo, hi) = turn_range(j, v);
    if lo > hi || (lo <= 0 && 0 <= hi) {
        return v;
    }
    let nearest = (-v / (2.0 * PI)).round() as i64;
    let mut best = Real::INFINITY;
    for k in (nearest - 1).max(lo)..=(nearest + 1).min(hi) {
        let x = v + 2.0 * PI * k as Real;
        if x.abs() < best.abs() {
            best = x;
        }
    }
    if best.is_finite() {
        best
    } else {
        // The nearest turns lie outside [lo, hi]: the closest to 0 is an end of the range.
        let (a, b) = (v + 2.0 * PI * lo as Real, v + 2.0 * PI * hi as Real);
        if b.abs() < a.abs() {
            b
        } else {
            a
        }
    }
}

/// Writes the branch's solution(s) with limit flags and labels into `out[used..]`, reusing
/// the buffers of solutions already there; returns the new number of used solutions.
fn expand_turns(
    model: &RobotModel,
    b: &Branch,
    q: &[Real],
    expand: Expand,
    out: &mut Vec<IkSolution>,
    used: usize,
) -> usize {
    if expand == Expand::OnePerBranch {
        // No candidate lists: the value is picked per joint without allocating.
        return put_solution(
            model,
            b,
            out,
            used,
            model.joints.iter().zip(q).map(|(j, &v)| branch_value(j, v)),
        );
    }
    // 2π-equivalent values of each joint inside its limits (on the stack).
    let dof = q.len().min(MAX_DOF);
    let mut candidates = [[0.0; MAX_TURNS]; MAX_DOF];
    let mut counts = [0usize; MAX_DOF];
    for ((j, &v), (c, count)) in model
        .joints
        .iter()
        .zip(q)
        .zip(candidates.iter_mut().zip(counts.iter_mut()))
    {
        if !j.motion.is_revolute() {
            c[0] = v;
            *count = 1;
            continue;
        }
        let (lo, hi) = turn_range(j, v);
        for k in lo..=hi {
            c[*count] = v + 2.0 * PI * k as Real;
            *count += 1;
        }
    }
    if counts[..dof].contains(&0) {
        return put_solution(model, b, out, used, q.iter().copied());
    }
    // Joints that turn many times (limits of ±360 rad, URDF `continuous` joints) would give
    // up to 17⁶ combinations per branch: keep at most MAX_EXPANDED, dropping the candidates
    // farthest from zero of the joint with the most until the product fits.
    loop {
        let product = counts[..dof]
            .iter()
            .try_fold(1usize, |p, &c| p.checked_mul(c))
            .unwrap_or(usize::MAX);
        if product <= MAX_EXPANDED {
            break;
        }
        let (widest, _) = counts[..dof]
            .iter()
            .enumerate()
            .max_by_key(|(i, &c)| (c, std::cmp::Reverse(*i)))
            .unwrap_or((0, &1));
        let (c, n) = (&mut candidates[widest], &mut counts[widest]);
        if c[0].abs() > c[*n - 1].abs() {
            c.copy_within(1..*n, 0);
        }
        *n -= 1;
    }
    let mut idx = [0usize; MAX_DOF];
    let mut used = used;
    loop {
        used = put_solution(
            model,
            b,
            out,
            used,
            idx[..dof].iter().zip(&candidates).map(|(i, c)| c[*i]),
        );
        let mut d = 0;
        while d < dof {
            idx[d] += 1;
            if idx[d] < counts[d] {
                break;
            }
            idx[d] = 0;
            d += 1;
        }
        if d == dof {
            break;
        }
    }
    used
}

/// Writes one solution with its limit flag and labels into `out[used]` (reusing the
/// buffers of the solution there, if any); returns `used + 1`.
fn put_solution(
    model: &RobotModel,
    b: &Branch,
    out: &mut Vec<IkSolution>,
    used: usize,
    joints: impl Iterator<Item = Real>,
) -> usize {
    if used == out.len() {
        out.push(IkSolution {
            joints: Vec::with_capacity(model.dof()),
            config: Config::default(),
            within_limits: false,
        });
    }
    // One pass into arrays, then two slice copies (no per-element capacity checks).
    let (mut q, mut turns, mut within, mut n) = ([0.0; MAX_DOF], [0; MAX_DOF], true, 0);
    for ((j, v), (slot, turn)) in model
        .joints
        .iter()
        .zip(joints)
        .zip(q.iter_mut().zip(turns.iter_mut()))
    {
        *slot = v;
        *turn = turn_of(v);
        within &= j.limits.contains(v);
        n += 1;
    }
    let s = &mut out[used];
    s.joints.clear();
    s.joints.extend_from_slice(&q[..n]);
    s.within_limits = within;
    s.config.shoulder = b.shoulder;
    s.config.elbow = b.elbow;
    s.config.wrist = b.wrist;
    s.config.turns.clear();
    s.config.turns.extend_from_slice(&turns[..n]);
    used + 1
}

/// All closed-form solutions (convenience: builds the solver each call; keep an
/// [`AnalyticIk`] for repeated use).
pub fn ik_analytic(
    model: &RobotModel,
    target: &Pose,
    expand: Expand,
) -> Result<Vec<IkSolution>, IkError> {
    let solver = AnalyticIk::new(model)?;
    let mut out = Vec::new();
    solver.solve(model, target, expand, &mut out)?;
    Ok(out)
}

/// The point the closed form solves for first: the wrist centre (spherical wrist), the
/// intersection of axes 5 and 6 (three parallel), or the TCP (planar), at q = 0.
pub fn wrist_point(g: &ZeroGeometry, structure: Structure) -> Vec3 {
    let (h, p) = (&g.h, &g.p);
    let found = match structure {
        Structure::SphericalWrist => intersection(&p[3], &h[3], &p[4], &h[4]),
        Structure::ThreeParallel => intersection(&p[4], &h[4], &p[5], &h[5]),
        _ => None,
    };
    found.unwrap_or(g.m.translation.vector)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Joint, Motion, Range};

    fn shipped(name: &str) -> RobotModel {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(format!("{name}.toml"));
        crate::model::load_robot(&path).unwrap()
    }

    #[test]
    fn orthogonal_wrist_gives_both_euler_solutions() {
        // An orthonormal frame tilted away from the base axes, h6 = R(e2, β) e1 with β = 0.7,
        // and a zero TCP rotation; rotations built by nalgebra's axis-angle (not Rodrigues).
        use nalgebra::Unit;
        let e1 = Vec3::new(0.3, -0.5, 0.8).normalize();
        let e2 = e1.cross(&Vec3::new(1.0, 0.2, -0.1)).normalize();
        let beta = 0.7;
        let rot = |k: &Vec3, t: Real| Rotation::from_axis_angle(&Unit::new_normalize(*k), t);
        let h6 = rot(&e2, beta) * e1;
        let m = Pose::from_parts(
            nalgebra::Translation3::new(0.1, 0.2, 0.3),
            rot(&Vec3::new(1.0, 1.0, 0.0), 0.4),
        );
        let wrist = OrthoWrist::of(&e1, &e2, &h6, &m).unwrap();
        assert!((wrist.beta - beta).abs() < 1e-14);
        for (q4, q5, q6) in [(0.3, 0.5, -2.0), (-2.9, -1.2, 3.0), (1.0, 2.8, 0.2)] {
            let rw = rot(&e1, q4) * rot(&e2, q5) * rot(&h6, q6);
            let r06 = rw; // arm rotation = identity
            let [g6, g5, gu] = wrist.targets(&(r06 * m.rotation));
            let pair = wrist.solve(&(r06 * h6), &e1, &g5, &gu, true).unwrap();
            assert!((g6 - r06 * h6).norm() < 1e-14);
            for s in &pair {
                let back = rot(&e1, s.first_angle) * rot(&e2, s.q5) * rot(&h6, s.q6);
                assert!((back.matrix() - rw.matrix()).abs().max() < 1e-12, "{s:?}");
                assert!((s.first.c - s.first_angle.cos()).abs() < 1e-14);
                assert!((s.first.s - s.first_angle.sin()).abs() < 1e-14);
                // Label: sign of h5 · (h4 × R(h5, q5) h6), as the general solver computes it.
                let bend = e2.dot(&e1.cross(&(rot(&e2, s.q5) * h6)));
                assert_eq!(s.wrist == Wrist::NoFlip, bend > 0.0, "{s:?}");
            }
            // The input is one of the two (which one: the sign of sin(q5 + β)).
            let mine = &pair[if (q5 + beta).sin() > 0.0 { 0 } else { 1 }];
            for (a, b) in [(mine.first_angle, q4), (mine.q5, q5), (mine.q6, q6)] {
                assert!(
                    wrap_angle(a - b).abs() < 1e-12,
                    "{mine:?} vs {q4} {q5} {q6}"
                );
            }
        }
        // Axis 6 along axis 4 (q5 = −β): singular, left to the general solver.
        let rw = rot(&e1, 0.3) * rot(&e2, -beta) * rot(&h6, 0.2);
        let [_, g5, gu] = wrist.targets(&(rw * m.rotation));
        assert!(wrist.solve(&(rw * h6), &e1, &g5, &gu, true).is_none());
        // Not orthogonal: no specialised wrist.
        let tilted = (e2 + e1 * 0.1).normalize();
        assert!(OrthoWrist::of(&e1, &tilted, &h6, &m).is_none());
    }

    #[test]
    fn specialised_and_general_6r_solvers_agree() {
        // Two implementations: the specialised one (fixed SP3, Euler wrist) against the
        // general one (SP3 and SP2 per target), branch by branch: count, order, labels,
        // joints modulo 2π.
        for name in ["ur5", "denso_vp6242", "puma560"] {
            let model = shipped(name);
            let solver = AnalyticIk::new(&model).unwrap();
            let fast = solver.pre.fast.as_ref().expect("specialised path");
            let mut seed = 0x5eed_u64;
            let mut next = move || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as Real / (1u64 << 53) as Real
            };
            let blank = Branch {
                q: [0.0; 6],
                shoulder: None,
                elbow: None,
                wrist: None,
            };
            for _ in 0..200 {
                let q: Vec<Real> = model
                    .joints
                    .iter()
                    .map(|j| {
                        let (lo, hi) = (j.limits.min.max(-PI), j.limits.max.min(PI));
                        lo + next() * (hi - lo)
                    })
                    .collect();
                let target = crate::kinematics::tcp_pose(&model, &q).unwrap();
                let (mut a, mut b) = ([blank; MAX_BRANCHES], [blank; MAX_BRANCHES]);
                let (na, nb) = if solver.structure == Structure::ThreeParallel {
                    (
                        solver
                            .three_parallel_fast(fast, &target, &mut a, true)
                            .unwrap(),
                        solver.three_parallel(&target, &mut b).unwrap(),
                    )
                } else {
                    (
                        solver.spherical_fast(fast, &target, &mut a, true).unwrap(),
                        solver.spherical(&target, &mut b).unwrap(),
                    )
                };
                let na = na.expect("random targets are not singular").n;
                assert_eq!(na, nb, "{name} {q:?}");
                for (x, y) in a[..na].iter().zip(&b[..nb]) {
                    assert!(same_mod_2pi(&x.q, &y.q), "{name} {q:?}: {x:?} vs {y:?}");
                    assert_eq!(
                        (x.shoulder, x.elbow, x.wrist),
                        (y.shoulder, y.elbow, y.wrist),
                        "{name} {q:?}"
                    );
                }
            }
        }
    }

    /// The rule written out with candidate lists, as `expand_turns` did before.
    fn by_candidates(j: &Joint, v: Real) -> Real {
        let (lo, hi) = turn_range(j, v);
        let c: Vec<Real> = (lo..=hi).map(|k| v + 2.0 * PI * k as Real).collect();
        if c.is_empty() || c.iter().any(|x| (x - v).abs() < 1e-12) {
            v
        } else {
            *c.iter().min_by(|a, b| a.abs().total_cmp(&b.abs())).unwrap()
        }
    }

    #[test]
    fn integer_floor_and_ceil_match_the_library() {
        for x in [
            -3.5, -3.0, -2.9, -0.5, -0.0, 0.0, 1e-300, 0.3, 1.0, 2.5, 7.0, 1e15, -1e15,
        ] {
            assert_eq!(floor_int(x), x.floor() as i64, "{x}");
            assert_eq!(ceil_int(x), x.ceil() as i64, "{x}");
        }
        assert_eq!(floor_int(Real::INFINITY), i64::MAX);
        assert_eq!(ceil_int(Real::NEG_INFINITY), i64::MIN);
    }

    #[test]
    fn branch_value_matches_the_candidate_list_rule() {
        for (min, max) in [
            (-PI, PI),
            (-2.0 * PI, 2.0 * PI),
            (0.5, 1.0),
            (3.5, 9.0),
            (-9.0, -3.5),
        ] {
            let j = Joint {
                name: "j".into(),
                motion: Motion::Revolute(crate::math::Axis::Z),
                offset: 0.0,
                after: Pose::identity(),
                limits: Range { min, max },
                max_velocity: 1.0,
                max_acceleration: 1.0,
                max_jerk: None,
            };
            for i in -400..=400 {
                let v = wrap_angle(i as Real * 0.0123);
                assert_eq!(
                    branch_value(&j, v),
                    by_candidates(&j, v),
                    "{v} in [{min}, {max}]"
                );
            }
        }
    }

    #[test]
    fn all_turns_of_joints_that_turn_many_times_stay_bounded() {
        // The fuzzer's slow robot file: a UR5 whose limits say ±360 in a file of radians,
        // 115 turns a joint; before the cap, --all tried 17⁶ combinations per branch.
        let mut model = shipped("ur5");
        for j in &mut model.joints {
            j.limits = Range {
                min: -360.0,
                max: 360.0,
            };
        }
        let q = [0.3, -1.2, 1.1, -0.8, 0.9, 0.4];
        let target = crate::kinematics::tcp_pose(&model, &q).unwrap();
        let solver = AnalyticIk::new(&model).unwrap();
        let mut out = Vec::new();
        solver
            .solve(&model, &target, Expand::AllTurns, &mut out)
            .unwrap();
        let mut one = Vec::new();
        solver
            .solve(&model, &target, Expand::OnePerBranch, &mut one)
            .unwrap();
        assert_eq!(out.len(), one.len() * MAX_EXPANDED);
        for s in &out {
            let back = crate::kinematics::tcp_pose(&model, &s.joints).unwrap();
            assert!(
                (back.to_homogeneous() - target.to_homogeneous())
                    .abs()
                    .max()
                    < 1e-9
            );
        }
        // Four 2π-equivalent values of each joint per branch (4⁶ = MAX_EXPANDED), the ones
        // nearest zero of those listed: consecutive turns, so they span three turns.
        for b in 0..one.len() {
            for k in 0..6 {
                let mut v: Vec<Real> = out[b * MAX_EXPANDED..(b + 1) * MAX_EXPANDED]
                    .iter()
                    .map(|s| s.joints[k])
                    .collect();
                v.sort_by(|a, b| a.total_cmp(b));
                v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
                assert_eq!(v.len(), 4, "joint {k}: {v:?}");
                assert!(
                    (v[3] - v[0] - 3.0 * 2.0 * PI).abs() < 1e-9,
                    "joint {k}: {v:?}"
                );
            }
        }
    }
}
