// Example and exercise: two UR5s hand a bar over, programmed as two tasks running in
// parallel on one clock. A barrier (ABB WaitSyncTask, `wait_sync`: `sync` is a Rhai keyword) lines them up, a pair of
// synchronised moves (SyncMoveOn) brings both to the meeting point together, and two
// signals between the tasks pass the bar from hand to hand.
add_robot("left", "ur5", #{ base: pose(0, -0.6, 0) });
add_robot("right", "ur5", #{ base: pose(0, 0.6, 0) * pose(rot_z(deg(180))) });
declare_signal("given", "do", #{ owner: "left" });
declare_signal("taken", "do", #{ owner: "right" });
declare_signal("clear", "do", #{ owner: "left" });
let ready = [deg(-90), deg(-90), deg(90), deg(-90), deg(-90), 0.0];   // tool pointing down
let meet_z = 0.45;
let t_ready = #{};     // per task: when it left the barrier
let t_met = #{};       // per task: when its synchronised move ended

// A world position with the current tool orientation, as a target in this robot's base.
fn at_world(x, y, z) {
    let w = base() * tcp();
    base().inverse() * pose(vec3(x, y, z), w.rotation)
}

task("left", || {
    move_joints(ready);
    // The bar (200 × 40 × 40 mm along y) hangs 50 mm below the flange, reaching toward right.
    let w = base() * tcp();
    add_box("bar", pose(w.translation.x, w.translation.y + 0.06, w.translation.z - 0.07), [0.04, 0.2, 0.04]);
    attach("bar");
    wait_sync("ready", ["left", "right"]);
    t_ready.left = time();
    sync_moves_on("meet", ["left", "right"]);
    move_lin(at_world(0.0, -0.06, meet_z));
    sync_moves_off();
    t_met.left = time();
    detach();
    set_out("given", true);
    wait_in("taken", true);
    move_lin(pose(0, -0.15, 0) * tcp());        // out from above the bar first
    set_out("clear", true);
    move_joints(ready);
});
task("right", || {
    move_joints(ready);
    move_lin(pose(0, 0, 0.1) * tcp());          // wait higher up: a longer way to the meeting point
    wait_sync("ready", ["left", "right"]);
    t_ready.right = time();
    sync_moves_on("meet", ["left", "right"]);
    move_lin(at_world(0.0, 0.06, meet_z));
    sync_moves_off();
    t_met.right = time();
    wait_in("given", true);
    attach("bar");
    set_out("taken", true);
    wait_in("clear", true);
    move_lin(pose(0, 0, 0.15) * tcp());
});
run_tasks();

// The barrier: both went on at the same instant, when the later one arrived.
assert(t_ready.left == t_ready.right, `${t_ready}`);
// The synchronised moves started and ended together ...
assert(t_met.left == t_met.right, `${t_met}`);
let l = program_of("left").filter(|s| s.kind == "move")[1];
let r = program_of("right").filter(|s| s.kind == "move")[2];
assert(l.duration == r.duration, `${l.duration} ${r.duration}`);
// ... although left's way is shorter: by hand, a LIN of length L at v = 0.25 m/s and
// a = 1.2 m/s² (trapezoid) takes L/v + v/a; right's way sets the common duration.
let lin = |d| d / 0.25 + 0.25 / 1.2;
let way_l = sqrt(0.10915**2 + 0.05310**2 + 0.01806**2);
let way_r = sqrt(0.10915**2 + 0.05310**2 + 0.08194**2);
print(`ways: left ${to_mm(way_l)} mm, right ${to_mm(way_r)} mm; synchronised duration ${r.duration} s`);
assert(r.duration >= lin.call(way_r) - 0.01 && r.duration <= lin.call(way_r) + 0.01, `${r.duration} vs ${lin.call(way_r)}`);
assert(r.duration > lin.call(way_l) + 0.05, "left was slowed down to match");
// The bar went from hand to hand: right lifted it 150 mm above the meeting point.
let bar = object_pose("bar").translation;
assert_near(bar.z, meet_z - 0.07 + 0.15, 1e-6, "bar height");
assert_near(bar.y, 0.0, 1e-6, "bar centred between the robots");
let sync_steps = program_of("left").filter(|s| s.kind == "sync" || s.kind == "sync_moves");
assert(sync_steps.len() == 3, `${sync_steps}`);
print(`handover done at t = ${time()} s`);
