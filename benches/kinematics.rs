//! Kinematics benchmarks, in one run:
//!
//! * FK: robosim's TCP-only `tcp_pose` and all-frames `forward_kinematics` for the UR5 and
//!   the Panda, against the yardsticks, each robot's chain written out by hand as fast as we
//!   could (`Ur5ByHand`, `PandaByHand`; they must agree with robosim to 1e-12), and against
//!   the `k` crate's FK of the same chains. Targets (issue 18): `tcp_pose` ≤ 1.15× the
//!   yardstick, all frames ≤ 1.3×. These cycle through 64 in-limit configurations
//!   (fixed-seed LCG). Before criterion's figures, an interleaved pass (15 rounds over 1000
//!   configurations, every case in turn) prints each FK, Jacobian and IK figure as a ratio
//!   against the yardstick and against k measured side by side.
//! * IK: closed form (UR5, Denso: every solution, and only the one nearest the robot's
//!   default configuration over all 2π-equivalents), numeric from a fixed seed (UR5 `home`, Panda `ready`) and
//!   the peer, the `k` crate's `JacobianIkSolver`, on the same chains and the same targets:
//!   FK of 1000 random in-limit configurations (fixed seed). Outside the timed loops the setup
//!   prints to stderr each numeric solver's success rate (position error < 0.1 mm,
//!   orientation error < 1 mrad and every joint inside its limits, checked here with
//!   robosim's FK, not the solver's own flag) and its median time per solve.
//! * Jacobian: the 6×n base-frame Jacobian, UR5 and Panda (and k's, in the interleaved pass).
//!
//! Run: `cargo bench --bench kinematics -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use k::prelude::*;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robosim::kinematics::ik::{
    ik_numeric, AnalyticIk, Expand, IkSolution, NumericIkData, NumericIkOptions,
};
use robosim::kinematics::{
    forward_kinematics, jacobian, tcp_pose, FkData, JacobianData, JacobianFrame,
};
use robosim::math::{quat_from_rotation, Pose};
use robosim::model::{load_robot, Motion, RobotModel};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const N_CONFIGS: usize = 64;

fn robot(name: &str) -> RobotModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("robots/{name}.toml"));
    load_robot(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A tiny linear congruential generator (Knuth's MMIX constants): reproducible, no dependency.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `N_CONFIGS` configurations uniform within the model's joint limits.
fn configurations(model: &RobotModel, seed: u64) -> Vec<Vec<f64>> {
    configurations_n(model, seed, N_CONFIGS)
}

/// `n` configurations uniform within the model's joint limits.
fn configurations_n(model: &RobotModel, seed: u64, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Lcg(seed);
    (0..n)
        .map(|_| {
            model
                .joints
                .iter()
                .map(|j| j.limits.min + rng.unit() * (j.limits.max - j.limits.min))
                .collect()
        })
        .collect()
}

type V3 = Vector3<f64>;

/// `R · Rz(θ)` on the columns `x`, `y` (`z` is unchanged), given `(sin θ, cos θ)`.
#[inline(always)]
fn turn(x: V3, y: V3, (s, c): (f64, f64)) -> (V3, V3) {
    (x * c + y * s, y * c - x * s)
}

#[inline(always)]
fn pose_from_columns(x: V3, y: V3, z: V3, t: V3) -> Pose {
    robosim::math::pose_from_parts(
        nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z])),
        t,
    )
}

/// The yardstick: the UR5 written out by hand from UR's standard DH numbers (metres),
/// T = Π_i Rz(q_i) · Tz(d_i) · Tx(a_i) · Rx(α_i), as fast as we could make it: all six
/// `sin_cos` first (no call between the column updates), the first joint from the identity
/// written down, each `Rz` a mix of two columns, each translation one column times its one
/// non-zero length, and `Rx(±90°)` a renaming of columns (no arithmetic). It is faster than
/// an `Isometry3` product with `UnitQuaternion` joint rotations and precomputed link
/// transforms ([`Ur5Quaternion`]), the floor issue 18 measured.
struct Ur5ByHand;

impl Ur5ByHand {
    const D1: f64 = 0.089159;
    const A2: f64 = -0.425;
    const A3: f64 = -0.39225;
    const D4: f64 = 0.10915;
    const D5: f64 = 0.09465;
    const D6: f64 = 0.0823;

    #[inline(never)]
    fn tcp(&self, q: &[f64]) -> Pose {
        let q: &[f64; 6] = q.try_into().expect("6 joint values");
        let sc = q.map(f64::sin_cos);
        // Joint 1 from the identity: Rz(q1), Tz(d1), then Rx(90°): y ← z, z ← −y.
        let (s, c) = sc[0];
        let x = V3::new(c, s, 0.0);
        let y = V3::new(0.0, 0.0, 1.0);
        let z = V3::new(s, -c, 0.0);
        let mut t = V3::new(0.0, 0.0, Self::D1);
        // Joints 2 and 3: Rz, Tx(a).
        let (x, y) = turn(x, y, sc[1]);
        t += x * Self::A2;
        let (x, y) = turn(x, y, sc[2]);
        t += x * Self::A3;
        // Joint 4: Rz, Tz(d4), Rx(90°).
        let (x, y) = turn(x, y, sc[3]);
        t += z * Self::D4;
        let (y, z) = (z, -y);
        // Joint 5: Rz, Tz(d5), Rx(−90°): y ← −z, z ← y.
        let (x, y) = turn(x, y, sc[4]);
        t += z * Self::D5;
        let (y, z) = (-z, y);
        // Joint 6: Rz, Tz(d6).
        let (x, y) = turn(x, y, sc[5]);
        t += z * Self::D6;
        pose_from_columns(x, y, z, t)
    }
}

/// The Panda with the Franka Hand written out by hand in the same style, from Franka's
/// modified DH table: T = Π_i Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(q_i) · Tz(d_i) · Tz(0.107)
/// (flange) · Tz(0.1034) · Rz(−45°) (hand TCP); every α is 0 or ±90°, so each `Rx` is a
/// renaming.
struct PandaByHand;

impl PandaByHand {
    #[inline(never)]
    fn tcp(&self, q: &[f64]) -> Pose {
        let q: &[f64; 7] = q.try_into().expect("7 joint values");
        let sc = q.map(f64::sin_cos);
        // Joint 1 from the identity: Rz(q1), Tz(0.333).
        let (s, c) = sc[0];
        let (x, y, z) = (V3::new(c, s, 0.0), V3::new(-s, c, 0.0), V3::z());
        let mut t = V3::new(0.0, 0.0, 0.333);
        // Joint 2: Rx(−90°) (y ← −z, z ← y), Rz.
        let (y, z) = (-z, y);
        let (x, y) = turn(x, y, sc[1]);
        // Joint 3: Rx(90°) (y ← z, z ← −y), Rz, Tz(0.316).
        let (y, z) = (z, -y);
        let (x, y) = turn(x, y, sc[2]);
        t += z * 0.316;
        // Joint 4: Rx(90°), Tx(0.0825), Rz.
        let (y, z) = (z, -y);
        t += x * 0.0825;
        let (x, y) = turn(x, y, sc[3]);
        // Joint 5: Rx(−90°), Tx(−0.0825), Rz, Tz(0.384).
        let (y, z) = (-z, y);
        t += x * -0.0825;
        let (x, y) = turn(x, y, sc[4]);
        t += z * 0.384;
        // Joint 6: Rx(90°), Rz.
        let (y, z) = (z, -y);
        let (x, y) = turn(x, y, sc[5]);
        // Joint 7: Rx(90°), Tx(0.088), Rz.
        let (y, z) = (z, -y);
        t += x * 0.088;
        let (x, y) = turn(x, y, sc[6]);
        // Flange Tz(0.107), hand Tz(0.1034) · Rz(−45°).
        t += z * (0.107 + 0.1034);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let (x, y) = turn(x, y, (-h, h));
        pose_from_columns(x, y, z, t)
    }
}

/// The floor issue 18 measured: the UR5 as an `Isometry3` product with `UnitQuaternion`
/// joint rotations about z and precomputed constant link transforms (for the record; the
/// yardstick is [`Ur5ByHand`]).
struct Ur5Quaternion {
    links: [Isometry3<f64>; 6],
}

impl Ur5Quaternion {
    fn new() -> Ur5Quaternion {
        let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
        let a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
        let h = std::f64::consts::FRAC_PI_2;
        let alpha = [h, 0.0, 0.0, h, -h, 0.0];
        let links = std::array::from_fn(|i| {
            Isometry3::from_parts(
                Translation3::new(a[i], 0.0, d[i]),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha[i]),
            )
        });
        Ur5Quaternion { links }
    }

    #[inline(never)]
    fn tcp(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (link, &qi) in self.links.iter().zip(q) {
            t = t * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), qi) * link;
        }
        t
    }
}

/// The largest element difference of two poses' homogeneous matrices.
fn gap(a: &nalgebra::Matrix4<f64>, b: &nalgebra::Matrix4<f64>) -> f64 {
    (a - b).abs().max()
}

/// Asserts that a hand-written chain computes what robosim computes, to 1e-12.
fn check_by_hand(model: &RobotModel, qs: &[Vec<f64>], by_hand: impl Fn(&[f64]) -> Pose) {
    for q in qs {
        let ours = tcp_pose(model, q).expect("joint count").to_homogeneous();
        let theirs = by_hand(q).to_homogeneous();
        let d = gap(&ours, &theirs);
        assert!(
            d < 1e-12,
            "hand-written {} differs from robosim by {d:e} at {q:?}",
            model.name
        );
    }
}

/// k's forward kinematics to the TCP (`end_transform`, after setting the joints).
fn k_tcp(arm: &k::SerialChain<f64>, q: &[f64]) -> k::Isometry3<f64> {
    arm.set_joint_positions_unchecked(q);
    arm.end_transform()
}

/// k's forward kinematics of every frame (`update_transforms`).
fn k_all(arm: &k::SerialChain<f64>, q: &[f64]) -> Vec<k::Isometry3<f64>> {
    arm.set_joint_positions_unchecked(q);
    arm.update_transforms()
}

/// Median of the values.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times `f` over all inputs `reps` times: nanoseconds per call.
fn per_call<T>(inputs: &[T], reps: usize, mut f: impl FnMut(&T)) -> f64 {
    let start = Instant::now();
    for _ in 0..reps {
        for x in inputs {
            f(black_box(x));
        }
    }
    start.elapsed().as_secs_f64() * 1e9 / (reps * inputs.len()) as f64
}

/// The figures of issue 18 side by side, measured in interleaved rounds (every case once per
/// round, in turn), so that a drift in the machine's speed moves them all alike. Each ratio
/// is the median of the per-round ratios. Printed to stderr before criterion's figures.
fn interleaved_ratios(ur5: &RobotModel, panda: &RobotModel) {
    const ROUNDS: usize = 15;
    const CONFIGS: usize = 1000;
    const REPS: usize = 10;
    let ur5_qs = configurations_n(ur5, 0x5eed_1005, CONFIGS);
    let panda_qs = configurations_n(panda, 0x5eed_1007, CONFIGS);
    let ur5_targets: Vec<Pose> = ur5_qs.iter().map(|q| tcp_pose(ur5, q).unwrap()).collect();
    let (ur5_k, panda_k) = (k_chain(ur5), k_chain(panda));
    let quaternion = Ur5Quaternion::new();
    let ik = AnalyticIk::new(ur5).expect("closed form");
    let mut ik_out = Vec::with_capacity(64);
    let mut ur5_fk = FkData::new(ur5);
    let mut panda_fk = FkData::new(panda);
    let mut ur5_jac = JacobianData::new(ur5);
    let mut panda_jac = JacobianData::new(panda);

    let names = [
        "fk_tcp/ur5_by_hand (yardstick)",
        "fk_tcp/ur5_quaternion",
        "fk_tcp/ur5",
        "fk_tcp/ur5_k",
        "fk_all/ur5",
        "fk_all/ur5_k",
        "fk_tcp/panda_by_hand (yardstick)",
        "fk_tcp/panda",
        "fk_tcp/panda_k",
        "fk_all/panda",
        "fk_all/panda_k",
        "jacobian/ur5",
        "jacobian/ur5_k",
        "jacobian/panda",
        "jacobian/panda_k",
        "ik_analytic/ur5 (every solution)",
    ];
    let mut t: Vec<Vec<f64>> = vec![Vec::with_capacity(ROUNDS); names.len()];
    for _ in 0..ROUNDS {
        let q5 = &ur5_qs;
        let q7 = &panda_qs;
        t[0].push(per_call(q5, REPS, |q| {
            black_box(Ur5ByHand.tcp(q));
        }));
        t[1].push(per_call(q5, REPS, |q| {
            black_box(quaternion.tcp(q));
        }));
        t[2].push(per_call(q5, REPS, |q| {
            let _ = black_box(tcp_pose(ur5, q));
        }));
        t[3].push(per_call(q5, REPS, |q| {
            black_box(k_tcp(&ur5_k, q));
        }));
        t[4].push(per_call(q5, REPS, |q| {
            let _ = black_box(forward_kinematics(ur5, &mut ur5_fk, q));
            black_box(&ur5_fk);
        }));
        t[5].push(per_call(q5, REPS, |q| {
            black_box(k_all(&ur5_k, q));
        }));
        t[6].push(per_call(q7, REPS, |q| {
            black_box(PandaByHand.tcp(q));
        }));
        t[7].push(per_call(q7, REPS, |q| {
            let _ = black_box(tcp_pose(panda, q));
        }));
        t[8].push(per_call(q7, REPS, |q| {
            black_box(k_tcp(&panda_k, q));
        }));
        t[9].push(per_call(q7, REPS, |q| {
            let _ = black_box(forward_kinematics(panda, &mut panda_fk, q));
            black_box(&panda_fk);
        }));
        t[10].push(per_call(q7, REPS, |q| {
            black_box(k_all(&panda_k, q));
        }));
        t[11].push(per_call(q5, REPS, |q| {
            let _ = black_box(jacobian(ur5, &mut ur5_jac, q, JacobianFrame::Base));
            black_box(&ur5_jac.j);
        }));
        t[12].push(per_call(q5, REPS, |q| {
            ur5_k.set_joint_positions_unchecked(q);
            black_box(k::jacobian(&ur5_k));
        }));
        t[13].push(per_call(q7, REPS, |q| {
            let _ = black_box(jacobian(panda, &mut panda_jac, q, JacobianFrame::Base));
            black_box(&panda_jac.j);
        }));
        t[14].push(per_call(q7, REPS, |q| {
            panda_k.set_joint_positions_unchecked(q);
            black_box(k::jacobian(&panda_k));
        }));
        t[15].push(per_call(&ur5_targets, REPS, |p| {
            let _ = black_box(ik.solve(ur5, p, Expand::OnePerBranch, &mut ik_out));
            black_box(&ik_out);
        }));
    }
    // Per case: the yardstick (same robot's hand-written TCP product) and k's same operation.
    let yard = |i: usize| {
        if (6..=10).contains(&i) || i == 13 || i == 14 {
            6
        } else {
            0
        }
    };
    let peer = |i: usize| -> Option<usize> {
        match i {
            2 => Some(3),
            4 => Some(5),
            7 => Some(8),
            9 => Some(10),
            11 => Some(12),
            13 => Some(14),
            _ => None,
        }
    };
    let ratio = |a: usize, b: usize| median((0..ROUNDS).map(|r| t[a][r] / t[b][r]).collect());
    eprintln!(
        "\ninterleaved: {ROUNDS} rounds × {CONFIGS} in-limit configurations × {REPS}; median ns \
         per call; ratios are medians of per-round ratios"
    );
    eprintln!(
        "{:34} {:>9} {:>13} {:>9}",
        "case", "ns", "/ yardstick", "/ k"
    );
    for (i, name) in names.iter().enumerate() {
        let ns = median(t[i].clone());
        let vs_k = peer(i).map_or("".to_string(), |k| format!("{:.3}", ratio(i, k)));
        eprintln!("{name:34} {ns:9.1} {:>13.3} {vs_k:>9}", ratio(i, yard(i)));
    }
    eprintln!();
}

fn bench_fk(c: &mut Criterion) {
    let ur5 = robot("ur5");
    let panda = robot("panda");
    let ur5_qs = configurations(&ur5, 0x5eed_0005);
    let panda_qs = configurations(&panda, 0x5eed_0007);
    let quaternion = Ur5Quaternion::new();

    // The yardsticks must compute the same thing; so must k.
    check_by_hand(&ur5, &ur5_qs, |q| Ur5ByHand.tcp(q));
    check_by_hand(&panda, &panda_qs, |q| PandaByHand.tcp(q));
    check_by_hand(&ur5, &ur5_qs, |q| {
        let p = quaternion.tcp(q);
        robosim::math::pose_from_parts(p.rotation.to_rotation_matrix(), p.translation.vector)
    });
    let (ur5_k, panda_k) = (k_chain(&ur5), k_chain(&panda));
    check_k_fk(&ur5, &ur5_k);
    check_k_fk(&panda, &panda_k);

    interleaved_ratios(&ur5, &panda);

    let mut group = c.benchmark_group("fk_tcp");
    let mut i = 0;
    group.bench_function("ur5_by_hand", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            Ur5ByHand.tcp(black_box(&ur5_qs[i]))
        })
    });
    group.bench_function("ur5", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            tcp_pose(black_box(&ur5), black_box(&ur5_qs[i]))
        })
    });
    group.bench_function("ur5_k", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            k_tcp(&ur5_k, black_box(&ur5_qs[i]))
        })
    });
    group.bench_function("panda_by_hand", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            PandaByHand.tcp(black_box(&panda_qs[i]))
        })
    });
    group.bench_function("panda", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            tcp_pose(black_box(&panda), black_box(&panda_qs[i]))
        })
    });
    group.bench_function("panda_k", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            k_tcp(&panda_k, black_box(&panda_qs[i]))
        })
    });
    group.finish();

    let mut group = c.benchmark_group("fk_all");
    let mut data = FkData::new(&ur5);
    group.bench_function("ur5", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            let r = forward_kinematics(black_box(&ur5), &mut data, black_box(&ur5_qs[i]));
            black_box(&data);
            r
        })
    });
    group.bench_function("ur5_k", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            k_all(&ur5_k, black_box(&ur5_qs[i]))
        })
    });
    let mut data = FkData::new(&panda);
    group.bench_function("panda", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            let r = forward_kinematics(black_box(&panda), &mut data, black_box(&panda_qs[i]));
            black_box(&data);
            r
        })
    });
    group.bench_function("panda_k", |b| {
        b.iter(|| {
            i = (i + 1) % N_CONFIGS;
            k_all(&panda_k, black_box(&panda_qs[i]))
        })
    });
    group.finish();
}

/// Targets per robot for the IK benchmarks and the success statistics.
const N_TARGETS: usize = 1000;
/// Success criteria of a numeric solve, checked with robosim's FK.
const MAX_POSITION_ERROR: f64 = 1e-4; // m
const MAX_ORIENTATION_ERROR: f64 = 1e-3; // rad

/// Reachable targets: the TCP poses of `N_TARGETS` random in-limit configurations.
fn targets(model: &RobotModel, seed: u64) -> Vec<Pose> {
    configurations_n(model, seed, N_TARGETS)
        .iter()
        .map(|q| tcp_pose(model, q).expect("joint count"))
        .collect()
}

/// Whether `q` reaches `target` within the success criteria and lies inside the limits.
fn reaches(model: &RobotModel, q: &[f64], target: &Pose) -> bool {
    let Ok(tcp) = tcp_pose(model, q) else {
        return false;
    };
    let dp = (tcp.translation.vector - target.translation.vector).norm();
    // The angle of Rᵀ_target R_tcp from atan2(sin, cos): nalgebra's `angle()` takes acos of
    // the trace, which is NaN when rounding pushes the trace past 3.
    let m = (target.rotation.inverse() * tcp.rotation).into_inner();
    let sin = 0.5
        * nalgebra::Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        )
        .norm();
    let dr = sin.atan2(0.5 * (m.trace() - 1.0));
    dp < MAX_POSITION_ERROR && dr < MAX_ORIENTATION_ERROR && model.check_limits(q).is_ok()
}

/// Solves every target once with `solve` (which returns the joints it ends at), timing each
/// solve; prints the success rate and the median time per solve to stderr.
fn report(
    what: &str,
    model: &RobotModel,
    targets: &[Pose],
    mut solve: impl FnMut(&Pose) -> Vec<f64>,
) {
    let mut times = Vec::with_capacity(targets.len());
    let mut ok = 0;
    for t in targets {
        let start = Instant::now();
        let q = solve(t);
        times.push(start.elapsed().as_secs_f64());
        ok += reaches(model, &q, t) as usize;
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    eprintln!(
        "{what}: success {ok}/{} = {:.1} % (pos < 0.1 mm, rot < 1 mrad, within limits), median {:.2} µs per solve",
        targets.len(),
        100.0 * ok as f64 / targets.len() as f64,
        median * 1e6
    );
}

/// A robosim pose as an isometry of the nalgebra version `k` uses.
fn to_k(p: &Pose) -> k::Isometry3<f64> {
    let q = quat_from_rotation(&p.rotation);
    let t = p.translation.vector;
    k::Isometry3::from_parts(
        k::Translation3::new(t.x, t.y, t.z),
        k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q.w, q.i, q.j, q.k)),
    )
}

/// The same chain as `model`, built in `k`: node i's origin is the previous row's constant
/// transform (the base for node 1) times the joint's offset motion, the joint moves about or
/// along the row's axis within the model's limits, and a fixed end node carries the last
/// row's transform and the tool.
fn k_chain(model: &RobotModel) -> k::SerialChain<f64> {
    let mut origin = model.base;
    // A k node holds its parent weakly: keep every node alive until the chain holds them.
    let mut nodes: Vec<k::Node<f64>> = Vec::new();
    for j in &model.joints {
        let axis = match j.motion.axis().index() {
            0 => k::Vector3::x_axis(),
            1 => k::Vector3::y_axis(),
            _ => k::Vector3::z_axis(),
        };
        let joint_type = match j.motion {
            Motion::Revolute(_) => k::JointType::Rotational { axis },
            Motion::Prismatic(_) => k::JointType::Linear { axis },
        };
        let node = k::NodeBuilder::new()
            .name(&j.name)
            .origin(to_k(&(origin * j.motion.transform(j.offset))))
            .joint_type(joint_type)
            .limits(Some(k::joint::Range::new(j.limits.min, j.limits.max)))
            .into_node();
        if let Some(p) = nodes.last() {
            node.set_parent(p);
        }
        nodes.push(node);
        origin = j.after;
    }
    let end = k::NodeBuilder::new()
        .name("tcp")
        .origin(to_k(&(origin * model.tool)))
        .joint_type(k::JointType::Fixed)
        .into_node();
    if let Some(p) = nodes.last() {
        end.set_parent(p);
    }
    let arm = k::SerialChain::from_end(&end);
    assert_eq!(arm.dof(), model.dof(), "k chain of {}", model.name);
    arm
}

/// Asserts that k's FK of the chain equals robosim's at a few configurations.
fn check_k_fk(model: &RobotModel, arm: &k::SerialChain<f64>) {
    for q in configurations_n(model, 0x0c0f_fee5, 8) {
        arm.set_joint_positions(&q).expect("in-limit configuration");
        arm.update_transforms();
        let theirs = arm.end_transform().to_homogeneous();
        let ours = tcp_pose(model, &q).expect("joint count").to_homogeneous();
        let d = (0..4)
            .flat_map(|r| (0..4).map(move |c| (r, c)))
            .map(|(r, c)| (theirs[(r, c)] - ours[(r, c)]).abs())
            .fold(0.0, f64::max);
        assert!(
            d < 1e-12,
            "k's {} differs from robosim by {d:e} at {q:?}",
            model.name
        );
    }
}

/// k's Jacobian IK solver as benchmarked: tolerances 10× tighter than the success criteria
/// (so that a solve k reports as converged also counts as a success here), k's default step
/// multiplier 0.5, and 100 iterations (k has no restarts).
fn k_solver() -> k::JacobianIkSolver<f64> {
    k::JacobianIkSolver::new(
        MAX_POSITION_ERROR / 10.0,
        MAX_ORIENTATION_ERROR / 10.0,
        0.5,
        100,
    )
}

/// k: from the seed, solve; the joints it ends at (the seed again when it gives up).
fn k_solve(
    solver: &k::JacobianIkSolver<f64>,
    arm: &k::SerialChain<f64>,
    seed: &[f64],
    target: &k::Isometry3<f64>,
) -> Vec<f64> {
    arm.set_joint_positions_clamped(seed);
    arm.update_transforms();
    let _ = solver.solve(arm, target);
    arm.joint_positions()
}

fn bench_ik(c: &mut Criterion) {
    let ur5 = robot("ur5");
    let denso = robot("denso_vp6242");
    let panda = robot("panda");
    let ur5_targets = targets(&ur5, 0x1c_0005);
    let denso_targets = targets(&denso, 0x1c_6242);
    let panda_targets = targets(&panda, 0x1c_0007);

    let mut group = c.benchmark_group("ik_analytic");
    for (name, model, ts) in [
        ("ur5", &ur5, &ur5_targets),
        ("denso", &denso, &denso_targets),
    ] {
        let solver = AnalyticIk::new(model).expect("closed form");
        let mut out = Vec::with_capacity(64);
        // Every target is reachable; count those where no solution reproduces it inside
        // the limits (the generating configuration should always be among them).
        let mut missed = 0;
        for t in ts.iter() {
            solver
                .solve(model, t, Expand::OnePerBranch, &mut out)
                .expect("reachable");
            if !out.iter().any(|s| reaches(model, &s.joints, t)) {
                if missed == 0 {
                    eprintln!("ik_analytic/{name}: no in-limit solution reaches {t:?}: {out:?}");
                }
                missed += 1;
            }
        }
        eprintln!(
            "ik_analytic/{name}: {}/{N_TARGETS} targets reproduced inside the limits",
            N_TARGETS - missed
        );
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % N_TARGETS;
                let r = solver.solve(
                    black_box(model),
                    black_box(&ts[i]),
                    Expand::OnePerBranch,
                    &mut out,
                );
                black_box(&out);
                r
            })
        });
        // The peer: the same solver without the forward-kinematics certificate of each
        // solution (what `solve` cost before every answer was checked).
        let mut i = 0;
        group.bench_function(format!("{name}_unverified"), |b| {
            b.iter(|| {
                i = (i + 1) % N_TARGETS;
                let r = solver.solve_unverified(
                    black_box(model),
                    black_box(&ts[i]),
                    Expand::OnePerBranch,
                    &mut out,
                );
                black_box(&out);
                r
            })
        });
    }
    group.finish();

    // Only the solution nearest a seed (the robot's default configuration), over every
    // 2π-equivalent inside the limits: what a controller or `ik_closest` needs.
    let mut group = c.benchmark_group("ik_closest");
    for (name, model, ts) in [
        ("ur5", &ur5, &ur5_targets),
        ("denso", &denso, &denso_targets),
    ] {
        let solver = AnalyticIk::new(model).expect("closed form");
        let seed = model.default_configuration();
        let mut out = IkSolution::default();
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % N_TARGETS;
                let r = solver.solve_closest(
                    black_box(model),
                    black_box(&ts[i]),
                    black_box(&seed),
                    None,
                    &mut out,
                );
                black_box(&out);
                r
            })
        });
    }
    group.finish();

    let opts = NumericIkOptions::default();
    let ur5_seed = ur5.configuration("home").expect("ur5 home").to_vec();
    let panda_seed = panda.configuration("ready").expect("panda ready").to_vec();
    let cases = [
        ("ur5", &ur5, &ur5_targets, &ur5_seed),
        ("panda", &panda, &panda_targets, &panda_seed),
    ];

    let mut group = c.benchmark_group("ik_numeric");
    for (name, model, ts, seed) in cases {
        let mut data = NumericIkData::new(model);
        report(&format!("ik_numeric/{name} (robosim)"), model, ts, |t| {
            ik_numeric(model, &mut data, t, seed, &opts)
                .expect("joint count")
                .joints
        });
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % N_TARGETS;
                ik_numeric(black_box(model), &mut data, black_box(&ts[i]), seed, &opts)
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("ik_numeric_k");
    let solver = k_solver();
    for (name, model, ts, seed) in cases {
        let arm = k_chain(model);
        check_k_fk(model, &arm);
        let k_targets: Vec<k::Isometry3<f64>> = ts.iter().map(to_k).collect();
        let mut n = 0;
        report(
            &format!("ik_numeric_k/{name} (k {solver:?})"),
            model,
            ts,
            |_| {
                let q = k_solve(&solver, &arm, seed, &k_targets[n]);
                n += 1;
                q
            },
        );
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % N_TARGETS;
                k_solve(&solver, &arm, seed, black_box(&k_targets[i]))
            })
        });
    }
    group.finish();
}

fn bench_jacobian(c: &mut Criterion) {
    let mut group = c.benchmark_group("jacobian");
    for (name, seed) in [("ur5", 0x5eed_0005), ("panda", 0x5eed_0007)] {
        let model = robot(name);
        let qs = configurations(&model, seed);
        let mut data = JacobianData::new(&model);
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % N_CONFIGS;
                let r = jacobian(
                    black_box(&model),
                    &mut data,
                    black_box(&qs[i]),
                    JacobianFrame::Base,
                );
                black_box(&data.j);
                r
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_fk, bench_ik, bench_jacobian);
criterion_main!(benches);
