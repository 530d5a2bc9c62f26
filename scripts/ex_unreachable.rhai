// Lecture 3.2.1 "existence of solutions": a target outside the reachable workspace has no IK
// solution. robosim says how far outside it is; this script computes that distance by hand
// and finds it in the message. planar_2r: l1 = 1.0 m, l2 = 0.7 m, so the reachable
// workspace is the ring 0.3 m ≤ r ≤ 1.7 m.

// x rounded to `decimals` places, as text (x ≥ 0).
fn fixed(x, decimals) {
    let scale = 1;
    for i in 0..decimals { scale *= 10; }
    let n = (x * scale).round().to_int();
    let frac = `${n % scale}`;
    while frac.len() < decimals { frac = "0" + frac; }
    `${n / scale}.${frac}`
}

// The error message of `f`, which must fail.
fn message_of(f) {
    try {
        f.call();
    } catch (e) {
        return e;
    }
    throw "expected an error";
}

let l1 = 1.0;
let l2 = 0.7;
let r = load_robot("planar_2r");

// --- beyond the outer boundary: 1.8124 m from the base at 30° ---
let d = 1.8124;
let target = pose(d * cos(deg(30)), d * sin(deg(30)), 0);
let e = message_of(|| r.ik(target));
assert(type_of(e) == "string", "the caught error is the message");
let beyond_mm = (d - (l1 + l2)) * 1000.0;
let expected = `target is ${fixed(beyond_mm, 1)} mm beyond the reach of planar_2r (max ${fixed((l1 + l2) * 1000.0, 1)} mm)`;
assert(expected == "target is 112.4 mm beyond the reach of planar_2r (max 1700.0 mm)", expected);
assert(e == expected, `message: ${e}`);
// The same error from every IK entry point with a closed form.
for f in [|| r.ik_all(target), || r.ik_closest(target, [0, 0]), || r.ik_config(target, "up")] {
    assert(message_of(f).contains(`${fixed(beyond_mm, 1)} mm beyond the reach`), "same explanation");
}
// Numeric IK does not raise: it reports the failure as data. No configuration gets closer
// than the stretched arm, so its remaining error is at least d − (l1 + l2).
let n = r.ik_numeric(target, [0.1, 0.1], #{ mask: [1, 1, 0, 0, 0, 0], restarts: 2 });
assert(!n.converged && type_of(n.reason) == "string", "no convergence, with a reason");
assert(n.reason.contains("no convergence"), n.reason);
assert(n.position_error >= d - (l1 + l2) - 1e-12, `error ${n.position_error} m below the bound`);

// --- inside the inner boundary: (0.1, 0.15) is 0.1803 m from the base, inner radius 0.3 m ---
let x = 0.1;
let y = 0.15;
let inside_mm = (abs(l1 - l2) - sqrt(x * x + y * y)) * 1000.0;
let e = message_of(|| r.ik(pose(x, y, 0)));
let expected = `target is ${fixed(inside_mm, 1)} mm inside the inner boundary of the workspace of planar_2r (min ${fixed(abs(l1 - l2) * 1000.0, 1)} mm)`;
assert(e == expected, `message: ${e}, expected ${expected}`);
assert(e.contains("119.7 mm inside"), e);

// --- a planar arm cannot leave its plane ---
let e = message_of(|| r.ik(pose(1.0, 0.5, 0.02)));
assert(e.contains("20.0 mm off the plane"), e);

// --- UR5, 3 m away ---
// Its closed form first places the wrist (axes 5/6) and then asks the 2R chain of axes 2–3
// (a2 = 425 mm, a3 = 392.25 mm) to reach it, so the "max" is a2 + a3 and the miss is at least
// the target's distance from the base minus every length of the arm (d1, a2, a3, d4, d5, d6).
let ur5 = load_robot("ur5");
let far = pose(3.0, 0.0, 0.0);
let e = message_of(|| ur5.ik(far));
let a23 = 0.425 + 0.39225;
// a2 + a3 = 817.25 mm sits on a rounding tie at one decimal: compare the number, not its digits.
assert(e.contains("beyond the reach of ur5 (max ") && e.ends_with(" mm)"), e);
let at = e.index_of("(max ") + 5;
let max_mm = e.sub_string(at, e.len() - 4 - at).parse_float();
assert(abs(max_mm - a23 * 1000.0) <= 0.05 + 1e-9, `max ${max_mm} mm vs a2 + a3 = ${a23 * 1000.0} mm`);
let start = e.index_of("target is ") + 10;
let miss_mm = e.sub_string(start, e.index_of(" mm") - start).parse_float();
let all_links = 0.089159 + 0.425 + 0.39225 + 0.10915 + 0.09465 + 0.0823;
assert(miss_mm >= (3.0 - all_links) * 1000.0, `miss ${miss_mm} mm ≥ ${(3.0 - all_links) * 1000.0} mm`);
assert(miss_mm <= 3000.0, "and less than the target's distance");
// ik_closest raises it too (the UR5 has a closed form, so no numeric fallback).
assert(message_of(|| ur5.ik_closest(far, ur5.config("home"))).contains("beyond the reach of ur5"));

print(`planar_2r at 1.8124 m: ${message_of(|| r.ik(target))}`);
print(`ur5 at 3 m: ${e}`);
print("ex_unreachable: ok");
