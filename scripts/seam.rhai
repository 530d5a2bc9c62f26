// A welding seam on the UR5: a straight segment, a half-circle and a straight segment back,
// blended with 5 mm zones at the joints of the seam, at 50 mm/s.
use_robot("ur5");
load_points("pick_place.points.toml");
move_ptp("above_pick");
// Start 50 mm below the taught approach point, so the seam lies in a horizontal plane.
move_lin_rel(pose(0, 0, mm(50)), "tool");
reset_cycle_time();
record(true);

let p0 = tcp();
let weld = #{ speed: 0.05, zone: mm(5) };
let a = pose(mm(-100), 0, 0) * p0;         // 100 mm along −x of the base
let via = pose(mm(-150), mm(50), 0) * p0;  // half-circle of radius 50 mm around (−100, 50)
let b = pose(mm(-100), mm(100), 0) * p0;
let c = pose(0, mm(100), 0) * p0;
move_lin(a, weld);
move_circ(via, b, weld);
move_lin(c, #{ speed: 0.05 });

let samples = trajectory();
let z0 = p0.translation.z;
let worst = 0.0;
for s in samples {
    let dz = (s.tcp.translation.z - z0).abs();
    if dz > worst { worst = dz; }
}
// The seam is planar; only inside the 5 mm zones may the path leave the programmed
// segments, and never by more than the zone.
assert(worst <= mm(5), `left the seam plane by ${to_mm(worst)} mm`);
assert_near(samples[samples.len() - 1].tcp, c, 1e-9, "ends at the last seam point");
// Length by hand: 100 + π·50 + 100 mm at 50 mm/s is at least 7.14 s (blends only shorten
// the corners a little).
let length = mm(100) + PI() * mm(50) + mm(100);
assert(cycle_time() > 0.9 * length / 0.05, `cycle time ${cycle_time()} s`);
print(`seam: ${fmt(to_mm(length), 1)} mm in ${fmt(cycle_time(), 2)} s, ${samples.len()} interpolation cycles`);
