//! Singularity detection by kind, and workspace descriptions (lecture 3.2.1: reachable and
//! dexterous workspace; 2.1: "at certain points, called singularities, this mapping is not
//! invertible").
//!
//! Kinds are identified geometrically where the structure allows it:
//! * **wrist** — axes 4 and 6 are parallel (q5 = 0 on most arms);
//! * **elbow** — the arm is stretched or folded: shoulder, elbow and wrist point are
//!   collinear in the arm's plane (this is also the boundary of the reachable workspace);
//! * **shoulder** — the wrist point lies on axis 1 (on the cylinder of the shoulder offset
//!   when there is one), so q1 is undetermined;
//! * **boundary** — planar arms stretched (outer) or folded (inner boundary);
//! * otherwise the Jacobian's smallest singular value says *that* it is singular.

use super::ik::{Structure, ZeroGeometry};
use super::jacobian::{jacobian_from_frames, singular_values};
use super::{forward_kinematics, FkData, KinematicsError};
use crate::math::{Mat6xN, Real, Vec3};
use crate::model::RobotModel;

/// What kind of singularity a configuration is at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SingularityKind {
    Wrist,
    Elbow,
    Shoulder,
    /// Planar arm at the outer or inner boundary of its reachable workspace.
    Boundary,
    /// The Jacobian loses rank but the kind is not identified.
    Unidentified,
}

impl SingularityKind {
    pub fn name(&self) -> &'static str {
        match self {
            SingularityKind::Wrist => "wrist",
            SingularityKind::Elbow => "elbow",
            SingularityKind::Shoulder => "shoulder",
            SingularityKind::Boundary => "workspace boundary",
            SingularityKind::Unidentified => "unidentified",
        }
    }
}

/// One detected singularity: its kind and the measure that fell below the tolerance
/// (sine of an angle or a distance in metres), with a sentence for people.
#[derive(Debug, Clone, PartialEq)]
pub struct Singularity {
    pub kind: SingularityKind,
    pub measure: Real,
    pub description: String,
}

/// The configuration a teach session starts in, and its name: the robot file's `home` when
/// it is not singular (within `tol`), else the first named configuration in file order that
/// is not, else the default configuration ([`RobotModel::default_configuration`]) with every
/// joint moved by 20° (then 40°, 60°; 20 mm for prismatic joints), clamped to the limits,
/// until it is not singular (name `None`). Returns the default configuration itself when no
/// candidate is regular.
///
/// On a pendant the robot is where it was left; a simulator must pick a start, and a start
/// in a singularity makes the first Cartesian jog fail (the UR5's `home`, arm upright with
/// q5 = 0, is in a wrist and an elbow singularity).
pub fn regular_start(model: &RobotModel, tol: Real) -> (Option<String>, Vec<Real>) {
    let regular = |q: &[Real]| singularities(model, q, tol).is_ok_and(|s| s.is_empty());
    let named = model
        .configuration("home")
        .map(|q| ("home", q))
        .into_iter()
        .chain(
            model
                .configurations
                .iter()
                .map(|(n, q)| (n.as_str(), q.as_slice())),
        );
    for (name, q) in named {
        if regular(q) {
            return (Some(name.to_string()), q.to_vec());
        }
    }
    let base = model.default_configuration();
    for k in 1..=3 {
        let q: Vec<Real> = model
            .joints
            .iter()
            .zip(&base)
            .map(|(j, v)| {
                let step = if j.motion.is_revolute() {
                    (20.0 * k as Real).to_radians()
                } else {
                    0.02 * k as Real
                };
                (v + step).clamp(j.limits.min, j.limits.max)
            })
            .collect();
        if regular(&q) {
            return (None, q);
        }
    }
    let name = model
        .configurations
        .iter()
        .find(|(_, q)| *q == base)
        .map(|(n, _)| n.clone());
    (name, base)
}

/// Singularities of `model` at `q`; empty when regular. `tol` bounds the measures (sine of
/// the angle between axes, distance in metres, relative smallest singular value).
pub fn singularities(
    model: &RobotModel,
    q: &[Real],
    tol: Real,
) -> Result<Vec<Singularity>, KinematicsError> {
    let mut fk = FkData::new(model);
    forward_kinematics(model, &mut fk, q)?;
    let g = ZeroGeometry::of(model);
    let structure = Structure::detect(&g);
    let axis = |i: usize| -> Vec3 {
        fk.world_from_link[i]
            .rotation
            .matrix()
            .column(model.joints[i].motion.axis().index())
            .into()
    };
    let point = |i: usize| fk.world_from_link[i].translation.vector;
    let mut out = Vec::new();
    // In-plane collinearity of a → b → c about the plane normal n: |(b−a) × (c−a)|·n / |c−a|.
    let bend = |a: Vec3, b: Vec3, c: Vec3, n: Vec3| -> Real {
        let (u, e) = (c - a, b - a);
        let (u, e) = (u - n * n.dot(&u), e - n * n.dot(&e));
        u.cross(&e).norm() / u.norm().max(1e-12)
    };
    match structure {
        Structure::Planar2R | Structure::Planar3R => {
            let n = axis(0);
            let end = if structure == Structure::Planar2R {
                fk.world_from_tcp.translation.vector
            } else {
                point(2)
            };
            let d = bend(point(0), point(1), end, n);
            if d < tol {
                let stretched = (end - point(0)).norm() > (point(1) - point(0)).norm();
                out.push(Singularity {
                    kind: SingularityKind::Boundary,
                    measure: d,
                    description: format!(
                        "arm {} at the {} boundary of the workspace (elbow {:.3e} m from the shoulder–wrist line)",
                        if stretched { "stretched" } else { "folded" },
                        if stretched { "outer" } else { "inner" },
                        d
                    ),
                });
            }
        }
        Structure::SphericalWrist | Structure::ThreeParallel => {
            let wrist_axis_sin = axis(3).cross(&axis(5)).norm();
            if wrist_axis_sin < tol {
                out.push(Singularity {
                    kind: SingularityKind::Wrist,
                    measure: wrist_axis_sin,
                    description: format!(
                        "wrist singularity: axes 4 and 6 are parallel (sin = {wrist_axis_sin:.3e})"
                    ),
                });
            }
            let n = axis(1);
            // The wrist point: intersection of axes 4/5 (spherical) or axes 5/6 (UR), moved
            // with the arm: its zero position carried by the link frame.
            let (link, w0) = if structure == Structure::SphericalWrist {
                (3, super::ik::wrist_point(&g, structure))
            } else {
                (4, super::ik::wrist_point(&g, structure))
            };
            let zero_link = zero_link_pose(model, link);
            let w = fk.world_from_link[link] * (zero_link.inverse() * nalgebra::Point3::from(w0));
            let w = w.coords;
            let elbow_end = if structure == Structure::SphericalWrist {
                w
            } else {
                point(3)
            };
            let d = bend(point(1), point(2), elbow_end, n);
            if d < tol {
                out.push(Singularity {
                    kind: SingularityKind::Elbow,
                    measure: d,
                    description: format!("elbow singularity: arm stretched or folded (elbow {d:.3e} m from the shoulder–wrist line)"),
                });
            }
            let h1 = axis(0);
            let rel = w - point(0);
            let radial = (rel - h1 * h1.dot(&rel)).norm();
            let offset = g.h[1].dot(&(w0 - g.p[0])).abs();
            let m = (radial - offset).abs();
            if m < tol {
                out.push(Singularity {
                    kind: SingularityKind::Shoulder,
                    measure: m,
                    description: format!(
                        "shoulder singularity: the wrist point is {radial:.4} m from axis 1 (shoulder offset {offset:.4} m), so axis 1 is undetermined"
                    ),
                });
            }
        }
        Structure::General => {}
    }
    if out.is_empty() {
        let mut j = Mat6xN::zeros(model.dof());
        jacobian_from_frames(model, &fk, &mut j);
        let sv = singular_values(&j);
        let (hi, lo) = (
            sv.first().copied().unwrap_or(0.0),
            sv.last().copied().unwrap_or(0.0),
        );
        if hi > 0.0 && lo / hi < tol && structure == Structure::General {
            out.push(Singularity {
                kind: SingularityKind::Unidentified,
                measure: lo / hi,
                description: format!("the Jacobian loses rank (σ_min / σ_max = {:.3e})", lo / hi),
            });
        }
    }
    Ok(out)
}

fn zero_link_pose(model: &RobotModel, link: usize) -> crate::math::Pose {
    let mut fk = FkData::new(model);
    let _ = forward_kinematics(model, &mut fk, &vec![0.0; model.dof()]);
    fk.world_from_link[link]
}
