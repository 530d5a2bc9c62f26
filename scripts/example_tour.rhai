// A tour of the robosim script API. Run it with: robosim run scripts/example_tour.rhai
// Lengths are metres and angles radians inside; deg() and mm() convert, print() shows
// metres and degrees.

// Units
print(`90° = ${fmt(deg(90), 6)} rad, 280 mm = ${mm(280)} m, π/4 rad = ${to_deg(PI() / 4)}°`);

// Vectors
let v = vec3(1, 2, 3);               // integers are fine wherever numbers are expected
let w = vec3(0.5, 0, -1);
print(`v = ${v}, |v| = ${v.norm()}, v·w = ${v.dot(w)}, v×w = ${v.cross(w)}`);
assert_near(v.cross(w).dot(v), 0, 1e-15);

// Rotations and Euler angles
let r = ypr(deg(30), deg(20), deg(10));      // Rz(30°)·Ry(20°)·Rx(10°)
print(`r = ${r}`);
print(`r as intrinsic XYZ Euler angles (rad): ${r.euler("XYZ")}`);
print(`r as axis ${r.axis()} and angle ${to_deg(r.angle())}°`);
assert_near(euler("XYZ", r.euler("XYZ")[0], r.euler("XYZ")[1], r.euler("XYZ")[2]), r, 1e-14);

// Quaternions
let q = r.quat();
print(`q = ${q}, same rotation as -q: ${same_rotation(q, -q)}`);
print(`halfway from identity to r: ${slerp(quat(1, 0, 0, 0), q, 0.5).rotation()}`);

// Poses
let base_from_tool = pose(0.1, 0, mm(250), rot_y(deg(90)));
let world_from_base = pose(1, 2, 0, rot_z(deg(45)));
let world_from_tool = world_from_base * base_from_tool;
print(`world_from_tool = ${world_from_tool}`);
print(`a point 10 cm along the tool's z axis: ${world_from_tool * vec3(0, 0, 0.1)}`);
assert_near(world_from_tool.inverse() * world_from_tool, pose(0, 0, 0), 1e-15);

// Frames
let f = frames();
f.add("table", "world", pose(0.5, 0, 0.8));
f.add("part", "table", pose(0.1, 0.2, 0, rot_z(deg(90))));
print(`part in world: ${f.pose("part")}`);
print(`world origin seen from the part: ${f.express(vec3(0, 0, 0), "world", "part")}`);

// A robot
let robot = load_robot("denso_vp6242");
print(`${robot}: joints ${robot.joint_names()}, configurations ${robot.configs()}`);
let q0 = [0, 0, 0, 0, 0, 0];
print(`TCP at zero: ${robot.fk(q0)}`);
let q1 = [deg(30), deg(20), deg(40), 0, deg(30), 0];
print(`TCP at (30°, 20°, 40°, 0°, 30°, 0°): ${robot.fk(q1)}`);
let all = robot.frames(q1);               // a map: frame name → pose in the world
for name in all.keys() {
    print(`  ${name}: ${all[name]}`);
}
assert_near(robot.fk(q0).translation, vec3(0.280, 0, 0.565), 1e-12);

// Trajectories with the Robotics Toolbox's names: samples, nothing moves. jtraj is a quintic
// from rest to rest; at half time every joint is half way, at 15/8 of its mean speed.
let tr = jtraj(q0, q1, [0.0, 0.5, 1.0, 1.5, 2.0]);          // times in seconds
print(`jtraj at t = ${tr.t[2]} s: q = ${fmt(tr.q[2].map(|x| to_deg(x)), 2)}°, qd = ${fmt(tr.qd[2], 4)} rad/s`);
assert_near(tr.q[2], q1.map(|x| x / 2.0), 1e-15);
assert_near(tr.qd[2][0], 15.0 / 8.0 * deg(30) / 2.0, 1e-15);
// fmt(x, decimals) rounds what is printed; the values themselves stay exact.
print(`π rounded: ${fmt(PI(), 3)}, round_to(π, 3) = ${round_to(PI(), 3)}`);
print("example_tour: ok");
