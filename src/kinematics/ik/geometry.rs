//! The robot's zero-configuration screw geometry and the detection of solvable structures.
//!
//! At q = 0 every revolute joint i is a unit axis `h[i]` through a point `p[i]` in the base
//! frame; FK is then `T(q) = e^{[S1]q1} ⋯ e^{[Sn]qn} M` (product of exponentials) with `M` the
//! TCP at zero. The analytic solvers work on this form, so they apply to any robot of the
//! right structure however its file is written (joint table, DH or modified DH).

use crate::kinematics::{forward_kinematics, FkData};
use crate::math::{Pose, Real, Vec3};
use crate::model::RobotModel;

/// Tolerance for "parallel" / "intersecting" when detecting structure (metres / sine).
pub const GEOMETRY_TOL: Real = 1e-9;

/// Joint axes and points at q = 0.
#[derive(Debug, Clone)]
pub struct ZeroGeometry {
    pub h: Vec<Vec3>,
    pub p: Vec<Vec3>,
    /// TCP at q = 0.
    pub m: Pose,
    pub revolute: bool,
}

impl ZeroGeometry {
    pub fn of(model: &RobotModel) -> ZeroGeometry {
        let mut data = FkData::new(model);
        let q = vec![0.0; model.dof()];
        // q = 0 has the right length and is finite: FK cannot fail.
        let _ = forward_kinematics(model, &mut data, &q);
        let h = model
            .joints
            .iter()
            .zip(&data.world_from_link)
            .map(|(j, f)| j.motion.direction_in(&f.rotation))
            .collect();
        let p = data
            .world_from_link
            .iter()
            .map(|f| f.translation.vector)
            .collect();
        ZeroGeometry {
            h,
            p,
            m: data.world_from_tcp,
            revolute: model.joints.iter().all(|j| j.motion.is_revolute()),
        }
    }
}

/// Whether two unit axes are parallel (or anti-parallel).
pub fn parallel(a: &Vec3, b: &Vec3) -> bool {
    a.cross(b).norm() < GEOMETRY_TOL
}

/// The common point of two lines `p + t·h` if they intersect (not parallel).
pub fn intersection(pa: &Vec3, ha: &Vec3, pb: &Vec3, hb: &Vec3) -> Option<Vec3> {
    let n = ha.cross(hb);
    let n2 = n.norm_squared();
    if n2 < GEOMETRY_TOL * GEOMETRY_TOL {
        return None;
    }
    let d = pb - pa;
    if (d.dot(&n)).abs() / n2.sqrt() > GEOMETRY_TOL {
        return None; // skew lines
    }
    let t = d.cross(hb).dot(&n) / n2;
    Some(pa + ha * t)
}

/// Distance of point `x` from the line through `p` along unit `h`.
pub fn distance_to_axis(x: &Vec3, p: &Vec3, h: &Vec3) -> Real {
    let d = x - p;
    (d - h * h.dot(&d)).norm()
}
