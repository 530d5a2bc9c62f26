//! Robots for scripts: `load_robot("ur5")` / `robot()`, their tables, limits, named
//! configurations and forward kinematics. The model is shared and never modified; FK
//! results go to a per-robot [`FkData`] buffer. IK and Jacobians are in `ik.rs`.

use super::{fail, float_array, lift, num_vec, reg, Fallible};
use crate::kinematics::ik::{AnalyticIk, IkError};
use crate::kinematics::{forward_kinematics, FkData};
use crate::math::{Pose, Real};
use crate::model::RobotModel;
use crate::script::sandbox::RobotFiles;
use rhai::{Array, Dynamic, Engine, Map};
use std::cell::{OnceCell, RefCell};
use std::rc::Rc;

/// A loaded robot: the immutable model, a buffer for its FK results and its closed-form IK
/// solver (built on first use).
#[derive(Debug, Clone)]
pub struct Robot {
    pub model: Rc<RobotModel>,
    data: Rc<RefCell<FkData>>,
    ik: Rc<OnceCell<Result<AnalyticIk, IkError>>>,
}

impl Robot {
    pub fn new(model: RobotModel) -> Robot {
        let data = FkData::new(&model);
        Robot {
            model: Rc::new(model),
            data: Rc::new(RefCell::new(data)),
            ik: Rc::new(OnceCell::new()),
        }
    }

    /// The robot's closed-form IK solver, or why it has none (built once, then shared).
    pub(super) fn analytic_ik(&self) -> &Result<AnalyticIk, IkError> {
        self.ik.get_or_init(|| AnalyticIk::new(&self.model))
    }

    /// Joint values from a script array (ints allowed), checked against the joint count.
    pub(super) fn joints(&self, q: &Array) -> Fallible<Vec<Real>> {
        let name = &self.model.name;
        if q.len() != self.model.dof() {
            return Err(fail(format!(
                "{name} has {} joints, got {} joint values",
                self.model.dof(),
                q.len()
            )));
        }
        num_vec(q, &format!("{name}: q"))
    }

    /// Runs FK at `q` and hands the result to `f`.
    fn with_fk<T>(&self, q: &Array, f: impl FnOnce(&FkData) -> T) -> Fallible<T> {
        let q = self.joints(q)?;
        match self.data.try_borrow_mut() {
            Ok(mut data) => {
                lift(forward_kinematics(&self.model, &mut data, &q))?;
                Ok(f(&data))
            }
            Err(_) => {
                let mut data = FkData::new(&self.model);
                lift(forward_kinematics(&self.model, &mut data, &q))?;
                Ok(f(&data))
            }
        }
    }
}

fn load(files: &RobotFiles, path: &std::path::Path) -> Fallible<Robot> {
    Ok(Robot::new(lift(files.load(path))?))
}

pub fn register(engine: &mut Engine, files: Rc<RobotFiles>) {
    let f = files.clone();
    reg!(
        engine,
        "load_robot",
        ["name: &str", "Robot"],
        move |name: &str| -> Fallible<Robot> { load(&f, &f.by_name(name).map_err(fail)?) }
    );
    let f = files;
    reg!(engine, "robot", ["Robot"], move || -> Fallible<Robot> {
        load(&f, &f.given().map_err(fail)?)
    });
    engine
        .register_get("name", |r: &mut Robot| r.model.name.clone())
        .register_get("dof", |r: &mut Robot| r.model.dof() as rhai::INT)
        .register_get("base", |r: &mut Robot| r.model.base)
        .register_get("tool", |r: &mut Robot| r.model.tool)
        .register_fn("joint_names", |r: &mut Robot| -> Array {
            r.model
                .joints
                .iter()
                .map(|j| Dynamic::from(j.name.clone()))
                .collect()
        })
        .register_fn("configs", |r: &mut Robot| -> Array {
            r.model
                .configurations
                .iter()
                .map(|(n, _)| Dynamic::from(n.clone()))
                .collect()
        })
        .register_fn("config", |r: &mut Robot, name: &str| -> Fallible<Array> {
            match r.model.configuration(name) {
                Some(q) => Ok(float_array(q.iter().copied())),
                None => {
                    let names: Vec<&str> = r
                        .model
                        .configurations
                        .iter()
                        .map(|(n, _)| n.as_str())
                        .collect();
                    Err(fail(format!(
                        "{} has no configuration {name:?} (available: {})",
                        r.model.name,
                        if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        }
                    )))
                }
            }
        })
        .register_fn("limits", |r: &mut Robot| -> Array {
            r.model
                .joints
                .iter()
                .map(|j| Dynamic::from_array(float_array([j.limits.min, j.limits.max])))
                .collect()
        })
        .register_fn(
            "within_limits",
            |r: &mut Robot, q: Array| -> Fallible<bool> {
                let q = r.joints(&q)?;
                Ok(r.model.check_limits(&q).is_ok())
            },
        )
        .register_fn("fk", |r: &mut Robot, q: Array| -> Fallible<Pose> {
            r.with_fk(&q, |d| d.world_from_tcp)
        })
        .register_fn("flange", |r: &mut Robot, q: Array| -> Fallible<Pose> {
            r.with_fk(&q, |d| d.world_from_flange)
        })
        .register_fn("frames", |r: &mut Robot, q: Array| -> Fallible<Map> {
            let model = r.model.clone();
            r.with_fk(&q, |d| {
                d.frames(&model)
                    .map(|(name, p)| (name.into(), Dynamic::from(p)))
                    .collect::<Map>()
            })
        });
}
