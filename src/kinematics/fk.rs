//! Forward kinematics: the TCP pose and every intermediate frame of a joint-table chain.

use super::KinematicsError;
use crate::math::{Axis, Pose, Real};
use crate::model::{Motion, RobotModel};

/// Preallocated results of [`forward_kinematics`].
#[derive(Debug, Clone)]
pub struct FkData {
    /// `world_from_link[i]`: frame of link i, i.e. K_i after joint i's motion. Its origin lies
    /// on joint i's axis and the axis is the frame's local axis named by the joint's motion.
    pub world_from_link: Vec<Pose>,
    /// The flange: K_{n+1}, after the last row's constant transform.
    pub world_from_flange: Pose,
    /// The TCP: flange · tool.
    pub world_from_tcp: Pose,
}

impl FkData {
    /// Buffers sized for `model`.
    pub fn new(model: &RobotModel) -> FkData {
        FkData {
            world_from_link: vec![Pose::identity(); model.dof()],
            world_from_flange: Pose::identity(),
            world_from_tcp: Pose::identity(),
        }
    }

    /// All frames as (name, pose): `base`, one per joint (named after the joint), `flange`, `tcp`.
    pub fn frames<'a>(
        &'a self,
        model: &'a RobotModel,
    ) -> impl Iterator<Item = (&'a str, Pose)> + 'a {
        std::iter::once(("base", model.base))
            .chain(
                model
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .zip(self.world_from_link.iter().copied()),
            )
            .chain([
                ("flange", self.world_from_flange),
                ("tcp", self.world_from_tcp),
            ])
    }
}

fn check(model: &RobotModel, q: &[Real]) -> Result<(), KinematicsError> {
    if q.len() != model.dof() {
        return Err(KinematicsError::WrongJointCount {
            robot: model.name.clone(),
            expected: model.dof(),
            got: q.len(),
        });
    }
    Ok(())
}

/// Post-multiplies `pose` by the joint motion `J(v)` in place (cheaper than a full product:
/// a rotation touches two columns, a translation one column). A negative axis (`-Rz`) is
/// the positive motion by `−v`.
#[inline(always)]
pub fn apply_motion(pose: &mut Pose, motion: Motion, v: Real) {
    let v = motion.sign() * v;
    match motion.positive() {
        Motion::Revolute(axis) | Motion::RevoluteNeg(axis) => {
            let (s, c) = v.sin_cos();
            // R · R_axis(v) mixes the two columns orthogonal to the axis.
            let (i, j) = match axis {
                Axis::X => (1, 2),
                Axis::Y => (2, 0),
                Axis::Z => (0, 1),
            };
            let m = unsafe_free_matrix(pose);
            for r in 0..3 {
                let (a, b) = (m[(r, i)], m[(r, j)]);
                m[(r, i)] = c * a + s * b;
                m[(r, j)] = c * b - s * a;
            }
        }
        Motion::Prismatic(axis) | Motion::PrismaticNeg(axis) => {
            let col = pose.rotation.matrix().column(axis.index()) * v;
            pose.translation.vector += col;
        }
    }
}

#[inline(always)]
fn unsafe_free_matrix(pose: &mut Pose) -> &mut nalgebra::Matrix3<Real> {
    // A rotation stays a rotation: the caller only applies a rotation to it.
    pose.rotation.matrix_mut_unchecked()
}

/// The TCP pose in the world for joint values `q` (rad / m). Allocates nothing.
pub fn tcp_pose(model: &RobotModel, q: &[Real]) -> Result<Pose, KinematicsError> {
    check(model, q)?;
    let mut pose = model.base;
    for (joint, &v) in model.joints.iter().zip(q) {
        apply_motion(&mut pose, joint.motion, v + joint.offset);
        pose *= joint.after;
    }
    Ok(pose * model.tool)
}

/// Computes every frame of the chain into `data`. Allocates nothing.
pub fn forward_kinematics(
    model: &RobotModel,
    data: &mut FkData,
    q: &[Real],
) -> Result<(), KinematicsError> {
    check(model, q)?;
    if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(KinematicsError::NotFinite {
            index: i + 1,
            value: *v,
        });
    }
    data.world_from_link.resize(model.dof(), Pose::identity());
    let mut pose = model.base;
    for ((joint, &v), slot) in model
        .joints
        .iter()
        .zip(q)
        .zip(data.world_from_link.iter_mut())
    {
        apply_motion(&mut pose, joint.motion, v + joint.offset);
        *slot = pose;
        pose *= joint.after;
    }
    data.world_from_flange = pose;
    data.world_from_tcp = pose * model.tool;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rot_x, rot_y, rot_z, Vec3};

    #[test]
    fn in_place_motion_equals_the_full_product() {
        let base = crate::math::pose_from_parts(rot_x(0.3) * rot_y(-0.8), Vec3::new(1.0, 2.0, 3.0));
        for axis in [Axis::X, Axis::Y, Axis::Z] {
            for m in [
                Motion::Revolute(axis),
                Motion::Prismatic(axis),
                Motion::RevoluteNeg(axis),
                Motion::PrismaticNeg(axis),
            ] {
                let mut p = base;
                apply_motion(&mut p, m, 0.7);
                let full = base * m.transform(0.7);
                assert!(
                    (p.to_homogeneous() - full.to_homogeneous()).abs().max() < 1e-15,
                    "{m:?}"
                );
            }
        }
        let _ = rot_z(0.0);
    }
}
