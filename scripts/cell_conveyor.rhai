// Example and exercise: a conveyor pick with a light barrier, a gripper and a part source,
// all declared in cell_conveyor.cell.toml.
load_cell("cell_conveyor.cell.toml");
let down = tcp().rotation;                // the start joints point the tool down

// 1. Closing the gripper on nothing is an error that says what is nearest, and how far.
set_out("g_close", true);
let msg = "";
try { wait_in("g_closed", true); } catch (e) { msg = `${e}`; }
print(msg);
assert(msg.contains("gripper g (robot ur5): closed with nothing between its jaws"), msg);
assert(msg.contains("the cell has no objects"), msg);
set_out("g_close", false);
wait_in("g_closed", false);

// 2. A part: the feeder places it on the belt's start, the belt carries it to the barrier.
set_out("belt_on", true);
pulse("new_part", 0.1);
wait_in("part_there", true, #{ timeout: 10.0 });
set_out("belt_on", false);
let log = io_log();
let made = log.filter(|c| c.signal == "new_part" && c.value)[0].t;
let there = log.filter(|c| c.signal == "part_there" && c.value)[0].t;
// By hand: the part (40 mm) starts with its centre at the belt's start, y = −600 mm, and
// breaks the beam at y = −600 + 490 = −110 mm with its front face: its centre travels
// 470 mm at 200 mm/s, 2.35 s (within two cycles: placed one cycle after the request, the
// beam checked at the end of each cycle).
print(`part placed at t = ${made} s, at the barrier ${there - made} s later`);
assert(there - made >= 2.35 && there - made <= 2.35 + 2.0 * 0.004 + 1e-9, `${there - made} s`);
let part = "feeder_part_1";
let p = object_pose(part).translation;
assert(p.y >= -0.13 - 1e-9 && p.y <= -0.13 + 0.0008 + 1e-9, `part at y = ${p.y}`);

// 3. Pick it: above, down, close, wait until it is held, lift, place beside the belt.
move_lin(pose(vec3(p.x, p.y, p.z + 0.1), down));
move_lin(pose(p, down));
set_out("g_close", true);
assert(wait_in("g_holding", true, #{ timeout: 1.0 }), "holding");
move_lin(pose(vec3(p.x, p.y, p.z + 0.1), down));
let place = vec3(p.x + 0.3, p.y, p.z);
move_lin(pose(vec3(place.x, place.y, place.z + 0.1), down));
move_lin(pose(place, down));
set_out("g_close", false);
wait_in("g_closed", false);
move_lin(pose(vec3(place.x, place.y, place.z + 0.1), down));
assert_near(object_pose(part).translation, place, 1e-6, "the part was placed");
print(`picked ${part} at the barrier and placed it at ${place}`);
