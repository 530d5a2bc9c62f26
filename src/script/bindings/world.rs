//! The robot cell for scripts: scene files, adding, moving and removing objects, the
//! clearance, collision mode and minimum clearance, gripping, tool geometry. Poses are world
//! poses in metres (tool shapes: flange frame); the cell belongs to the program's controller
//! (created as for motion commands).

use super::controller::with_controller;
use super::controller::SharedCell;
use super::tasks;
use super::{fail, float_array, lift, num, num_vec, Fallible};
use crate::controller::CollisionMode;
use crate::geometry::{PlacedShape, Shape};
use crate::math::{Pose, Real, Vec3};
use crate::world::{Object, Owner};
use rhai::{Array, Dynamic, Engine, Map};

fn vec3(v: &Vec3) -> Array {
    float_array([v.x, v.y, v.z])
}

fn size_of(v: &Dynamic) -> Fallible<Vec3> {
    if let Some(a) = v.read_lock::<Array>() {
        let s = num_vec(&a, "size")?;
        if s.len() == 3 {
            return Ok(Vec3::new(s[0], s[1], s[2]));
        }
    }
    if let Some(p) = v.read_lock::<Vec3>() {
        return Ok(*p);
    }
    Err(fail("size: expected [x, y, z] in metres"))
}

/// One tool shape from a script map: `#{ shape: "box", size: [x, y, z], pose: p }`,
/// `#{ shape: "sphere", radius }`, `#{ shape: "cylinder" | "capsule", radius, height }`;
/// `pose` (flange frame, default identity) optional; metres.
fn tool_shape(i: usize, v: &Dynamic) -> Fallible<PlacedShape> {
    let what = format!("tool shape {i}");
    let m = v
        .read_lock::<Map>()
        .ok_or_else(|| fail(format!("{what}: expected a map such as #{{ shape: \"box\", size: [0.06, 0.06, 0.1], pose: pose(0.0, 0.0, 0.05) }}, got {}", super::type_label(v))))?;
    let kind = m
        .get("shape")
        .and_then(|s| s.clone().into_string().ok())
        .ok_or_else(|| {
            fail(format!(
                "{what}: needs `shape`: \"box\", \"sphere\", \"cylinder\" or \"capsule\""
            ))
        })?;
    let keys: &[&str] = match kind.as_str() {
        "box" => &["size"],
        "sphere" => &["radius"],
        "cylinder" | "capsule" => &["radius", "height"],
        other => {
            return Err(fail(format!(
                "{what}: unknown shape {other:?}: expected \"box\", \"sphere\", \"cylinder\" or \"capsule\" (meshes only in robot files)"
            )))
        }
    };
    for k in m.keys() {
        if !(k == "shape" || k == "pose" || keys.contains(&k.as_str())) {
            return Err(fail(format!(
                "{what}: key `{k}` does not belong to a {kind} (it takes shape, pose, {})",
                keys.join(", ")
            )));
        }
    }
    let get = |k: &str| {
        m.get(k)
            .ok_or_else(|| fail(format!("{what}: a {kind} needs `{k}` (metres)")))
            .and_then(|v| num(v, &format!("{what}.{k}")))
    };
    let geometry =
        match kind.as_str() {
            "box" => Shape::Box {
                size: size_of(m.get("size").ok_or_else(|| {
                    fail(format!("{what}: a box needs `size: [x, y, z]` (metres)"))
                })?)?,
            },
            "sphere" => Shape::Sphere {
                radius: get("radius")?,
            },
            "cylinder" => Shape::Cylinder {
                radius: get("radius")?,
                height: get("height")?,
            },
            _ => Shape::Capsule {
                radius: get("radius")?,
                height: get("height")?,
            },
        };
    let frame_from_shape = match m.get("pose") {
        None => Pose::identity(),
        Some(p) => p.read_lock::<Pose>().map(|p| *p).ok_or_else(|| {
            fail(format!(
                "{what}: `pose` must be a Pose (in the flange frame)"
            ))
        })?,
    };
    Ok(PlacedShape {
        frame_from_shape,
        shape: geometry,
    })
}

/// A robot shape as a script map: `#{ body, shape, pose, generated }` plus its dimensions.
fn shape_map(name: &str, frame_from_shape: &Pose, shape: &Shape, generated: bool) -> Map {
    let mut m = Map::new();
    m.insert("body".into(), Dynamic::from(name.to_string()));
    m.insert("shape".into(), Dynamic::from(shape.kind().to_string()));
    m.insert("pose".into(), Dynamic::from(*frame_from_shape));
    m.insert("generated".into(), Dynamic::from(generated));
    match shape {
        Shape::Box { size } => {
            m.insert("size".into(), Dynamic::from(vec3(size)));
        }
        Shape::Sphere { radius } => {
            m.insert("radius".into(), Dynamic::from(*radius));
        }
        Shape::Cylinder { radius, height } | Shape::Capsule { radius, height } => {
            m.insert("radius".into(), Dynamic::from(*radius));
            m.insert("height".into(), Dynamic::from(*height));
        }
        Shape::Mesh {
            vertices,
            triangles,
        } => {
            m.insert(
                "vertices".into(),
                Dynamic::from(vertices.len() as rhai::INT),
            );
            m.insert(
                "triangles".into(),
                Dynamic::from(triangles.len() as rhai::INT),
            );
        }
    }
    m
}

/// Runs `f` on the cell with the current robot's name (created on first use), then runs
/// motion it planned (a blend completed) on the clock.
fn with_cell<T>(
    c: &SharedCell,
    f: impl FnOnce(&mut crate::cell::Cell, &str) -> Fallible<T>,
) -> Fallible<T> {
    let r = {
        let mut g = c.try_borrow_mut().map_err(|_| fail("controller busy"))?;
        let name = g.robot_name()?;
        f(&mut g.cell, &name)
    };
    tasks::settle(c, None)?;
    r
}

/// How far (m) from the TCP an object's surface may be for `attach` to take it.
pub const ATTACH_REACH: Real = 0.1;

pub fn register(engine: &mut Engine, cell: SharedCell) {
    let c = cell.clone();
    engine.register_fn("set_tool", move |p: Pose, shapes: Array| -> Fallible<()> {
        let shapes = shapes
            .iter()
            .enumerate()
            .map(|(i, v)| tool_shape(i, v))
            .collect::<Fallible<Vec<_>>>()?;
        with_controller!(c, |ctl| {
            lift(ctl.set_tool_shapes(&shapes))?;
            lift(ctl.set_tool(p))
        })?;
        if let Ok(mut g) = c.try_borrow_mut() {
            g.log_robot_geometry();
        }
        Ok(())
    });
    let c = cell.clone();
    engine.register_fn("robot_shapes", move || -> Fallible<Array> {
        with_controller!(c, |ctl| Ok(ctl
            .checker()
            .shapes()
            .iter()
            .map(|s| Dynamic::from_map(shape_map(
                &s.name,
                &s.frame_from_shape,
                &s.shape,
                s.generated
            )))
            .collect()))
    });
    let c = cell.clone();
    engine.register_fn("tool_shapes", move || -> Fallible<Array> {
        with_controller!(c, |ctl| Ok(ctl
            .checker()
            .shapes()
            .iter()
            .filter(|s| s.owner == Owner::Tool)
            .map(|s| Dynamic::from_map(shape_map(
                &s.name,
                &s.frame_from_shape,
                &s.shape,
                s.generated
            )))
            .collect()))
    });
    let c = cell.clone();
    engine.register_fn("load_scene", move |file: &str| -> Fallible<rhai::INT> {
        let path = c
            .try_borrow()
            .map_err(|_| fail("controller busy"))?
            .program_path(file, "toml", "scene file", crate::files::Access::Read)?;
        let world = lift(crate::world::load_scene(&path))?;
        let n = world.len();
        with_cell(&c, |cell, _| {
            for o in world.objects() {
                lift(cell.add_object(o.clone()))?;
            }
            Ok(())
        })?;
        Ok(n as rhai::INT)
    });
    let add = |cell: &SharedCell,
               name: &'static str,
               engine: &mut Engine,
               make: fn(&Dynamic, Option<&Dynamic>) -> Fallible<Shape>| {
        let c = cell.clone();
        engine.register_fn(
            name,
            move |obj: &str, pose: Pose, a: Dynamic| -> Fallible<()> {
                let shape = make(&a, None)?;
                with_cell(&c, |cell, _| {
                    lift(cell.add_object(Object {
                        name: obj.to_string(),
                        shape,
                        frame: "world".into(),
                        world_from_object: pose,
                    }))
                })
            },
        );
        let c = cell.clone();
        engine.register_fn(
            name,
            move |obj: &str, pose: Pose, a: Dynamic, b: Dynamic| -> Fallible<()> {
                let shape = make(&a, Some(&b))?;
                with_cell(&c, |cell, _| {
                    lift(cell.add_object(Object {
                        name: obj.to_string(),
                        shape,
                        frame: "world".into(),
                        world_from_object: pose,
                    }))
                })
            },
        );
    };
    add(&cell, "add_box", engine, |a, _| {
        Ok(Shape::Box { size: size_of(a)? })
    });
    add(&cell, "add_sphere", engine, |a, _| {
        Ok(Shape::Sphere {
            radius: num(a, "radius")?,
        })
    });
    add(&cell, "add_cylinder", engine, |a, b| {
        let b = b.ok_or_else(|| fail("add_cylinder(name, pose, radius, height)"))?;
        Ok(Shape::Cylinder {
            radius: num(a, "radius")?,
            height: num(b, "height")?,
        })
    });
    add(&cell, "add_capsule", engine, |a, b| {
        let b = b.ok_or_else(|| fail("add_capsule(name, pose, radius, height)"))?;
        Ok(Shape::Capsule {
            radius: num(a, "radius")?,
            height: num(b, "height")?,
        })
    });
    let c = cell.clone();
    engine.register_fn(
        "move_object",
        move |obj: &str, pose: Pose| -> Fallible<()> {
            with_cell(&c, |cell, _| lift(cell.move_object(obj, pose)))
        },
    );
    let c = cell.clone();
    engine.register_fn("remove_object", move |obj: &str| -> Fallible<()> {
        with_cell(&c, |cell, _| lift(cell.remove_object(obj)))
    });
    let c = cell.clone();
    engine.register_fn("objects", move || -> Fallible<Array> {
        with_cell(&c, |cell, _| {
            let mut names = cell.world().map(|w| w.names()).unwrap_or_default();
            names.extend(cell.carried().names());
            Ok(names.into_iter().map(Dynamic::from).collect())
        })
    });
    let c = cell.clone();
    engine.register_fn("object_pose", move |obj: &str| -> Fallible<Pose> {
        with_cell(&c, |cell, _| lift(cell.object_pose(obj)))
    });
    let c = cell.clone();
    engine.register_fn("clearance", move || -> Fallible<Dynamic> {
        with_controller!(c, |ctl| {
            let Some(cl) = lift(ctl.clearance())? else {
                return Ok(Dynamic::UNIT);
            };
            let mut m = Map::new();
            m.insert("distance".into(), Dynamic::from(cl.distance));
            m.insert("a".into(), Dynamic::from(cl.a.to_string()));
            m.insert("b".into(), Dynamic::from(cl.b.to_string()));
            m.insert(
                "bodies".into(),
                Dynamic::from(vec![
                    Dynamic::from(cl.a.name().to_string()),
                    Dynamic::from(cl.b.name().to_string()),
                ]),
            );
            m.insert("point_a".into(), Dynamic::from(vec3(&cl.point_a)));
            m.insert("point_b".into(), Dynamic::from(vec3(&cl.point_b)));
            Ok(Dynamic::from_map(m))
        })
    });
    let c = cell.clone();
    engine.register_fn("collision_mode", move |mode: &str| -> Fallible<()> {
        let m = match mode {
            "stop" => CollisionMode::Stop,
            "warn" => CollisionMode::Warn,
            "off" => CollisionMode::Off,
            other => {
                return Err(fail(format!(
                    "unknown collision mode {other:?}: expected \"stop\", \"warn\" or \"off\""
                )))
            }
        };
        with_controller!(c, |ctl| {
            ctl.set_collision_mode(m);
            Ok(())
        })
    });
    let c = cell.clone();
    engine.register_fn("collision_warnings", move || -> Fallible<Array> {
        with_controller!(c, |ctl| Ok(ctl
            .take_warnings()
            .into_iter()
            .map(|e| Dynamic::from(e.to_string()))
            .collect()))
    });
    let c = cell.clone();
    engine.register_fn("min_clearance", move |m: Dynamic| -> Fallible<()> {
        let m: Real = num(&m, "min_clearance")?;
        with_controller!(c, |ctl| lift(ctl.set_min_clearance(m)))
    });
    let c = cell.clone();
    engine.register_fn("attach", move |obj: &str| -> Fallible<()> {
        with_controller!(c, |ctl| lift(ctl.flush()))?;
        with_cell(&c, |cell, robot| {
            // The object must be within reach of the tool: its surface at most
            // ATTACH_REACH from the TCP.
            let r = lift(cell.robot_mut(robot))?;
            let tcp = r.controller.shown_tcp();
            let p = tcp.translation.vector;
            let d = cell
                .carried()
                .distance_to_object(obj, &p)
                .or_else(|| cell.world().and_then(|w| w.distance_to_object(obj, &p)));
            match d {
                Some(d) if d > ATTACH_REACH => {
                    let at = lift(cell.object_pose(obj))?.translation.vector;
                    Err(fail(format!(
                        "attach({obj:?}): {obj} is {:.1} mm from the TCP (its centre at ({:.1}, {:.1}, {:.1}) mm, the TCP at ({:.1}, {:.1}, {:.1}) mm), farther than {:.0} mm: move the tool to it first",
                        d * 1e3,
                        at.x * 1e3,
                        at.y * 1e3,
                        at.z * 1e3,
                        p.x * 1e3,
                        p.y * 1e3,
                        p.z * 1e3,
                        ATTACH_REACH * 1e3
                    )))
                }
                _ => lift(cell.grip(robot, obj)),
            }
        })
    });
    let c = cell;
    engine.register_fn("detach", move || -> Fallible<Dynamic> {
        with_controller!(c, |ctl| lift(ctl.flush()))?;
        with_cell(&c, |cell, robot| {
            Ok(match lift(cell.release(robot))? {
                Some(n) => Dynamic::from(n),
                None => Dynamic::UNIT,
            })
        })
    });
}
