// Exercise: failures as a controller reports them, caught by the program, with the robot
// left at its last valid state.
use_robot("ur5");
move_joints([0.3, -1.9, 1.9, -1.57, -1.57, 0.0]);
let before = where();

// Unreachable: 2 m in front of a robot with 0.85 m reach.
let msg = "";
try { move_lin(pose(2, 0, 0.5) * pose(rot_x(PI()))); } catch (e) { msg = e; }
assert(msg.contains("target unreachable") && msg.contains("mm beyond the reach of ur5"), msg);
assert_near(where().joints, before.joints, 0.0, "nothing moved");

// Joint limit: the elbow to 400°, beyond its ±360°.
msg = "";
try { move_joints([0.3, -1.9, deg(400), -1.57, -1.57, 0.0]); } catch (e) { msg = e; }
assert(msg.contains("joint elbow") && msg.contains("400.0000°") && msg.contains("360.0000°"), msg);

// An invalid zone.
msg = "";
try { move_joints([0.2, -1.9, 1.9, -1.57, -1.57, 0.0], #{ zone: -0.01 }); } catch (e) { msg = e; }
assert(msg.contains("invalid zone"), msg);

// A taught point that does not exist.
msg = "";
try { move_ptp("nowhere"); } catch (e) { msg = e; }
assert(msg.contains("no taught point or named configuration \"nowhere\""), msg);

assert_near(where().joints, before.joints, 0.0, "still where it was");
assert(cycle_time() == before.time, "no time passed");
print("controller errors: all reported, robot unmoved");
