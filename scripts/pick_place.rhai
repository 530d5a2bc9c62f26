// Pick and place on the UR5 with taught points: the points were taught by jogging and are
// kept in pick_place.points.toml next to this program (joints in degrees, TCP in mm).
// Each cycle: PTP above the part, LIN down along the tool's z axis, grip, LIN up, PTP above
// the place position, LIN down, release, LIN up. Corners are rounded with 20 mm zones.
use_robot("ur5");
let n = load_points("pick_place.points.toml");
print(`loaded ${n} taught points: ${points()}`);

move_ptp("home");
reset_cycle_time();
let approach = mm(100);        // the tool's z axis points down at both positions
let slow = #{ speed: 0.1 };    // m/s for the last 100 mm
let cycles = 3;
for cycle in 0..cycles {
    move_ptp("above_pick", #{ zone: mm(20) });
    move_lin_rel(pose(0, 0, approach), "tool", slow);
    wait(0.3);                                   // close the gripper
    move_lin_rel(pose(0, 0, -approach), "tool", #{ zone: mm(20) });
    move_ptp("above_place", #{ zone: mm(20) });
    move_lin_rel(pose(0, 0, approach), "tool", slow);
    wait(0.3);                                   // open the gripper
    move_lin_rel(pose(0, 0, -approach), "tool", #{ zone: mm(20) });
}
move_ptp("home");
let t = cycle_time();

// Back exactly at the taught home joints.
assert_near(joints(), point("home").joints, 1e-12, "back home");
// A lower bound by hand: each 100 mm approach at 0.1 m/s and 1.2 m/s² takes at least
// L/v + v/a = 1.0833 s; two approaches and two 0.3 s waits per cycle.
let lower = cycles * (2 * (0.1 / 0.1 + 0.1 / 1.2) + 2 * 0.3);
assert(t > lower, `cycle time ${t} s below the bound ${lower} s`);
print(`pick and place: ${cycles} cycles in ${fmt(t, 2)} s (${fmt(t / cycles, 2)} s per part)`);
