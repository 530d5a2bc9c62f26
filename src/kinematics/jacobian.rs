//! The geometric Jacobian, manipulability and condition number (lecture 2.1: "the jacobian
//! specifies a mapping from velocities in joint space to velocities in cartesian space").
//!
//! Rows are `[vx, vy, vz, wx, wy, wz]`: the linear velocity of the TCP origin, then the
//! angular velocity. Column i is `[z_i × (p − o_i); z_i]` for a revolute joint with axis
//! `z_i` through `o_i`, and `[z_i; 0]` for a prismatic joint.

use super::{forward_kinematics, FkData, KinematicsError};
use crate::math::{Mat6xN, Real, Vec3};
use crate::model::RobotModel;

/// Preallocated buffers for Jacobians: the frames and the 6×n matrix.
#[derive(Debug, Clone)]
pub struct JacobianData {
    pub fk: FkData,
    /// The last Jacobian computed.
    pub j: Mat6xN,
}

impl JacobianData {
    pub fn new(model: &RobotModel) -> JacobianData {
        JacobianData {
            fk: FkData::new(model),
            j: Mat6xN::zeros(model.dof()),
        }
    }
}

/// The frame a Jacobian is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// The robot's base coordinates (the frame FK poses are given in).
    Base,
    /// The TCP frame: both halves rotated by `Rᵀ` of the TCP.
    Tool,
}

/// Computes the 6×n geometric Jacobian of the TCP into `data.j` (and the frames into
/// `data.fk`). Allocates nothing.
pub fn jacobian(
    model: &RobotModel,
    data: &mut JacobianData,
    q: &[Real],
    frame: JacobianFrame,
) -> Result<(), KinematicsError> {
    forward_kinematics(model, &mut data.fk, q)?;
    jacobian_from_frames(model, &data.fk, &mut data.j);
    if frame == JacobianFrame::Tool {
        let rt = data.fk.world_from_tcp.rotation.transpose();
        for mut col in data.j.column_iter_mut() {
            let v = rt * Vec3::new(col[0], col[1], col[2]);
            let w = rt * Vec3::new(col[3], col[4], col[5]);
            col.copy_from_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
        }
    }
    Ok(())
}

/// The base-frame Jacobian from frames already computed by `forward_kinematics`.
pub fn jacobian_from_frames(model: &RobotModel, fk: &FkData, j: &mut Mat6xN) {
    if j.ncols() != model.dof() {
        *j = Mat6xN::zeros(model.dof());
    }
    let p = fk.world_from_tcp.translation.vector;
    // Column i is entries 6i..6i+6 of the column-major storage: written in place.
    let cols = j.as_mut_slice().chunks_exact_mut(6);
    for ((joint, link), col) in model.joints.iter().zip(&fk.world_from_link).zip(cols) {
        // The signed axis: a negative motion (`-Rz`) turns the other way.
        let z = joint.motion.direction_in(&link.rotation);
        if joint.motion.is_revolute() {
            let v = z.cross(&(p - link.translation.vector));
            col.copy_from_slice(&[v.x, v.y, v.z, z.x, z.y, z.z]);
        } else {
            col.copy_from_slice(&[z.x, z.y, z.z, 0.0, 0.0, 0.0]);
        }
    }
}

/// Yoshikawa's manipulability `sqrt(det(J Jᵀ))` (for n < 6 `sqrt(det(Jᵀ J))`), 0 at a
/// singularity.
pub fn manipulability(j: &Mat6xN) -> Real {
    let sv = j.clone().svd(false, false).singular_values;
    sv.iter().product::<Real>().max(0.0)
}

/// Singular values of `J`, largest first.
pub fn singular_values(j: &Mat6xN) -> Vec<Real> {
    let mut sv: Vec<Real> = j
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    sv
}

/// Condition number σ_max / σ_min over the min(6, n) singular values (∞ at a singularity).
pub fn condition_number(j: &Mat6xN) -> Real {
    let sv = singular_values(j);
    match (sv.first(), sv.last()) {
        (Some(&hi), Some(&lo)) if lo > 0.0 => hi / lo,
        _ => Real::INFINITY,
    }
}
