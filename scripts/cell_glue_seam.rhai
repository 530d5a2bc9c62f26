// Example and exercise: a glue seam with path triggers (KRL TRIGGER WHEN DISTANCE, RAPID
// TriggIO). The glue gun opens 10 mm after the start of a 200 mm LIN and closes 10 mm
// before its end; both switch within one interpolation cycle of the place on the path.
use_robot("ur5");
declare_signal("glue", "do");
move_joints([0.0, deg(-90), deg(90), deg(-90), deg(-90), 0.0]);
let start = tcp();
let end = pose(mm(-200), 0, 0) * start;           // 200 mm along −x of the base
let t0 = time();
record(true);
move_lin(end, #{ speed: 0.1, accel: 1.0, triggers: [
    #{ distance: mm(10), from: "start", set: "glue", value: true },
    #{ distance: mm(10), from: "end", set: "glue", value: false },
] });
let log = io_log();
assert(log.len() == 2, `${log}`);
assert(log[0].value == true && log[1].value == false, `${log}`);
assert(log[0].line == 11 && log[0].who == "ur5", `${log[0]}`);

// By hand (lecture, trapezoidal profile): v = 0.1 m/s, a = 1.0 m/s² accelerates over
// v²/(2a) = 5 mm, so 10 mm from the start is reached at t = v/(2a) + 0.01/v = 0.15 s, and
// 10 mm before the end of the L = 200 mm line at T − 0.15 s with T = L/v + v/a = 2.1 s.
let dt = 0.004;
let on = log[0].t - t0;
let off = log[1].t - t0;
print(`glue on after ${on} s, off after ${off} s`);
assert(on >= 0.15 - 1e-9 && on <= 0.15 + dt + 1e-9, `on at ${on} s`);
assert(off >= 2.1 - 0.15 - 1e-9 && off <= 2.1 - 0.15 + dt + 1e-9, `off at ${off} s`);

// And from the recorded path: where the TCP was when the glue switched.
let along = |s| (s.tcp.translation - start.translation).norm();
for s in trajectory() {
    if (s.t - log[0].t).abs() < 1e-9 {
        assert(along.call(s) >= mm(10) && along.call(s) < mm(10) + 0.1 * dt, `on at ${to_mm(along.call(s))} mm`);
    }
    if (s.t - log[1].t).abs() < 1e-9 {
        let left = mm(200) - along.call(s);
        assert(left <= mm(10) && left > mm(10) - 0.1 * dt, `off ${to_mm(left)} mm before the end`);
    }
}

// The executed program keeps the move with its triggers, resolved.
let p = program_of("ur5");
assert(p[p.len() - 1].kind == "move" && p[p.len() - 1].triggers == 2, `${p}`);
print("glue seam: the glue switched 10 mm after the start and 10 mm before the end");
