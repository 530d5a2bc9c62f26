// Palletizing: place parts on a 3 × 4 grid with 80 mm pitch, starting at the taught
// "above_place" point. Each slot is a Cartesian target in the taught configuration.
use_robot("ur5");
load_points("pick_place.points.toml");
move_ptp("home");
reset_cycle_time();

let origin = point("above_place");
let config = origin.config;
let pitch = mm(80);
let rows = 3;
let cols = 4;
let placed = 0;
for r in 0..rows {
    for c in 0..cols {
        move_ptp("above_pick", #{ zone: mm(30) });
        move_lin_rel(pose(0, 0, mm(80)), "tool", #{ speed: 0.2 });
        move_lin_rel(pose(0, 0, mm(-80)), "tool", #{ zone: mm(20) });
        // The slot: the taught place pose shifted along the base's x and y axes.
        let slot = pose(r * pitch, c * pitch, 0) * origin.pose;
        move_ptp(target(slot, config), #{ zone: mm(20) });
        move_lin_rel(pose(0, 0, mm(80)), "tool", #{ speed: 0.2 });
        let w = where();
        // At the slot, 80 mm below its approach pose: checked by hand from the grid.
        let expect = origin.pose.translation + vec3(r * pitch, c * pitch, -mm(80));
        assert_near(w.tcp.translation, expect, 1e-9, `slot ${r},${c}`);
        assert(w.config == config, `slot ${r},${c} reached in ${w.config}, taught ${config}`);
        move_lin_rel(pose(0, 0, mm(-80)), "tool", #{ zone: mm(20) });
        placed += 1;
    }
}
move_ptp("home");
assert(placed == rows * cols);
print(`palletizing: ${placed} parts in ${fmt(cycle_time(), 2)} s`);
