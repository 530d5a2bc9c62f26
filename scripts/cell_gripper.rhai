// Example and exercise: a gripper's own geometry (robots/ur5_gripper.toml, [[tool.shape]]).
//
// The gripper is a cylinder (radius 40 mm, 100 mm long) on the flange and two fingers
// 15 × 25 × 55 mm centred 35 mm either side of the tool axis, from 100 to 155 mm; the TCP is
// 150 mm from the flange, so the fingertips reach 5 mm beyond it.
use_robot("ur5_gripper");
move_joints([0.0, deg(-90), deg(90), deg(-90), deg(-90), 0.0]);   // tool pointing down
assert(tool_shapes().len() == 3, `${tool_shapes()}`);

// 1. Clearance, by hand. A sphere of radius 50 mm on the tool axis, 80 mm beyond the TCP
// (230 mm from the flange): the nearest gripper points are the fingers' inner bottom edges
// (±27.5, 0, 155) mm in the flange frame, √(27.5² + 75²) = 79.883 mm from its centre (the
// body's end face is 130 mm away). Clearance 79.883 − 50 = 29.883 mm, closer than any other
// pair (the nearest, wrist_2's capsule and the gripper body, are 82.3 − 45 = 37.3 mm apart).
let centre = (tcp() * pose(0.0, 0.0, 0.08)).translation;
add_sphere("ball", pose(centre.x, centre.y, centre.z), 0.05);
let c = clearance();
print(c);
assert(c.bodies[0] == "tool" && c.bodies[1] == "ball", `${c.bodies}`);
assert_near(c.distance, sqrt(0.0275 * 0.0275 + 0.075 * 0.075) - 0.05, 1e-9, "clearance");
assert_near((vec3(c.point_b[0], c.point_b[1], c.point_b[2]) - centre).norm(), 0.05, 1e-9, "on the sphere");
remove_object("ball");

// 2. A LIN straight down onto a plate whose top face is 100 mm below the TCP stops when
// the fingertips touch it: with the TCP 5 mm above the plate (give or take one cycle).
let start = tcp();
let top = start.translation.z - 0.1;
add_box("plate", pose(start.translation.x, start.translation.y, top - 0.01), [0.4, 0.4, 0.02]);
let msg = "";
try { move_lin(pose(0.0, 0.0, -0.15) * start); } catch (e) { msg = e; }
print(msg);
assert(msg.contains("move_lin: collision between tool and object plate"), msg);
let gap = tcp().translation.z - top;
print(`stopped with the TCP ${gap * 1000.0} mm above the plate`);
assert(gap >= 0.005 && gap < 0.005 + 0.002, `TCP ${gap} m above the plate`);

// 3. Without its geometry (set_tool with an empty shape list keeps the TCP) the same move
// goes through: the flange stays 100 mm above the plate at the target.
set_tool(tool(), []);
assert(tool_shapes().len() == 0);
move_lin(pose(0.0, 0.0, -0.15) * start);
assert_near(tcp().translation.z, top - 0.05, 1e-9, "reached the target");

// 4. A tool set from the script: one bar 20 × 20 × 200 mm along the tool axis from the
// flange, reaching 200 − 150 = 50 mm beyond the TCP: the same move stops with the TCP 50 mm
// above the plate (give or take one cycle).
move_lin(start);
set_tool(tool(), [#{ shape: "box", size: [0.02, 0.02, 0.2], pose: pose(0.0, 0.0, 0.1) }]);
assert(tool_shapes()[0].shape == "box", `${tool_shapes()}`);
let msg = "";
try { move_lin(pose(0.0, 0.0, -0.15) * start); } catch (e) { msg = e; }
assert(msg.contains("collision between tool and object plate"), msg);
let gap = tcp().translation.z - top;
assert(gap >= 0.05 && gap < 0.05 + 0.002, `TCP ${gap} m above the plate`);
print("gripper geometry: clearance 29.883 mm, stops 5 mm above the plate, as computed by hand");
