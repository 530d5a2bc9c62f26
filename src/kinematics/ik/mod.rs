//! Inverse kinematics: every analytic solution, labelled, plus a numeric solver for any chain.
//!
//! The lecture (3.2) names the problems: existence (is the target in the workspace?),
//! multiple solutions (elbow up / down, up to 8 for a 6R arm) and the method (closed form or
//! numeric). Here:
//!
//! * [`Structure::detect`] reads the robot's geometry at q = 0 and picks a closed-form solver:
//!   planar 2R / 3R (the lecture's law of cosines), a 6R arm with a spherical wrist and
//!   parallel shoulder/elbow axes (Denso, Puma, KUKA/ABB style), or a 6R arm with three
//!   parallel axes and intersecting last two axes (the UR family). Anything else is numeric.
//! * Every solution carries a [`Config`] label (shoulder front/back, elbow up/down, wrist
//!   flip/no-flip, the turn of each joint) that maps to KUKA Status/Turn and ABB confdata.
//! * Solutions outside the joint limits are returned flagged, not dropped; with
//!   [`Expand::AllTurns`] every joint value ±2πk inside the limits is its own solution.
//! * An unreachable target is an [`IkError`] that says how far outside the workspace it is.

mod analytic;
mod config;
mod geometry;
mod numeric;

pub use analytic::{ik_analytic, Expand};
pub use analytic::{wrist_point, AnalyticIk};
pub use config::{abb_quadrant, kuka_turn, turn_of, Config, Elbow, Shoulder, Wrist};
pub use geometry::ZeroGeometry;
pub use numeric::{ik_numeric, NumericIk, NumericIkData, NumericIkOptions};

use crate::math::{fmt_fixed, Real};

/// One IK solution.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IkSolution {
    /// Joint values (rad / m).
    pub joints: Vec<Real>,
    pub config: Config,
    /// All joints inside their limits.
    pub within_limits: bool,
}

/// The closed-form structure of a robot, detected from its zero-configuration geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Structure {
    /// Two parallel revolute axes: elbow up / down (the lecture's law of cosines).
    Planar2R,
    /// Three parallel revolute axes with end-effector orientation in the plane.
    Planar3R,
    /// 6R, last three axes intersecting, axes 2 and 3 parallel: up to 8 solutions.
    SphericalWrist,
    /// 6R, axes 2, 3, 4 parallel and axes 5, 6 intersecting (UR family): up to 8 solutions.
    ThreeParallel,
    /// No closed form: numeric IK only.
    General,
}

impl Structure {
    /// The name used in robot files (`[robot] ik = "..."`) and messages.
    pub fn name(&self) -> &'static str {
        match self {
            Structure::Planar2R => "planar_2r",
            Structure::Planar3R => "planar_3r",
            Structure::SphericalWrist => "spherical_wrist",
            Structure::ThreeParallel => "three_parallel",
            Structure::General => "numeric",
        }
    }

    pub fn parse(s: &str) -> Option<Structure> {
        [
            Structure::Planar2R,
            Structure::Planar3R,
            Structure::SphericalWrist,
            Structure::ThreeParallel,
            Structure::General,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }

    /// Detects the structure from the zero-configuration axes.
    pub fn detect(g: &ZeroGeometry) -> Structure {
        use geometry::{intersection, parallel};
        let n = g.h.len();
        if !g.revolute {
            return Structure::General;
        }
        let planar = n >= 2 && g.h.iter().all(|h| parallel(h, &g.h[0]));
        match n {
            2 if planar => return Structure::Planar2R,
            3 if planar => return Structure::Planar3R,
            6 => {}
            _ => return Structure::General,
        }
        let (h, p) = (&g.h, &g.p);
        if parallel(&h[0], &h[1]) {
            return Structure::General;
        }
        let wrist = intersection(&p[3], &h[3], &p[4], &h[4])
            .filter(|w| geometry::distance_to_axis(w, &p[5], &h[5]) < geometry::GEOMETRY_TOL);
        if parallel(&h[1], &h[2])
            && wrist.is_some()
            && !parallel(&h[3], &h[4])
            && !parallel(&h[4], &h[5])
        {
            return Structure::SphericalWrist;
        }
        if parallel(&h[1], &h[2])
            && parallel(&h[1], &h[3])
            && !parallel(&h[3], &h[4])
            && intersection(&p[4], &h[4], &p[5], &h[5]).is_some()
        {
            return Structure::ThreeParallel;
        }
        Structure::General
    }
}

/// How far (m) forward kinematics of a closed-form solution may miss its target's
/// position: 1 µm. No solution that misses by more is returned.
pub const IK_POSITION_TOLERANCE: Real = 1e-6;
/// How far each element of the rotation matrix may miss (≈ rad): 1e-6.
pub const IK_ORIENTATION_TOLERANCE: Real = 1e-6;

/// Why an analytic IK has no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("target is {} mm beyond the reach of {robot} (max {} mm)", fmt_fixed(.distance * 1e3, 1), fmt_fixed(.reach * 1e3, 1))]
    BeyondReach {
        robot: String,
        distance: Real,
        reach: Real,
    },
    #[error("target is {} mm inside the inner boundary of the workspace of {robot} (min {} mm)", fmt_fixed(.distance * 1e3, 1), fmt_fixed(.min * 1e3, 1))]
    InsideInnerBoundary {
        robot: String,
        distance: Real,
        min: Real,
    },
    #[error("target is {} mm off the plane of {robot} (a planar arm cannot leave it)", fmt_fixed(.distance * 1e3, 1))]
    OffPlane { robot: String, distance: Real },
    #[error("target orientation is {:.2}° away from a rotation about the plane normal of {robot} (a planar arm cannot tilt)", .angle.to_degrees())]
    OrientationOffPlane { robot: String, angle: Real },
    #[error("target is {} mm too close to axis 1 of {robot}: the {what} keeps {} mm from it", fmt_fixed(.distance * 1e3, 1), fmt_fixed(.offset * 1e3, 1))]
    InsideShoulderOffset {
        robot: String,
        distance: Real,
        offset: Real,
        what: &'static str,
    },
    #[error("target orientation cannot be reached by the wrist of {robot} (misses by {:.3}°)", .angle.to_degrees())]
    OrientationUnreachable { robot: String, angle: Real },
    #[error("{robot}: {message}")]
    InvalidTarget { robot: String, message: String },
    /// Every candidate of the closed form missed the target (a numerical breakdown): no
    /// wrong answer is returned.
    #[error("{robot}: no closed-form solution reproduces the target (forward kinematics misses it by {} times the tolerance of 1 µm / 1e-6)", crate::math::fmt_real(*.residual))]
    Unverified { robot: String, residual: Real },
    #[error("{robot} has no closed-form IK (structure {structure}); use the numeric solver")]
    NoClosedForm {
        robot: String,
        structure: &'static str,
    },
    #[error("{robot}'s file names ik = \"{named}\", but its geometry is {detected}")]
    StructureMismatch {
        robot: String,
        named: &'static str,
        detected: &'static str,
    },
    #[error("{0}")]
    Kinematics(#[from] crate::kinematics::KinematicsError),
}

/// Weighted squared joint distance `Σ wᵢ (aᵢ − bᵢ)²` (weights default to 1).
pub fn joint_distance(a: &[Real], b: &[Real], weights: Option<&[Real]>) -> Real {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| {
            weights.and_then(|w| w.get(i)).copied().unwrap_or(1.0) * (x - y) * (x - y)
        })
        .sum()
}

/// The solution closest to `reference` (weighted joint distance), preferring solutions
/// inside the joint limits; `None` when `solutions` is empty. Give it solutions expanded
/// with [`Expand::AllTurns`] so that 2π-equivalent joint values compete too.
pub fn closest<'a>(
    solutions: &'a [IkSolution],
    reference: &[Real],
    weights: Option<&[Real]>,
) -> Option<&'a IkSolution> {
    let pick = |within: bool| {
        solutions
            .iter()
            .filter(|s| s.within_limits == within)
            .min_by(|a, b| {
                joint_distance(&a.joints, reference, weights)
                    .total_cmp(&joint_distance(&b.joints, reference, weights))
            })
    };
    pick(true).or_else(|| pick(false))
}

/// The solutions whose label matches every part `wanted` names, inside the limits first.
pub fn matching<'a>(solutions: &'a [IkSolution], wanted: &Config) -> Vec<&'a IkSolution> {
    let mut out: Vec<&IkSolution> = solutions
        .iter()
        .filter(|s| s.config.matches(wanted))
        .collect();
    out.sort_by_key(|s| !s.within_limits);
    out
}
