//! Kinematics as free functions over `(model, data, q)`, in Pinocchio's Model/Data style:
//! the [`RobotModel`](crate::model::RobotModel) is never modified, and a [`FkData`] owns the
//! preallocated results so that the hot path allocates nothing.

mod fk;
pub mod ik;
pub mod jacobian;
pub mod singularity;
pub mod subproblems;
pub mod workspace;

pub use fk::{apply_motion, forward_kinematics, tcp_pose, FkData};
pub use jacobian::{condition_number, jacobian, manipulability, JacobianData, JacobianFrame};

/// Errors of the kinematics layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    #[error("{robot} has {expected} joints, got {got} joint values")]
    WrongJointCount {
        robot: String,
        expected: usize,
        got: usize,
    },
    #[error("joint value {index} is not a finite number ({value})")]
    NotFinite { index: usize, value: f64 },
    /// A stop was requested ([`crate::interrupt`]) during a long computation.
    #[error("interrupted")]
    Interrupted,
}
