//! The robot cell: collision and distance results against hand-computed geometry, thin
//! obstacles between cycles, self-collision, grasped objects, scene-file errors.

use crate::util::robot;
use robosim::controller::{CollisionMode, Controller, ControllerError, MoveOptions, Target};
use robosim::geometry::Shape;
use robosim::math::{pose_from_parts, rot_z, translation, Pose, Real, Vec3};
use robosim::model::{parse_robot, RobotModel};
use robosim::world::{parse_scene, Body, Checker, Object, World};

/// One revolute joint (Rz) and a 1 m link along x: at q = 0 its capsule runs from the origin
/// to (1, 0, 0) with the given radius (mm).
fn one_link(radius_mm: Real) -> RobotModel {
    parse_robot(
        &format!(
            "[robot]\nname = \"one\"\nunits = {{ length = \"mm\", angle = \"deg\" }}\n\
             [[joint]]\nname = \"arm\"\nmotion = \"Rz\"\ntr = [1000, 0, 0]\nr = [0, 0, 0]\n\
             limits = [-180, 180]\nmax_velocity = 180\nmax_acceleration = 1800\n\
             [configurations]\nzero = [0]\n[collision]\nlink_radius = [{radius_mm}]\n"
        ),
        "one.toml",
    )
    .unwrap()
}

fn object(name: &str, shape: Shape, pose: Pose) -> Object {
    Object {
        name: name.into(),
        shape,
        frame: "world".into(),
        world_from_object: pose,
    }
}

#[test]
fn sphere_capsule_distance_matches_hand_geometry() {
    // Capsule axis: segment (0,0,0)–(1,0,0), radius 0.1. A sphere of radius 0.2 at
    // (0.5, 0, 0.5) is 0.5 from the axis: distance 0.5 − 0.1 − 0.2 = 0.2, witness points
    // (0.5, 0, 0.1) and (0.5, 0, 0.3).
    let m = one_link(100.0);
    let mut w = World::new();
    w.add(object(
        "ball",
        Shape::Sphere { radius: 0.2 },
        translation(0.5, 0.0, 0.5),
    ))
    .unwrap();
    let mut c = Checker::new(&m);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.2).abs() < 1e-9, "{cl:?}");
    assert_eq!(cl.a, Body::Link("arm".into()));
    assert_eq!(cl.b, Body::Object("ball".into()));
    assert!((cl.point_a - Vec3::new(0.5, 0.0, 0.1)).norm() < 1e-9);
    assert!((cl.point_b - Vec3::new(0.5, 0.0, 0.3)).norm() < 1e-9);
    // Beyond the end cap: a sphere (r 0.1) at (1.3, 0.4, 0) is |(0.3, 0.4)| = 0.5 from the
    // segment's end: distance 0.5 − 0.1 − 0.1 = 0.3.
    w.move_object("ball", translation(1.3, 0.4, 0.0)).unwrap();
    w.remove("ball").unwrap();
    w.add(object(
        "ball",
        Shape::Sphere { radius: 0.1 },
        translation(1.3, 0.4, 0.0),
    ))
    .unwrap();
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.3).abs() < 1e-9, "{cl:?}");
    // Rotating the link by 90° puts its axis along y: the sphere at (1.3, 0.4) is then
    // 1.3 from the segment (0,0)–(0,1) at its point (0, 0.4): distance 1.3 − 0.2 = 1.1.
    let cl = c
        .clearance(&m, &mut w, &[std::f64::consts::FRAC_PI_2], &m.tool)
        .unwrap()
        .unwrap();
    assert!((cl.distance - 1.1).abs() < 1e-9, "{cl:?}");
}

#[test]
fn box_capsule_distance_and_collision_match_hand_geometry() {
    // A 0.2 m cube centred at (0.5, 0, 0.6): its bottom face is at z = 0.5, above the
    // capsule's top at z = 0.1: distance 0.4. Lowered to z = 0.15 (bottom face at 0.05)
    // it penetrates by 0.05.
    let m = one_link(100.0);
    let mut w = World::new();
    let cube = Shape::Box {
        size: Vec3::new(0.2, 0.2, 0.2),
    };
    w.add(object("cube", cube, translation(0.5, 0.0, 0.6)))
        .unwrap();
    let mut c = Checker::new(&m);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.4).abs() < 1e-9, "{cl:?}");
    assert!(c.check(&m, &mut w, &[0.0], &m.tool, 0.0).unwrap().is_none());
    // A minimum clearance of 0.5 m turns the 0.4 m gap into a violation.
    let v = c.check(&m, &mut w, &[0.0], &m.tool, 0.5).unwrap().unwrap();
    assert!((v.distance - 0.4).abs() < 1e-9, "{v:?}");
    w.move_object("cube", translation(0.5, 0.0, 0.15)).unwrap();
    let hit = c.check(&m, &mut w, &[0.0], &m.tool, 0.0).unwrap().unwrap();
    assert!((hit.distance + 0.05).abs() < 1e-9, "{hit:?}");
    assert!(c.any_contact_brute_force(&w, 0.0));
}

#[test]
fn a_thin_plate_between_two_cycles_is_caught() {
    // Link radius 2 mm, swinging 90° at 180°/s: the tip moves up to 12.6 mm per 4 ms cycle,
    // more than the plate (2 mm) plus the link's diameter (4 mm). Put the plate in the
    // middle of the widest gap between two cycles, where no cycle touches it.
    let m = one_link(2.0);
    let mut free = Controller::new(m.clone());
    free.set_recording(true);
    let goal = Target::Joints(vec![std::f64::consts::FRAC_PI_2]);
    free.move_ptp(&goal, &MoveOptions::default()).unwrap();
    let qs: Vec<Real> = free.recorded().iter().map(|s| s.q[0]).collect();
    let (k, _) = qs
        .windows(2)
        .enumerate()
        .map(|(k, w)| (k, w[1] - w[0]))
        .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
    let mid = (qs[k] + qs[k + 1]) / 2.0;
    // The plate: 2 mm thick across the swing, at radius 0.85 m, rotated to the angle `mid`.
    let plate = object(
        "plate",
        Shape::Box {
            size: Vec3::new(0.2, 0.002, 0.2),
        },
        pose_from_parts(
            rot_z(mid),
            Vec3::new(0.85 * mid.cos(), 0.85 * mid.sin(), 0.0),
        ),
    );
    let mut w = World::new();
    w.add(plate).unwrap();
    let mut checker = Checker::new(&m);
    for q in &qs {
        assert!(
            checker
                .check(&m, &mut w, &[*q], &m.tool, 0.0)
                .unwrap()
                .is_none(),
            "a cycle at {q} touches the plate: the test would not show anything"
        );
    }
    let mut c = Controller::new(m);
    c.set_world(Some(w)).unwrap();
    let e = c.move_ptp(&goal, &MoveOptions::default()).unwrap_err();
    match &e {
        ControllerError::Collision {
            command,
            body_a,
            body_b,
            at,
            ..
        } => {
            assert_eq!(*command, "move_ptp");
            assert_eq!(body_a, "link arm");
            assert_eq!(body_b, "object plate");
            assert!(at.fraction > 0.0 && at.fraction < 1.0);
        }
        other => panic!("{other}"),
    }
    // Stopped at the last collision-free cycle, before the plate.
    assert!(c.joints()[0] <= qs[k] + 1e-12 && c.joints()[0] < mid, "{e}");
    // Warn mode keeps going and keeps the contact.
    c.set_collision_mode(CollisionMode::Warn);
    c.move_ptp(&goal, &MoveOptions::default()).unwrap();
    assert_eq!(c.take_warnings().len(), 1);
}

#[test]
fn self_collision_on_a_folded_ur5() {
    let m = robot("ur5");
    let mut w = World::new();
    let mut c = Checker::new(&m);
    let home = m.configuration("home").unwrap().to_vec();
    assert!(c.check(&m, &mut w, &home, &m.tool, 0.0).unwrap().is_none());
    // Elbow folded back by 170°: the forearm's wrist end comes down onto the shoulder.
    let folded = [0.0, -90f64.to_radians(), 170f64.to_radians(), 0.0, 0.0, 0.0];
    let hit = c.check(&m, &mut w, &folded, &m.tool, 0.0).unwrap().unwrap();
    assert!(
        matches!(hit.a, Body::Link(_)) && matches!(hit.b, Body::Link(_)),
        "{hit:?}"
    );
    assert!(hit.distance <= 0.0);
}

#[test]
fn a_grasped_object_collides_and_stays_where_it_was_released() {
    let m = robot("ur5");
    let mut c = Controller::new(m);
    // A working pose away from the wrist singularity of `home`, flange pointing down.
    let work: Vec<Real> = [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
        .iter()
        .map(|d: &Real| d.to_radians())
        .collect();
    c.move_joints(&work, &MoveOptions::default()).unwrap();
    let tcp = c.tcp();
    // A 10 cm cube 10 cm below the TCP, a wall 35 cm below it; the LIN goes 30 cm down.
    let p = tcp.translation.vector;
    let w = c.world_mut().unwrap();
    w.add(object(
        "part",
        Shape::Box {
            size: Vec3::new(0.1, 0.1, 0.1),
        },
        translation(p.x, p.y, p.z - 0.1),
    ))
    .unwrap();
    w.add(object(
        "wall",
        Shape::Box {
            size: Vec3::new(0.2, 0.2, 0.02),
        },
        translation(p.x, p.y, p.z - 0.35),
    ))
    .unwrap();
    c.attach("part").unwrap();
    let down = robosim::math::translation(0.0, 0.0, -0.3);
    let e = c
        .move_lin_rel(
            &down,
            robosim::controller::RelFrame::Base,
            &MoveOptions::default(),
        )
        .unwrap_err();
    match &e {
        ControllerError::Collision { body_a, body_b, .. } => {
            assert_eq!(body_a, "grasped object part", "{e}");
            assert_eq!(body_b, "object wall");
        }
        other => panic!("{other}"),
    }
    let before = c.tcp().translation.vector;
    assert_eq!(c.detach().unwrap().as_deref(), Some("part"));
    let at = c.world().unwrap().object("part").unwrap().world_from_object;
    assert!((at.translation.vector - (before + Vec3::new(0.0, 0.0, -0.1))).norm() < 1e-9);
}

#[test]
fn scene_errors_name_line_and_column() {
    let text = "units = { length = \"mm\", angle = \"deg\" }\n\n[[object]]\nname = \"t\"\nshape = \"box\"\nsize = [1, 2]\n";
    let e = parse_scene(text, "cell.toml", None)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cell.toml:6:8: "), "{e}");
    let e = parse_scene(
        "units = { length = \"in\", angle = \"deg\" }\n",
        "c.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "c.toml:1:20: unknown length unit \"in\": expected \"mm\" or \"m\""
    );
}

#[test]
fn scene_option_puts_the_program_in_the_cell() {
    // A program that finds the cell's four objects and collides with the table.
    let dir = std::env::temp_dir().join(format!("robosim-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let prog = dir.join("p.rhai");
    std::fs::write(
        &prog,
        "use_robot(\"ur5\");\nassert(objects().len() == 4, `${objects()}`);\n\
         move_joints([0.0, deg(-90), deg(90), deg(-90), deg(-90), 0.0]);\n\
         move_lin(pose(0.0, 0.0, -0.5) * tcp());\n",
    )
    .unwrap();
    let scene = crate::util::repo_path("scripts/cell.scene.toml");
    let out = crate::util::robosim(&[
        "run",
        prog.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
    ]);
    let err = crate::util::stderr(&out);
    assert!(!out.status.success());
    assert!(
        err.contains("collision between link") && err.contains("object table_top"),
        "{err}"
    );
    assert!(err.contains("p.rhai:4:1: move_lin: collision"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_mesh_obstacle_is_checked_like_a_primitive() {
    // A 0.2 m cube as an OBJ mesh (8 vertices, 12 triangles), centred at (0.5, 0, 0.6): its
    // bottom face is 0.4 above the capsule (radius 0.1 around the x axis), as for the box.
    let mut obj = String::new();
    for v in 0..8 {
        let c = |b: usize| if v & b != 0 { 0.1 } else { -0.1 };
        obj += &format!("v {} {} {}\n", c(1), c(2), c(4));
    }
    for f in [
        "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
    ] {
        obj += &format!("f {f}\n");
    }
    let (vertices, triangles) = robosim::geometry::mesh::parse_obj(&obj, 1.0).unwrap();
    assert_eq!(triangles.len(), 12);
    let m = one_link(100.0);
    let mut w = World::new();
    w.add(object(
        "mesh",
        Shape::Mesh {
            vertices,
            triangles,
        },
        translation(0.5, 0.0, 0.6),
    ))
    .unwrap();
    let mut c = Checker::new(&m);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.4).abs() < 1e-9, "{cl:?}");
    w.move_object("mesh", translation(0.5, 0.0, 0.15)).unwrap();
    let hit = c.check(&m, &mut w, &[0.0], &m.tool, 0.0).unwrap();
    assert!(hit.is_some(), "the capsule crosses the mesh's bottom face");
}

/// [`one_link`] (1 m link along x, capsule radius 100 mm) with more TOML appended:
/// `[[collision.shape]]` and `[[tool.shape]]` tables.
fn one_link_with(extra: &str) -> RobotModel {
    let text = format!(
        "[robot]\nname = \"one\"\nunits = {{ length = \"mm\", angle = \"deg\" }}\n\
         [[joint]]\nname = \"arm\"\nmotion = \"Rz\"\ntr = [1000, 0, 0]\nr = [0, 0, 0]\n\
         limits = [-180, 180]\nmax_velocity = 180\nmax_acceleration = 1800\n\
         [configurations]\nzero = [0]\n[collision]\nlink_radius = [100]\n{extra}"
    );
    parse_robot(&text, "one.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn sphere_at(name: &str, r: Real, x: Real, y: Real, z: Real) -> Object {
    object(name, Shape::Sphere { radius: r }, translation(x, y, z))
}

#[test]
fn a_box_link_replaces_the_capsule_and_matches_hand_geometry() {
    // The link is a box 1000 × 200 × 100 mm centred at (500, 0, 0) mm in the link frame, given
    // as 200 × 1000 × 100 turned by Rz(90°): at q = 0 it spans x ∈ [0, 1], y ∈ [−0.1, 0.1],
    // z ∈ [−0.05, 0.05]. A sphere (r 0.2) at (0.5, 0, 0.5): distance 0.5 − 0.05 − 0.2 = 0.25
    // between (0.5, 0, 0.05) and (0.5, 0, 0.3). (The replaced capsule, radius 0.1, would give
    // 0.2.)
    let m = one_link_with(
        "[[collision.shape]]\nlink = \"arm\"\nshape = \"box\"\nsize = [200, 1000, 100]\n\
         tr = [500, 0, 0]\nr = [0, 0, 90]\n",
    );
    let mut w = World::new();
    w.add(sphere_at("ball", 0.2, 0.5, 0.0, 0.5)).unwrap();
    let mut c = Checker::new(&m);
    assert_eq!(c.shapes().len(), 1, "the box replaces the capsule");
    assert!(!c.shapes()[0].generated);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.25).abs() < 1e-9, "{cl:?}");
    assert_eq!(cl.a, Body::Link("arm".into()));
    assert!(
        (cl.point_a - Vec3::new(0.5, 0.0, 0.05)).norm() < 1e-9,
        "{cl:?}"
    );
    assert!(
        (cl.point_b - Vec3::new(0.5, 0.0, 0.3)).norm() < 1e-9,
        "{cl:?}"
    );
    // At q = 90° the box spans x ∈ [−0.1, 0.1], y ∈ [0, 1]: its point nearest the sphere's
    // centre is (0.1, 0, 0.05), at √(0.4² + 0.45²) = √0.3625: distance √0.3625 − 0.2.
    let q90 = [std::f64::consts::FRAC_PI_2];
    let cl = c.clearance(&m, &mut w, &q90, &m.tool).unwrap().unwrap();
    assert!(
        (cl.distance - (0.3625f64.sqrt() - 0.2)).abs() < 1e-9,
        "{cl:?}"
    );
    // Lowered to z = 0.2 the sphere reaches 0.05 − 0.2 + 0.2 = 0.05 into the box at q = 0.
    w.move_object("ball", translation(0.5, 0.0, 0.2)).unwrap();
    let hit = c.check(&m, &mut w, &[0.0], &m.tool, 0.0).unwrap().unwrap();
    assert!((hit.distance + 0.05).abs() < 1e-9, "{hit:?}");
    assert!(c.any_contact_brute_force(&w, 0.0));
}

#[test]
fn mesh_link_shapes_from_stl_and_obj_match_hand_geometry() {
    // tests/fixtures/mesh_link.toml: a 0.2 m cube (STL) centred at (0.5, 0, 0) and a 0.1 m
    // cube (OBJ, in mm × 100) at (0.9, 0, 0), in the link frame.
    let path = crate::util::repo_path("tests/fixtures/mesh_link.toml");
    let m = robosim::model::load_robot(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut c = Checker::new(&m);
    assert_eq!(c.shapes().len(), 2);
    let mut w = World::new();
    // Sphere r 0.2 at (0.5, 0, 0.5): the STL cube's top (z = 0.1) is 0.5 − 0.1 − 0.2 = 0.2
    // away; the OBJ cube's nearest point (0.85, 0, 0.05) is √(0.35² + 0.45²) − 0.2 ≈ 0.37.
    w.add(sphere_at("ball", 0.2, 0.5, 0.0, 0.5)).unwrap();
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.2).abs() < 1e-9, "{cl:?}");
    assert!(
        (cl.point_a - Vec3::new(0.5, 0.0, 0.1)).norm() < 1e-9,
        "{cl:?}"
    );
    // Over the OBJ cube, sphere at (0.9, 0, 0.3): its top (z = 0.05) is 0.3 − 0.05 − 0.2 =
    // 0.05 away; the STL cube's corner edge (0.6, 0, 0.1) is √(0.3² + 0.2²) − 0.2 ≈ 0.16.
    w.move_object("ball", translation(0.9, 0.0, 0.3)).unwrap();
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.05).abs() < 1e-9, "{cl:?}");
    assert!(
        (cl.point_a - Vec3::new(0.9, 0.0, 0.05)).norm() < 1e-9,
        "{cl:?}"
    );
    // Lowered to z = 0.2 the sphere dips 0.05 into the OBJ cube's top face: a collision.
    w.move_object("ball", translation(0.9, 0.0, 0.2)).unwrap();
    let hit = c.check(&m, &mut w, &[0.0], &m.tool, 0.0).unwrap().unwrap();
    assert_eq!(hit.a, Body::Link("arm".into()));
    assert!(hit.distance < 0.0, "{hit:?}");
    // Turned by 90° the link (and its cubes) swing to +y: nothing near the sphere.
    let q90 = [std::f64::consts::FRAC_PI_2];
    assert!(c.check(&m, &mut w, &q90, &m.tool, 0.0).unwrap().is_none());
}

/// The tool of [`one_link_with`]: a box 300 × 50 × 50 mm from the flange (x = 1 m at q = 0)
/// along the flange's x axis, so at q = 0 it spans x ∈ [1.0, 1.3], |y|, |z| ≤ 0.025.
const TOOL_BOX: &str = "[[tool.shape]]\nshape = \"box\"\nsize = [300, 50, 50]\ntr = [150, 0, 0]\n";

#[test]
fn tool_geometry_hits_what_the_bare_flange_misses() {
    // A sphere (r 0.05) at (1.2, 0, 0): the bare link's capsule ends at x = 1.1, so it is
    // 1.2 − 1.1 − 0.05 = 0.05 away; the tool box contains its centre.
    let bare = one_link(100.0);
    let tooled = one_link_with(TOOL_BOX);
    let mut w = World::new();
    w.add(sphere_at("ball", 0.05, 1.2, 0.0, 0.0)).unwrap();
    let mut c = Checker::new(&bare);
    assert!(c
        .check(&bare, &mut w, &[0.0], &bare.tool, 0.0)
        .unwrap()
        .is_none());
    let cl = c
        .clearance(&bare, &mut w, &[0.0], &bare.tool)
        .unwrap()
        .unwrap();
    assert!((cl.distance - 0.05).abs() < 1e-9, "{cl:?}");
    let mut c = Checker::new(&tooled);
    let hit = c
        .check(&tooled, &mut w, &[0.0], &tooled.tool, 0.0)
        .unwrap()
        .unwrap();
    assert_eq!(hit.a, Body::Tool, "{hit:?}");
    assert_eq!(hit.b, Body::Object("ball".into()));
    // Moved out to (1.5, 0, 0): the tool's end face (x = 1.3) is 1.5 − 1.3 − 0.05 = 0.15 away
    // (the capsule 0.35), so the clearance names the tool.
    w.move_object("ball", translation(1.5, 0.0, 0.0)).unwrap();
    let cl = c
        .clearance(&tooled, &mut w, &[0.0], &tooled.tool)
        .unwrap()
        .unwrap();
    assert!((cl.distance - 0.15).abs() < 1e-9, "{cl:?}");
    assert_eq!(cl.a, Body::Tool);
    assert!(
        (cl.point_a - Vec3::new(1.3, 0.0, 0.0)).norm() < 1e-9,
        "{cl:?}"
    );

    // A swing from −30° to 30° through the sphere at (1.2, 0, 0): the bare arm passes, the
    // tool hits, and the controller's error names it.
    w.move_object("ball", translation(1.2, 0.0, 0.0)).unwrap();
    let start = Target::Joints(vec![-30f64.to_radians()]);
    let goal = Target::Joints(vec![30f64.to_radians()]);
    let mut free = Controller::new(bare);
    free.move_ptp(&start, &MoveOptions::default()).unwrap();
    free.set_world(Some(w.clone())).unwrap();
    free.move_ptp(&goal, &MoveOptions::default()).unwrap();
    let mut ctl = Controller::new(tooled);
    ctl.move_ptp(&start, &MoveOptions::default()).unwrap();
    ctl.set_world(Some(w)).unwrap();
    let e = ctl.move_ptp(&goal, &MoveOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("move_ptp: collision between tool and object ball"),
        "{e}"
    );
    // Stopped before the sphere: the tool's side (|y| ≤ 0.025) has not reached it.
    assert!(ctl.joints()[0] < 0.0, "{e}");
}

#[test]
fn tool_shapes_can_be_set_at_run_time() {
    // The same box as TOOL_BOX, set through the controller on the bare robot.
    let bare = one_link(100.0);
    let mut w = World::new();
    w.add(sphere_at("ball", 0.05, 1.2, 0.0, 0.0)).unwrap();
    let mut ctl = Controller::new(bare);
    ctl.set_world(Some(w)).unwrap();
    let shape = robosim::geometry::PlacedShape {
        frame_from_shape: translation(0.15, 0.0, 0.0),
        shape: robosim::geometry::Shape::Box {
            size: Vec3::new(0.3, 0.05, 0.05),
        },
    };
    ctl.set_tool_shapes(std::slice::from_ref(&shape)).unwrap();
    let cl = ctl.clearance().unwrap().unwrap();
    assert_eq!(cl.a, Body::Tool);
    assert!(cl.distance < 0.0, "{cl:?}");
    // A negative size is refused and the previous tool is kept.
    let bad = robosim::geometry::PlacedShape {
        shape: robosim::geometry::Shape::Sphere { radius: -0.1 },
        ..shape
    };
    let e = ctl.set_tool_shapes(&[bad]).unwrap_err().to_string();
    assert!(e.contains("sphere") && e.contains("-0.1"), "{e}");
    assert_eq!(ctl.checker().shapes().len(), 2);
    ctl.set_tool_shapes(&[]).unwrap();
    let cl = ctl.clearance().unwrap().unwrap();
    assert!((cl.distance - 0.05).abs() < 1e-9, "{cl:?}");
}

/// Three revolute joints (Rz) with 0.5 m links along x (capsules of radius 20 mm; links 1
/// and 3 may touch) and a tool: a bar 40 × 600 × 40 mm from the flange along the flange's y.
fn planar_3r_with_bar() -> RobotModel {
    let joint = |n: &str| {
        format!(
            "[[joint]]\nname = \"{n}\"\nmotion = \"Rz\"\ntr = [500, 0, 0]\nlimits = [-180, 180]\n\
             max_velocity = 180\nmax_acceleration = 1800\n"
        )
    };
    let text = format!(
        "[robot]\nname = \"three\"\nunits = {{ length = \"mm\", angle = \"deg\" }}\n{}{}{}\
         [[tool.shape]]\nshape = \"box\"\nsize = [40, 600, 40]\ntr = [0, 300, 0]\n\
         [collision]\nlink_radius = [20, 20, 20]\nallowed_pairs = [[\"j1\", \"j3\"]]\n",
        joint("j1"),
        joint("j2"),
        joint("j3")
    );
    parse_robot(&text, "three.toml").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_tool_collides_with_its_own_arm_when_folded() {
    let m = planar_3r_with_bar();
    let mut w = World::new();
    let mut c = Checker::new(&m);
    // Tool (body 3) against links 1 and 2 only: not against link 3, which carries it.
    assert_eq!(c.self_pairs(), &[(0, 3), (1, 3)]);
    // Stretched out (q = 0) the bar runs from the flange (1.5, 0) towards +y and overlaps
    // only the end cap of link 3: no contact.
    assert!(c
        .check(&m, &mut w, &[0.0; 3], &m.tool, 0.0)
        .unwrap()
        .is_none());
    // Folded at q = (0, 90°, 90°): link 2 runs (0.5, 0) → (0.5, 0.5), link 3 (0.5, 0.5) →
    // (0, 0.5), and the flange is turned by 180°, so the bar hangs from (0, 0.5) down to
    // (0, −0.1), |x|, |z| ≤ 0.02, across the start of link 1 (radius 0.02 around
    // (0..0.5, 0, 0)). Pushing the bar out along ±z or −x takes 0.04: penetration 0.04.
    let folded = [0.0, 90f64.to_radians(), 90f64.to_radians()];
    let hit = c.check(&m, &mut w, &folded, &m.tool, 0.0).unwrap().unwrap();
    assert_eq!(
        (hit.a.clone(), hit.b.clone()),
        (Body::Link("j1".into()), Body::Tool)
    );
    assert!((hit.distance + 0.04).abs() < 1e-6, "{hit:?}");
    // Without the bar the folded arm is free (links 1 and 3 are allowed to touch).
    let mut bare = m.clone();
    bare.collision.tool_shapes.clear();
    let mut cb = Checker::new(&bare);
    assert!(cb
        .check(&bare, &mut w, &folded, &bare.tool, 0.0)
        .unwrap()
        .is_none());
}

#[test]
fn a_grasped_object_is_not_checked_against_the_tool() {
    // A 0.1 m cube overlapping the bar's end, grasped: no contact with the tool; the
    // same cube as a free obstacle collides with it.
    let m = planar_3r_with_bar();
    let mut ctl = Controller::new(m);
    let cube = object(
        "part",
        Shape::Box {
            size: Vec3::new(0.1, 0.1, 0.1),
        },
        translation(1.5, 0.6, 0.0),
    );
    let mut w = World::new();
    w.add(cube).unwrap();
    ctl.set_world(Some(w)).unwrap();
    let cl = ctl.clearance().unwrap().unwrap();
    assert_eq!(
        (cl.a.clone(), cl.b.clone()),
        (Body::Tool, Body::Object("part".into()))
    );
    assert!(cl.distance < 0.0);
    ctl.attach("part").unwrap();
    // Now the grasped cube's overlap with the bar no longer counts: the nearest pair is the
    // bar (x ≥ 1.48 at q = 0) and the end of link j2 at (1.0, 0), 1.48 − 1.0 − 0.02 = 0.46
    // apart (the cube, nearest point (1.45, 0.55), is √(0.45² + 0.55²) − 0.02 ≈ 0.69 from it).
    let cl = ctl.clearance().unwrap().unwrap();
    assert_eq!(
        (cl.a.clone(), cl.b.clone()),
        (Body::Link("j2".into()), Body::Tool),
        "{cl:?}"
    );
    assert!((cl.distance - 0.46).abs() < 1e-9, "{cl:?}");
    // A move with the part in hand is free of contacts.
    ctl.move_ptp(
        &Target::Joints(vec![0.1, 0.0, 0.0]),
        &MoveOptions::default(),
    )
    .unwrap();
}

#[test]
fn shape_errors_name_line_and_column() {
    let err = |extra: &str| {
        let text = format!(
            "[robot]\nname = \"one\"\nunits = {{ length = \"mm\", angle = \"deg\" }}\n\
             [[joint]]\nname = \"arm\"\nmotion = \"Rz\"\ntr = [1000, 0, 0]\n\
             limits = [-180, 180]\nmax_velocity = 180\nmax_acceleration = 1800\n{extra}"
        );
        let dir = crate::util::repo_path("tests/fixtures");
        robosim::model::parse_robot_in(&text, "one.toml", Some(&dir))
            .unwrap_err()
            .to_string()
    };
    // Line 11 is the first line of `extra`.
    let e = err("[[collision.shape]]\nlink = \"elbow\"\nshape = \"sphere\"\nradius = 10\n");
    assert!(
        e.starts_with("one.toml:12:8: unknown link \"elbow\": expected a joint name (arm)"),
        "{e}"
    );
    let e = err("[[collision.shape]]\nlink = \"arm\"\nshape = \"box\"\nsize = [10, -5, 10]\n");
    assert_eq!(
        e,
        "one.toml:14:8: box size must be three positive numbers, got -5"
    );
    let e = err("[[tool.shape]]\nshape = \"sphere\"\nradius = -3\n");
    assert_eq!(
        e,
        "one.toml:13:10: sphere radius must be a positive number, got -3"
    );
    let e = err("[[collision.shape]]\nlink = \"arm\"\nshape = \"mesh\"\nfile = \"no_such.stl\"\n");
    assert!(e.starts_with("one.toml:14:8: cannot read mesh "), "{e}");
    assert!(e.contains("no_such.stl"), "{e}");
    let e = err("[[collision.shape]]\nlink = \"arm\"\nshape = \"sphere\"\nsize = [1, 2, 3]\n");
    assert!(
        e.starts_with("one.toml:14:8: key `size` does not belong to a sphere"),
        "{e}"
    );
    let e = err("[[tool.shape]]\nshape = \"cone\"\n");
    assert!(
        e.starts_with("one.toml:12:9: unknown shape \"cone\""),
        "{e}"
    );
}

#[test]
fn a_cylinder_runs_along_its_z_axis() {
    // A cylinder (r 0.1, height 1) centred at (0.5, 0, 0.8): along z its bottom face is at
    // z = 0.3, 0.3 − 0.1 = 0.2 above the link's capsule (radius 0.1 around the x axis). (Laid
    // along y it would span z ∈ [0.7, 0.9]: 0.6.)
    let m = one_link(100.0);
    let mut w = World::new();
    w.add(object(
        "post",
        Shape::Cylinder {
            radius: 0.1,
            height: 1.0,
        },
        translation(0.5, 0.0, 0.8),
    ))
    .unwrap();
    let mut c = Checker::new(&m);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.2).abs() < 1e-9, "{cl:?}");
    assert!((cl.point_b.z - 0.3).abs() < 1e-9, "{cl:?}");
    // A cylinder link shape, along the link frame's z too: r 50 mm, 400 mm long, centred at
    // (500, 0, 0) mm spans z ∈ [−0.2, 0.2]; the post's bottom at 0.3 is 0.1 above it.
    let m = one_link_with(
        "[[collision.shape]]\nlink = \"arm\"\nshape = \"cylinder\"\nradius = 50\nheight = 400\ntr = [500, 0, 0]\n",
    );
    let mut c = Checker::new(&m);
    let cl = c.clearance(&m, &mut w, &[0.0], &m.tool).unwrap().unwrap();
    assert!((cl.distance - 0.1).abs() < 1e-9, "{cl:?}");
}

#[test]
fn a_lin_collision_reports_the_fraction_of_the_tcp_path() {
    // UR5 (TCP = flange) pointing down, LIN 0.8 m along +y at x = −0.45 m, from y = −0.5 to
    // y = 0.3: the shoulder pans through atan2 of a line passing the base, so joint-space and
    // TCP-path fractions differ. A box whose −y face is at y = −0.26 stands in the way of the
    // wrist_3 capsule (radius 40 mm around the flange's axis, from the flange 82.3 mm up): its
    // side touches when the flange is at y = −0.30, a quarter of the path; the first failing
    // check lies at most one check step (5 mm) further.
    let m = robot("ur5");
    let mut c = Controller::new(m);
    let work: Vec<Real> = [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
        .iter()
        .map(|d: &Real| d.to_radians())
        .collect();
    c.move_joints(&work, &MoveOptions::default()).unwrap();
    let start = c.tcp();
    let z = start.translation.z;
    let at = |x: Real, y: Real| Target::Pose {
        pose: pose_from_parts(start.rotation, Vec3::new(x, y, z)),
        config: None,
    };
    c.move_lin(&at(-0.45, -0.5), &MoveOptions::default())
        .unwrap();
    // The box: x ∈ [−0.5, −0.4], y ∈ [−0.26, −0.16], z from 0.1 below the flange to 0.03
    // above it (below the wrist_2 capsule, whose bottom is 82.3 − 45 = 37.3 mm above).
    c.world_mut()
        .unwrap()
        .add(object(
            "block",
            Shape::Box {
                size: Vec3::new(0.1, 0.1, 0.13),
            },
            translation(-0.45, -0.21, z - 0.035),
        ))
        .unwrap();
    let e = c
        .move_lin(&at(-0.45, 0.3), &MoveOptions::default())
        .unwrap_err();
    match &e {
        ControllerError::Collision { body_a, at, .. } => {
            assert_eq!(body_a, "link wrist_3", "{e}");
            assert!(
                at.fraction >= 0.25 - 1e-9 && at.fraction < 0.25 + 0.005 / 0.8,
                "{e}"
            );
        }
        other => panic!("{other}"),
    }
}

#[test]
fn script_tool_shapes_are_checked_and_bad_ones_named() {
    let opts = robosim::script::ScriptOptions::default();
    let run = |src: &str| crate::util::run_script(src, "t.rhai", &opts).1;
    // A key that does not belong to the shape: the error names the shape's index and key, at
    // the call's line.
    let e = run("use_robot(\"ur5\");\nset_tool(tool(), [#{ shape: \"sphere\", radius: 0.05, size: [1, 2, 3] }]);\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.rhai:2:1")
            && e.contains("tool shape 0: key `size` does not belong to a sphere"),
        "{e}"
    );
    let e = run(
        "use_robot(\"ur5\");\nset_tool(tool(), [#{ shape: \"box\", size: [0.1, -0.1, 0.1] }]);\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("t.rhai:2:1") && e.contains("box") && e.contains("-0.1"),
        "{e}"
    );
    // ur5_gripper: three tool shapes, nine checked shapes (five generated capsules, the wrist_3
    // cylinder, the gripper); set_tool(pose) alone keeps them.
    run(
        "use_robot(\"ur5_gripper\");\nassert(tool_shapes().len() == 3);\n\
         let s = robot_shapes();\nassert(s.len() == 9, `${s.len()}`);\n\
         assert(s[5].body == \"wrist_3\" && s[5].shape == \"cylinder\" && !s[5].generated);\n\
         assert(s[0].generated && s[0].shape == \"capsule\");\n\
         set_tool(pose(0.0, 0.0, 0.1));\nassert(tool_shapes().len() == 3);\n",
    )
    .unwrap();
}
