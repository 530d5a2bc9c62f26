// Exercise: a deadlock caught. Each robot waits for the other's "done" signal before it
// sets its own: every task waits and nothing in the cell can change, so the cell stops
// with an error naming each task, what it waits for and the line of its wait.
add_robot("left", "ur5", #{ base: pose(0, -0.6, 0) });
add_robot("right", "ur5", #{ base: pose(0, 0.6, 0) });
declare_signal("left_done", "do", #{ owner: "left" });
declare_signal("right_done", "do", #{ owner: "right" });
task("left", || {
    move_ptp_rel([deg(10), 0, 0, 0, 0, 0]);
    wait_in("right_done", true);            // line 10
    set_out("left_done", true);
});
task("right", || {
    wait_in("left_done", true);             // line 14
    set_out("right_done", true);
});
let msg = "";
try { run_tasks(); } catch (e) { msg = `${e}`; }
print(msg);
assert(msg.contains("deadlock"), msg);
assert(msg.contains("task left waits for signal right_done = true (it is false) (line 10)"), msg);
assert(msg.contains("task right waits for signal left_done = true (it is false) (line 14)"), msg);
// It was found as soon as left's move ended: nothing could change after that.
let moved = program_of("left")[0].duration;
assert_near(time(), moved, 1e-9, "deadlock detected when the last motion ended");

// The same with a timeout: a flag instead of an error.
let got = true;
task("left", || { got = wait_in("right_done", true, #{ timeout: 0.5, on_timeout: "flag" }); });
run_tasks();
assert(got == false, "timed out");
// And an error that says what, how long and where.
task("right", || { wait_in("left_done", true, #{ timeout: 0.25 }); });
let msg = "";
try { run_tasks(); } catch (e) { msg = `${e}`; }
print(msg);
assert(msg.contains("timed out after 0.252 s waiting for left_done = true (it is false; timeout 0.250 s, line 33)"), msg);
