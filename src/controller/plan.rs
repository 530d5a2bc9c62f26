//! Planning and executing moves: PTP, LIN, CIRC, relative moves and zone blending.
//!
//! A move is planned into one joint vector per interpolation cycle before anything moves;
//! every cycle is checked (limits, joint speeds, singularities, configuration). If cycle k
//! fails, cycles before k are executed and the robot stops there: the last valid state.
//!
//! PTP needs no per-cycle checks beyond its endpoints: every joint runs `q0 + d·s(t)` on one
//! synchronised profile whose speed and acceleration stay inside every joint's limits, and
//! a linear interpolation between two in-limit values stays in limits.

use super::{
    Controller, ControllerError, Event, MoveOptions, MoveReport, MoveSpec, Origin, PathPoint,
    PathTrigger, RelFrame, Target, TriggerAt,
};
use crate::kinematics::ik::{
    ik_numeric, Config, Expand, IkSolution, NumericIkData, NumericIkOptions,
};
use crate::kinematics::singularity::singularities;
use crate::kinematics::{jacobian, JacobianData, JacobianFrame};
use crate::math::{pose_from_parts, wrap_angle, Pose, Real, Vec3, PI};
use crate::motion::{path_limits, synchronized, CircPath, LinPath, Profile, ProfileKind};

/// How close to a singularity (its measure) a failing Cartesian cycle is attributed to it.
pub const SINGULARITY_WARNING: Real = 0.1;

/// A move that ended early in its zone: the rest of it waits for the next move to be
/// superposed on (or is run to its end by `flush`).
#[derive(Clone)]
pub(super) struct Pending {
    command: &'static str,
    /// Where the command was given (for its `MoveFinished`).
    origin: Option<Origin>,
    /// Remaining joint vectors, `n` per cycle.
    tail: Vec<Real>,
    /// Their velocities and accelerations (`n` per cycle each; empty: backward differences).
    tail_rates: Rates,
    /// The move's target joints (the corner).
    corner: Vec<Real>,
    /// The TCP target position (world) and zone radius, for the containment check.
    corner_tcp: Vec3,
    zone: Real,
    report: MoveReport,
    /// Path triggers still to fire: (index into `tail`, id).
    triggers: Vec<(usize, u32)>,
}

/// A planned move: joint vectors per cycle, the valid prefix if a cycle failed.
struct Planned {
    command: &'static str,
    samples: Vec<Real>,
    /// The exact velocities and accelerations at the samples (see [`Rates`]).
    rates: Rates,
    profile_duration: Real,
    failure: Option<ControllerError>,
    goal: Vec<Real>,
    zone: Option<Real>,
    /// The TCP target position in the world (for zones).
    goal_tcp: Vec3,
    /// TCP path length (m) for clipping the zone.
    length: Real,
    description: String,
    /// Resolved programmed speed and acceleration (PTP: fractions; LIN/CIRC: m/s, m/s²).
    speed: Real,
    acceleration: Real,
    profile: ProfileKind,
    /// CIRC: the via point's TCP in the world.
    via: Option<Pose>,
    /// The least duration and the path triggers asked for.
    duration: Option<Real>,
    triggers: Vec<PathTrigger>,
}

/// The joint velocities and accelerations of planned cycles, `n` per cycle each, as the
/// motion's profile gives them at the cycle's time (not differences of neighbouring cycles,
/// which lag half a cycle). Empty when not computed: then [`Controller::emit`] falls back to
/// backward differences. PTP rates are always computed (the profile's closed form, cheap);
/// LIN and CIRC rates need three Jacobians a cycle and are computed only when something
/// observes the cycles (an observer or the in-memory recording).
#[derive(Debug, Clone, Default)]
pub(super) struct Rates {
    pub qd: Vec<Real>,
    pub qdd: Vec<Real>,
}

impl Rates {
    fn truncate(&mut self, len: usize) {
        self.qd.truncate(len);
        self.qdd.truncate(len);
    }

    /// Cycle `c`'s velocities and accelerations, if computed.
    pub(super) fn at(&self, c: usize, n: usize) -> Option<(&[Real], &[Real])> {
        let r = c * n..(c + 1) * n;
        Some((self.qd.get(r.clone())?, self.qdd.get(r)?))
    }
}

/// Distance between joint vectors with revolute differences wrapped to (−π, π].
pub(super) fn wrapped_distance(a: &[Real], b: &[Real]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap_angle(x - y).powi(2))
        .sum()
}

fn same_branch(a: &Config, b: &Config) -> bool {
    a.shoulder == b.shoulder && a.elbow == b.elbow && a.wrist == b.wrist
}

impl Controller {
    fn n(&self) -> usize {
        self.model.dof()
    }

    /// Joints the next move starts from: the pending move's target, else the current joints.
    fn start_joints(&self) -> Vec<Real> {
        match &self.pending {
            Some(p) => p.corner.clone(),
            None => self.q.clone(),
        }
    }

    fn check_zone(&self, command: &'static str, opts: &MoveOptions) -> Result<(), ControllerError> {
        if let Some(z) = opts.zone {
            if !(z.is_finite() && z >= 0.0) {
                return Err(ControllerError::InvalidZone {
                    command,
                    zone: format!("{z} m"),
                    reason: "a zone radius must be a non-negative distance in metres".into(),
                });
            }
        }
        if let Some(t) = opts.duration {
            if !(t.is_finite() && (0.0..=3600.0).contains(&t)) {
                return Err(super::invalid(
                    command,
                    format!("duration must be between 0 and 3600 s, got {t} s"),
                ));
            }
        }
        for t in &opts.triggers {
            let (what, v, ok) = match t.at {
                TriggerAt::DistanceFromStart(d) | TriggerAt::DistanceFromEnd(d) => {
                    ("distance (m)", d, d.is_finite() && d >= 0.0)
                }
                TriggerAt::Fraction(f) => ("path fraction", f, (0.0..=1.0).contains(&f)),
                TriggerAt::TimeFromStart(s) | TriggerAt::TimeFromEnd(s) => {
                    ("time (s)", s, s.is_finite() && s >= 0.0)
                }
            };
            if !ok {
                return Err(super::invalid(
                    command,
                    format!("a path trigger's {what} must be a non-negative number (a fraction in [0, 1]), got {v}"),
                ));
            }
        }
        for (what, v) in [("speed", opts.speed), ("acceleration", opts.acceleration)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(super::invalid(
                        command,
                        format!("{what} must be a positive number, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }

    fn kind(&self, opts: &MoveOptions) -> ProfileKind {
        opts.profile.unwrap_or(self.speeds.profile)
    }

    /// Model-TCP world pose for an active-TCP target given in the base frame.
    fn model_target(&self, base_from_tcp: &Pose) -> Pose {
        self.base * base_from_tcp * self.tool_correction.inverse()
    }

    /// Joint-space PTP: all joints on one synchronised profile.
    pub fn move_ptp(
        &mut self,
        target: &Target,
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        let command = "move_ptp";
        self.check_zone(command, opts)?;
        self.check_motion_limits(command)?;
        let start = self.start_joints();
        let goal = match target {
            Target::Joints(q) => {
                self.note_joint_target(command, q);
                q.clone()
            }
            Target::Pose { pose, config } => {
                self.choose_solution(command, &start, pose, config.as_ref())?
            }
        };
        let planned = self.plan_ptp(command, &start, &goal, opts)?;
        self.execute(planned)
    }

    /// Absolute joint target (`move_joints(q)`): a PTP.
    pub fn move_joints(
        &mut self,
        q: &[Real],
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        let mark = self.note_mark();
        let r = self.move_ptp(&Target::Joints(q.to_vec()), opts);
        self.relabel_notes(mark, "move_joints");
        r.map_err(|e| e.in_command("move_joints"))
    }

    /// Relative joint move: PTP by `dq` from the current joints.
    pub fn move_ptp_rel(
        &mut self,
        dq: &[Real],
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        if dq.len() != self.n() {
            return Err(super::invalid(
                "move_ptp_rel",
                format!("{} joint offsets for {} joints", dq.len(), self.n()),
            ));
        }
        let goal: Vec<Real> = self
            .start_joints()
            .iter()
            .zip(dq)
            .map(|(a, b)| a + b)
            .collect();
        let mark = self.note_mark();
        let r = self.move_ptp(&Target::Joints(goal), opts);
        self.relabel_notes(mark, "move_ptp_rel");
        r.map_err(|e| e.in_command("move_ptp_rel"))
    }

    /// Straight-line TCP motion.
    pub fn move_lin(
        &mut self,
        target: &Target,
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        let command = "move_lin";
        self.check_zone(command, opts)?;
        self.check_motion_limits(command)?;
        let start = self.start_joints();
        let (end_world, wanted) = self.cartesian_goal(command, target)?;
        let start_world = self.world_tcp_of(&start)?;
        let path = LinPath::new(start_world, end_world);
        let planned = self.plan_cartesian(command, &start, Path::Lin(path), wanted, opts)?;
        self.execute(planned)
    }

    /// Relative LIN: an offset in the base or the tool frame.
    pub fn move_lin_rel(
        &mut self,
        offset: &Pose,
        frame: RelFrame,
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        let start = self.start_joints();
        let t0 = self.tcp_of(&start)?;
        let target = match frame {
            RelFrame::Tool => t0 * offset,
            RelFrame::Base => pose_from_parts(
                offset.rotation * t0.rotation,
                t0.translation.vector + offset.translation.vector,
            ),
        };
        self.move_lin(
            &Target::Pose {
                pose: target,
                config: None,
            },
            opts,
        )
        .map_err(|e| e.in_command("move_lin_rel"))
    }

    /// Circular arc from the current TCP through `via` (its position) to `target`.
    pub fn move_circ(
        &mut self,
        via: &Target,
        target: &Target,
        opts: &MoveOptions,
    ) -> Result<MoveReport, ControllerError> {
        let command = "move_circ";
        self.check_zone(command, opts)?;
        self.check_motion_limits(command)?;
        let start = self.start_joints();
        let (via_world, _) = self.cartesian_goal(command, via)?;
        let (end_world, wanted) = self.cartesian_goal(command, target)?;
        let start_world = self.world_tcp_of(&start)?;
        let path = CircPath::through(start_world, via_world.translation.vector, end_world)
            .map_err(|source| ControllerError::Motion { command, source })?;
        let mut planned = self.plan_cartesian(command, &start, Path::Circ(path), wanted, opts)?;
        planned.via = Some(via_world);
        self.execute(planned)
    }

    /// Active-TCP world pose of a Cartesian move's target, and the configuration asked for.
    fn cartesian_goal(
        &mut self,
        command: &'static str,
        target: &Target,
    ) -> Result<(Pose, Option<Config>), ControllerError> {
        match target {
            Target::Joints(q) => {
                self.note_joint_target(command, q);
                let q = q.clone();
                let pose = self.world_tcp_of(&q)?;
                let config = if self.ik.is_some() {
                    Some(self.config_of(&q))
                } else {
                    None
                };
                Ok((pose, config))
            }
            Target::Pose { pose, config } => Ok((self.base * pose, config.clone())),
        }
    }

    /// PTP to a Cartesian target: every IK solution inside the limits, matching the asked
    /// configuration, closest to `start`.
    fn choose_solution(
        &mut self,
        command: &'static str,
        start: &[Real],
        base_from_tcp: &Pose,
        config: Option<&Config>,
    ) -> Result<Vec<Real>, ControllerError> {
        let target = self.model_target(base_from_tcp);
        let Some(ik) = &self.ik else {
            let mut data = NumericIkData::new(&self.model);
            let r = ik_numeric(
                &self.model,
                &mut data,
                &target,
                start,
                &NumericIkOptions::default(),
            )?;
            return if r.converged {
                Ok(r.joints)
            } else {
                Err(ControllerError::PathLost {
                    command,
                    reason: r.reason.unwrap_or_default(),
                    at: PathPoint {
                        fraction: 1.0,
                        time: 0.0,
                    },
                })
            };
        };
        ik.solve(&self.model, &target, Expand::AllTurns, &mut self.ik_out)
            .map_err(|reason| ControllerError::Unreachable { command, reason })?;
        let wanted = config.cloned().unwrap_or_default();
        let candidates: Vec<&IkSolution> = self
            .ik_out
            .iter()
            .filter(|s| {
                s.within_limits
                    && s.config.matches(&Config {
                        turns: vec![],
                        ..wanted.clone()
                    })
            })
            .collect();
        let best = candidates.iter().min_by(|a, b| {
            crate::kinematics::ik::joint_distance(&a.joints, start, None).total_cmp(
                &crate::kinematics::ik::joint_distance(&b.joints, start, None),
            )
        });
        match best {
            Some(s) => Ok(s.joints.clone()),
            None => {
                let mut labels: Vec<String> = self
                    .ik_out
                    .iter()
                    .filter(|s| s.within_limits)
                    .map(|s| s.config.label())
                    .collect();
                labels.sort();
                labels.dedup();
                Err(super::invalid(
                    command,
                    if labels.is_empty() {
                        "the target is reachable only outside the joint limits".to_string()
                    } else {
                        format!("no solution with configuration \"{}\" inside the joint limits (available: {})", wanted.label(), labels.join("; "))
                    },
                ))
            }
        }
    }

    fn plan_ptp(
        &mut self,
        command: &'static str,
        start: &[Real],
        goal: &[Real],
        opts: &MoveOptions,
    ) -> Result<Planned, ControllerError> {
        let n = self.n();
        if goal.len() != n {
            return Err(ControllerError::Kinematics(
                crate::kinematics::KinematicsError::WrongJointCount {
                    robot: self.model.name.clone(),
                    expected: n,
                    got: goal.len(),
                },
            ));
        }
        if let Some(v) = self.model.limit_violations(goal).next() {
            return Err(ControllerError::JointLimit {
                command,
                joint: v.joint,
                value: v.value,
                min: v.min,
                max: v.max,
                revolute: v.revolute,
                at: None,
            });
        }
        let ov = self.speeds.override_percent / 100.0;
        let fv = opts.speed.unwrap_or(self.speeds.ptp_velocity);
        let fa = opts.acceleration.unwrap_or(self.speeds.ptp_acceleration);
        let min = super::MIN_PTP_FRACTION;
        if !(min..=1.0).contains(&fv) || !(min..=1.0).contains(&fa) {
            return Err(super::invalid(
                command,
                format!(
                    "PTP speed and acceleration are fractions of the joints' maxima in [{min}, 1], got {} and {}",
                    crate::math::fmt_real(fv),
                    crate::math::fmt_real(fa)
                ),
            ));
        }
        let d: Vec<Real> = goal.iter().zip(start).map(|(g, s)| g - s).collect();
        let v: Vec<Real> = self
            .model
            .joints
            .iter()
            .map(|j| j.max_velocity * fv * ov)
            .collect();
        let a: Vec<Real> = self
            .model
            .joints
            .iter()
            .map(|j| j.max_acceleration * fa * ov * ov)
            .collect();
        let profile = synchronized(&d, &v, &a, self.kind(opts))
            .map_err(|source| ControllerError::Motion { command, source })?;
        let (cycles, stretch) = self.cycles_for(command, profile.duration(), opts.duration)?;
        let mut samples = Vec::with_capacity(cycles * n);
        let mut rates = Rates {
            qd: Vec::with_capacity(cycles * n),
            qdd: Vec::with_capacity(cycles * n),
        };
        for c in 1..=cycles {
            // Executed time t runs the profile at t·stretch: q = q0 + d·s(t·stretch), so
            // q̇ = d·s'·stretch and q̈ = d·s''·stretch².
            let (s, sd, sdd) = profile.sample(c as Real * self.cycle_time * stretch);
            if c < cycles {
                samples.extend(start.iter().zip(&d).map(|(q0, di)| q0 + di * s));
            } else {
                // The last cycle lands exactly on the target (q0 + (g − q0) may round).
                samples.extend_from_slice(goal);
            }
            rates.qd.extend(d.iter().map(|di| di * sd * stretch));
            rates
                .qdd
                .extend(d.iter().map(|di| di * sdd * stretch * stretch));
        }
        let goal_world = self.world_tcp_of(goal)?;
        let start_world = self.world_tcp_of(start)?;
        Ok(Planned {
            command,
            samples,
            rates,
            profile_duration: profile.duration(),
            failure: None,
            goal: goal.to_vec(),
            zone: opts.zone,
            goal_tcp: goal_world.translation.vector,
            length: (goal_world.translation.vector - start_world.translation.vector).norm(),
            description: format!("to joints {}", fmt_q(&self.model, goal)),
            speed: fv,
            acceleration: fa,
            profile: self.kind(opts),
            via: None,
            duration: opts.duration,
            triggers: opts.triggers.clone(),
        })
    }

    /// Cycles for a profile of duration `t` (stretched to at least `least` s), and the time
    /// stretch that ends it on a cycle; an error beyond [`super::MAX_MOVE_CYCLES`] (checked
    /// before anything is allocated).
    fn cycles_for(
        &self,
        command: &'static str,
        t: Real,
        least: Option<Real>,
    ) -> Result<(usize, Real), ControllerError> {
        if t <= 0.0 {
            return Ok((0, 1.0));
        }
        let span = t.max(least.unwrap_or(0.0));
        let exact = (span / self.cycle_time - 1e-9).ceil().max(1.0);
        if exact.is_nan() || exact > super::MAX_MOVE_CYCLES as Real {
            return Err(super::invalid(
                command,
                format!(
                    "the move would take {} s ({} cycles of {} ms); one move may take at most {} cycles ({} s at this cycle): raise the speed",
                    crate::math::fmt_fixed(span, 3),
                    crate::math::fmt_real(exact),
                    self.cycle_time * 1e3,
                    super::MAX_MOVE_CYCLES,
                    crate::math::fmt_real(super::MAX_MOVE_CYCLES as Real * self.cycle_time)
                ),
            ));
        }
        let cycles = exact as usize;
        Ok((cycles, t / (cycles as Real * self.cycle_time)))
    }

    fn plan_cartesian(
        &mut self,
        command: &'static str,
        start: &[Real],
        path: Path,
        wanted: Option<Config>,
        opts: &MoveOptions,
    ) -> Result<Planned, ControllerError> {
        let n = self.n();
        let ov = self.speeds.override_percent / 100.0;
        for (what, v) in [
            ("speed (m/s)", opts.speed),
            ("acceleration (m/s²)", opts.acceleration),
        ] {
            if let Some(v) = v.filter(|v| *v < super::MIN_CARTESIAN_RATE) {
                return Err(super::invalid(
                    command,
                    format!(
                        "{what} must be at least {}, got {}",
                        super::MIN_CARTESIAN_RATE,
                        crate::math::fmt_real(v)
                    ),
                ));
            }
        }
        let v_lin = opts.speed.unwrap_or(self.speeds.lin_velocity) * ov;
        let a_lin = opts.acceleration.unwrap_or(self.speeds.lin_acceleration) * ov * ov;
        let (w, aw) = (
            self.speeds.rot_velocity * ov,
            self.speeds.rot_acceleration * ov * ov,
        );
        let (length, angle) = (path.length(), path.angle());
        let start_config = if self.ik.is_some() {
            Some(self.config_of(start))
        } else {
            None
        };
        let tc_inv = self.tool_correction.inverse();
        // The target first: unreachable or in another configuration means no motion at all.
        let end_model = path.at(1.0) * tc_inv;
        let goal = self.track(
            command,
            start,
            start,
            &end_model,
            Branches {
                current: start_config.as_ref(),
                wanted: wanted.as_ref(),
            },
            PathPoint {
                fraction: 1.0,
                time: 0.0,
            },
        )?;
        let profile = if length == 0.0 && angle == 0.0 {
            None
        } else {
            let motion = |source| ControllerError::Motion { command, source };
            let (vs, a_s) = path_limits(length, angle, v_lin, a_lin, w, aw).map_err(motion)?;
            Some(Profile::time_optimal(self.kind(opts), 1.0, vs, a_s).map_err(motion)?)
        };
        let duration = profile.map(|p| p.duration()).unwrap_or(0.0);
        let (cycles, stretch) = self.cycles_for(command, duration, opts.duration)?;
        let mut samples = Vec::with_capacity(cycles * n);
        let mut prev = start.to_vec();
        let mut prev2 = start.to_vec();
        let mut seed = start.to_vec();
        let mut failure = None;
        let dt = self.cycle_time;
        for c in 1..=cycles {
            if c % 1024 == 0 && crate::interrupt::requested() {
                failure = Some(ControllerError::Interrupted { command });
                break;
            }
            let t = c as Real * dt;
            let s = profile.map(|p| p.sample(t * stretch).0).unwrap_or(1.0);
            let at = PathPoint {
                fraction: s,
                time: t,
            };
            let target = path.at(s) * tc_inv;
            // Seed the next cycle by linear extrapolation of the last two.
            for ((p, a), b) in seed.iter_mut().zip(&prev).zip(&prev2) {
                *p = 2.0 * a - b;
            }
            let q = match self.track(
                command,
                &prev,
                &seed,
                &target,
                Branches {
                    current: start_config.as_ref(),
                    wanted: None,
                },
                at,
            ) {
                Ok(q) => q,
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            };
            if let Some(e) = self.check_cycle(command, &prev, &q, at) {
                failure = Some(e);
                break;
            }
            samples.extend_from_slice(&q);
            prev2 = std::mem::replace(&mut prev, q);
        }
        let observed = !self.observers.is_empty() || self.recording.is_some();
        let rates = match profile {
            Some(p) if observed => self.cartesian_rates(&path, &p, stretch, &samples),
            _ => Rates::default(),
        };
        // The tracked end (continuous with the path) is the corner a following move starts at.
        let goal = if failure.is_none() && cycles > 0 {
            prev
        } else {
            goal
        };
        Ok(Planned {
            command,
            samples,
            rates,
            profile_duration: duration,
            failure,
            goal,
            zone: opts.zone,
            goal_tcp: path.at(1.0).translation.vector,
            length,
            description: path.describe(),
            speed: opts.speed.unwrap_or(self.speeds.lin_velocity),
            acceleration: opts.acceleration.unwrap_or(self.speeds.lin_acceleration),
            profile: self.kind(opts),
            via: None,
            duration: opts.duration,
            triggers: opts.triggers.clone(),
        })
    }

    /// The exact joint velocities and accelerations of a Cartesian move's planned cycles
    /// (see [`Rates`]). The path's derivatives and the profile give the active TCP's twist,
    /// `ẋ = x'(s)·ṡ` and `ẍ = x''(s)·ṡ² + x'(s)·s̈`; it is carried to the model TCP (the
    /// Jacobian's point, `r` away: `v + ω × r`, `a + α × r + ω × (ω × r)`); then
    /// `q̇ = J⁻¹ẋ` and `q̈ = J⁻¹(ẍ − J̇q̇)`, with `J̇q̇` a central difference of J along q̇
    /// (1e-5 rad each way; error ≈ 1e-10 relative). Arms with fewer than six joints solve in
    /// the least-squares sense (the path lies in what they can do). Redundant arms get no
    /// rates (backward differences): their joint path is the tracking's choice, which the
    /// Jacobian alone does not determine.
    fn cartesian_rates(
        &mut self,
        path: &Path,
        profile: &Profile,
        stretch: Real,
        samples: &[Real],
    ) -> Rates {
        let n = self.n();
        if n > 6 || samples.is_empty() {
            return Rates::default();
        }
        let mut out = Rates {
            qd: Vec::with_capacity(samples.len()),
            qdd: Vec::with_capacity(samples.len()),
        };
        let mut data = JacobianData::new(&self.model);
        let w = path.angular_rate();
        // The model TCP in the active TCP's frame.
        let tc = self.tool_correction.inverse().translation.vector;
        let dt = self.cycle_time;
        for (c, q) in samples.chunks_exact(n).enumerate() {
            let (s, sd, sdd) = profile.sample((c + 1) as Real * dt * stretch);
            let (sd, sdd) = (sd * stretch, sdd * stretch * stretch);
            let (dp, ddp) = path.linear_rates(s);
            let (omega, alpha) = (w * sd, w * sdd);
            let r = path.at(s).rotation * tc;
            let v = dp * sd + omega.cross(&r);
            let a = ddp * (sd * sd) + dp * sdd + alpha.cross(&r) + omega.cross(&omega.cross(&r));
            let xd =
                nalgebra::DVector::from_column_slice(&[v.x, v.y, v.z, omega.x, omega.y, omega.z]);
            let xdd =
                nalgebra::DVector::from_column_slice(&[a.x, a.y, a.z, alpha.x, alpha.y, alpha.z]);
            let Some(j) = jacobian_at(&self.model, &mut data, q) else {
                return Rates::default();
            };
            let Some(qd) = solve_rates(&j, &xd) else {
                return Rates::default();
            };
            // J̇q̇ = |q̇|² · ∂J/∂u · u along u = q̇/|q̇|.
            let speed = qd.norm();
            let jdot_qd = if speed > 0.0 {
                const H: Real = 1e-5;
                let u = &qd / speed;
                let step = |sign: Real| -> Vec<Real> {
                    q.iter()
                        .zip(u.iter())
                        .map(|(a, b)| a + sign * H * b)
                        .collect()
                };
                let (Some(jp), Some(jm)) = (
                    jacobian_at(&self.model, &mut data, &step(1.0)),
                    jacobian_at(&self.model, &mut data, &step(-1.0)),
                ) else {
                    return Rates::default();
                };
                (jp - jm) * &u * (speed * speed / (2.0 * H))
            } else {
                nalgebra::DVector::zeros(6)
            };
            let Some(qdd) = solve_rates(&j, &(xdd - jdot_qd)) else {
                return Rates::default();
            };
            out.qd.extend(qd.iter());
            out.qdd.extend(qdd.iter());
        }
        out
    }

    /// The IK solution for `target` (model TCP, world) on the same branch as `prev`,
    /// each joint unwrapped to be continuous with `prev`.
    fn track(
        &mut self,
        command: &'static str,
        prev: &[Real],
        seed: &[Real],
        target: &Pose,
        branches: Branches<'_>,
        at: PathPoint,
    ) -> Result<Vec<Real>, ControllerError> {
        let Branches {
            current: branch,
            wanted,
        } = branches;
        // Along a path (not for the target check), the previous cycle's joints are a few
        // millimetres away: a couple of Gauss–Newton steps converge to 1e-10 and stay on the
        // branch by continuity (a branch change would need the singularity in between, which
        // the joint-speed check catches). The closed form is the fallback and the judge of
        // the target's configuration.
        let is_target_check = at.fraction >= 1.0 && at.time == 0.0;
        if !is_target_check || self.ik.is_none() {
            // 1e-8 (m, rad) keeps the path within 0.01 µm of the ideal one at one Gauss–Newton
            // step per cycle; the last cycle (s = 1) is solved to 1e-12 to land on the target.
            let tol = if at.fraction >= 1.0 { 1e-12 } else { 1e-8 };
            let opts = NumericIkOptions {
                restarts: 0,
                max_iterations: if self.ik.is_some() { 6 } else { 40 },
                position_tolerance: tol,
                orientation_tolerance: tol,
                ..NumericIkOptions::default()
            };
            let r = ik_numeric(&self.model, &mut self.num, target, seed, &opts)?;
            if r.converged {
                return Ok(r.joints);
            }
            if self.ik.is_none() {
                return Err(ControllerError::PathLost {
                    command,
                    reason: r.reason.unwrap_or_default(),
                    at,
                });
            }
        }
        let Some(ik) = &self.ik else {
            return Err(ControllerError::PathLost {
                command,
                reason: "no IK solver".into(),
                at,
            });
        };
        ik.solve(&self.model, target, Expand::OnePerBranch, &mut self.ik_out)
            .map_err(|reason| {
                if at.fraction >= 1.0 && at.time == 0.0 {
                    ControllerError::Unreachable { command, reason }
                } else {
                    ControllerError::PathLost {
                        command,
                        reason: reason.to_string(),
                        at,
                    }
                }
            })?;
        let unwrap = |sol: &IkSolution| -> Vec<Real> {
            sol.joints
                .iter()
                .zip(prev)
                .map(|(v, p)| v + 2.0 * PI * ((p - v) / (2.0 * PI)).round())
                .collect()
        };
        let branch = branch.cloned().unwrap_or_default();
        let best = self
            .ik_out
            .iter()
            .filter(|s| {
                same_branch(&s.config, &branch)
                    || branch.shoulder.is_none() && branch.elbow.is_none()
            })
            .map(unwrap)
            .min_by(|a, b| {
                crate::kinematics::ik::joint_distance(a, prev, None)
                    .total_cmp(&crate::kinematics::ik::joint_distance(b, prev, None))
            });
        match best {
            Some(q) => {
                if let Some(w) = wanted {
                    if (w.shoulder.is_some() || w.elbow.is_some() || w.wrist.is_some())
                        && !branch.matches(&Config {
                            turns: vec![],
                            ..w.clone()
                        })
                    {
                        return Err(ControllerError::TargetConfiguration {
                            command,
                            wanted: w.label(),
                            current: branch.label(),
                        });
                    }
                }
                Ok(q)
            }
            None => {
                let nearest = self
                    .ik_out
                    .iter()
                    .min_by(|a, b| {
                        wrapped_distance(&a.joints, prev)
                            .total_cmp(&wrapped_distance(&b.joints, prev))
                    })
                    .map(|s| s.config.label())
                    .unwrap_or_default();
                if at.time == 0.0 {
                    return Err(ControllerError::TargetConfiguration {
                        command,
                        wanted: nearest,
                        current: branch.label(),
                    });
                }
                if let Some(s) = self.singular_at(prev) {
                    return Err(ControllerError::Singularity {
                        command,
                        kind: s.0,
                        description: s.1,
                        at,
                    });
                }
                Err(ControllerError::ConfigurationChange {
                    command,
                    from: branch.label(),
                    to: nearest,
                    at,
                })
            }
        }
    }

    /// A singularity near `q`: within 0.1 (about 5.7° between aligned axes, or 0.1 m·rad in
    /// the distance measures), where industrial controllers warn, since the joint speeds a
    /// Cartesian path demands grow like 1/measure there.
    fn singular_at(&self, q: &[Real]) -> Option<(&'static str, String)> {
        let s = singularities(&self.model, q, SINGULARITY_WARNING).ok()?;
        s.first().map(|s| (s.kind.name(), s.description.clone()))
    }

    /// Joint limits and joint speeds of one cycle from `prev` to `q`.
    fn check_cycle(
        &self,
        command: &'static str,
        prev: &[Real],
        q: &[Real],
        at: PathPoint,
    ) -> Option<ControllerError> {
        let ov = self.speeds.override_percent / 100.0;
        for (i, j) in self.model.joints.iter().enumerate() {
            if !j.limits.contains(q[i]) {
                return Some(ControllerError::JointLimit {
                    command,
                    joint: j.name.clone(),
                    value: q[i],
                    min: j.limits.min,
                    max: j.limits.max,
                    revolute: j.motion.is_revolute(),
                    at: Some(at),
                });
            }
            let needed = (q[i] - prev[i]).abs() / self.cycle_time;
            let limit = j.max_velocity * ov.max(1e-9);
            if needed > j.max_velocity * (1.0 + 1e-9) {
                if let Some((kind, description)) = self.singular_at(prev) {
                    return Some(ControllerError::Singularity {
                        command,
                        kind,
                        description,
                        at,
                    });
                }
                return Some(ControllerError::VelocityLimit {
                    command,
                    joint: j.name.clone(),
                    needed,
                    limit: limit.min(j.max_velocity),
                    revolute: j.motion.is_revolute(),
                    at,
                });
            }
        }
        None
    }

    /// Runs a planned move: blends with a pending move, keeps its own zone tail pending,
    /// executes the rest, and reports.
    fn execute(&mut self, mut planned: Planned) -> Result<MoveReport, ControllerError> {
        let n = self.n();
        let dt = self.cycle_time;
        // Nothing moves when the move (with a pending tail) would pass the time limit or the
        // in-memory recording's size, or a stop was requested while it was planned.
        self.check_budget(
            planned.command,
            planned.samples.len() / n + self.pending.as_ref().map_or(0, |p| p.tail.len() / n),
        )?;
        let time = self.time;
        let origin = self.origin.clone();
        self.note_tool_shapes();
        self.notify(&Event::MoveStarted {
            command: planned.command,
            description: planned.description.clone(),
            time,
            origin: origin.clone(),
            target: planned.goal.clone(),
            zone: planned.zone,
        });
        let mut samples = std::mem::take(&mut planned.samples);
        let mut rates = std::mem::take(&mut planned.rates);
        let mut cycles_total = samples.len() / n;
        let spec = self.spec_of(&planned);
        // Path triggers: (index into the cycles emitted by this call, id).
        let mut fire = if spec.triggers.is_empty() {
            Vec::new()
        } else {
            self.trigger_cycles(&samples, &spec.triggers)
        };
        // Superpose the new move on the pending tail when the blend stays valid.
        if let Some(p) = self.pending.take() {
            let blended = if planned.failure.is_none() {
                self.blend(&p, &samples)
            } else {
                None
            };
            match blended {
                Some((b, used, skip)) => {
                    let m = b.len() / n;
                    samples.splice(0..used * n, b);
                    rates = blend_rates(&p, &rates, used, skip, n);
                    // This move's cycle i is blended cycle i + skip, or follows the blend.
                    for f in &mut fire {
                        f.0 = if f.0 < used {
                            f.0 + skip
                        } else {
                            f.0 - used + m
                        };
                    }
                    // The pending move's tail cycle j is blended cycle j.
                    fire.extend(p.triggers.iter().copied());
                    // The previous move ends where this one takes over.
                    let time = self.time;
                    self.notify(&Event::MoveFinished {
                        command: p.command,
                        time,
                        duration: p.report.duration,
                        origin: p.origin.clone(),
                    });
                }
                None => self.run_tail(p)?,
            }
            cycles_total = samples.len() / n;
        }
        // Collisions: stop at the last collision-free cycle.
        if let Some((k, e)) = self.check_cycles(planned.command, &samples) {
            samples.truncate(k * n);
            rates.truncate(k * n);
            cycles_total = k;
            planned.failure = Some(e);
        }
        // This move's own zone: keep the part inside the zone sphere pending.
        let mut keep = cycles_total;
        let mut zone_used = None;
        if let (Some(z), None) = (planned.zone, &planned.failure) {
            let z = z.min(planned.length / 2.0);
            zone_used = Some(z);
            if z > 0.0 {
                let mut k = cycles_total;
                while k > 0 {
                    let q = samples[(k - 1) * n..k * n].to_vec();
                    let p = self
                        .world_tcp_of(&q)
                        .map(|t| t.translation.vector)
                        .unwrap_or(planned.goal_tcp);
                    if (p - planned.goal_tcp).norm() > z {
                        break;
                    }
                    k -= 1;
                }
                keep = k;
            }
        }
        fire.sort_by_key(|f| f.0);
        let mut fired = 0;
        for c in 0..keep {
            if self.emit(&samples[c * n..(c + 1) * n], rates.at(c, n)) {
                let e = self.stopped(
                    planned.command,
                    (c + 1) as Real / cycles_total as Real,
                    c + 1,
                );
                self.last_move = Some(MoveReport {
                    command: planned.command,
                    duration: (c + 1) as Real * dt,
                    profile_duration: planned.profile_duration,
                    cycles: c + 1,
                    zone: None,
                    spec,
                });
                return Err(e);
            }
            fired += self.fire_triggers(&fire[fired..], c);
        }
        let report = MoveReport {
            command: planned.command,
            duration: keep as Real * dt,
            profile_duration: planned.profile_duration,
            cycles: keep,
            zone: zone_used,
            spec,
        };
        if let Some(e) = planned.failure {
            self.halt();
            let time = self.time;
            self.notify(&Event::Error {
                message: e.to_string(),
                time,
            });
            self.last_move = Some(report);
            return Err(e);
        }
        if keep < cycles_total {
            self.pending = Some(Pending {
                command: planned.command,
                origin,
                tail: samples[keep * n..].to_vec(),
                tail_rates: Rates {
                    qd: rates
                        .qd
                        .get(keep * n..)
                        .map(<[Real]>::to_vec)
                        .unwrap_or_default(),
                    qdd: rates
                        .qdd
                        .get(keep * n..)
                        .map(<[Real]>::to_vec)
                        .unwrap_or_default(),
                },
                corner: planned.goal,
                corner_tcp: planned.goal_tcp,
                zone: zone_used.unwrap_or(0.0),
                report: report.clone(),
                triggers: fire[fired..]
                    .iter()
                    .map(|&(i, id)| (i - keep, id))
                    .collect(),
            });
        } else {
            // Triggers of a move without cycles fire at once.
            for &(_, id) in &fire[fired..] {
                let time = self.time;
                self.notify(&Event::Trigger { id, time });
            }
            // An exact stop ends at rest (the backward differences of the last cycle would
            // still show its average speed).
            self.halt();
            let time = self.time;
            self.notify(&Event::MoveFinished {
                command: planned.command,
                time,
                duration: report.duration,
                origin,
            });
        }
        self.last_move = Some(report.clone());
        Ok(report)
    }

    /// The superposition `tail(j) + next(j − skip) − corner` over the tail's cycles (the first
    /// `skip` tail cycles alone), if every blended cycle stays in the limits, under the joint
    /// speed limits and inside the zone sphere. Returns the blended cycles and how many cycles
    /// of `next` they consumed.
    fn blend_from(
        &mut self,
        p: &Pending,
        next: &[Real],
        skip: usize,
    ) -> Option<(Vec<Real>, usize)> {
        let n = self.n();
        let m = p.tail.len() / n;
        let k = next.len() / n;
        if k == 0 {
            return None;
        }
        let used = (m - skip).min(k);
        let mut out = Vec::with_capacity(m * n);
        let mut prev = self.q.clone();
        for j in 0..m {
            let q: Vec<Real> = (0..n)
                .map(|i| {
                    if j < skip {
                        return p.tail[j * n + i];
                    }
                    let b = next[(j - skip).min(k - 1) * n + i];
                    p.tail[j * n + i] + b - p.corner[i]
                })
                .collect();
            for (i, jt) in self.model.joints.iter().enumerate() {
                if !jt.limits.contains(q[i])
                    || (q[i] - prev[i]).abs() / self.cycle_time > jt.max_velocity * (1.0 + 1e-9)
                {
                    return None;
                }
            }
            let tcp = self.world_tcp_of(&q).ok()?.translation.vector;
            if (tcp - p.corner_tcp).norm() > p.zone * (1.0 + 1e-9) + 1e-12 {
                return None;
            }
            out.extend_from_slice(&q);
            prev = q;
        }
        Some((out, used))
    }

    /// The widest valid blend: superposing from the first tail cycle, else a little
    /// later (a later start keeps the path closer to the corner), else `None` (exact stop).
    /// Returns the blended cycles, how many cycles of `next` they consumed and from which
    /// tail cycle on `next` is superposed (the tail cycles before it run alone).
    fn blend(&mut self, p: &Pending, next: &[Real]) -> Option<(Vec<Real>, usize, usize)> {
        let m = p.tail.len() / self.n();
        const TRIES: usize = 8;
        (0..TRIES).find_map(|t| {
            let skip = m * t / TRIES;
            self.blend_from(p, next, skip)
                .map(|(b, used)| (b, used, skip))
        })
    }

    /// Notifies the triggers of `due` (sorted by cycle) that fire after emitted cycle `c`;
    /// returns how many.
    fn fire_triggers(&mut self, due: &[(usize, u32)], c: usize) -> usize {
        let mut k = 0;
        while k < due.len() && due[k].0 <= c {
            let time = self.time;
            self.notify(&Event::Trigger { id: due[k].1, time });
            k += 1;
        }
        k
    }

    /// The cycle (index into `samples`, which start at the next move's start joints) at
    /// which each trigger fires: the first whose end reaches the trigger's place.
    fn trigger_cycles(&mut self, samples: &[Real], triggers: &[PathTrigger]) -> Vec<(usize, u32)> {
        let n = self.n();
        let cycles = samples.len() / n;
        if cycles == 0 {
            return triggers.iter().map(|t| (0, t.id)).collect();
        }
        let start = self.start_joints();
        let mut prev = self.world_tcp_of(&start).ok().map(|p| p.translation.vector);
        let mut along = Vec::with_capacity(cycles);
        let mut d = 0.0;
        for q in samples.chunks_exact(n) {
            let p = self.world_tcp_of(q).ok().map(|p| p.translation.vector);
            if let (Some(a), Some(b)) = (prev, p) {
                d += (b - a).norm();
            }
            prev = p.or(prev);
            along.push(d);
        }
        let total = d;
        let dt = self.cycle_time;
        let last = cycles - 1;
        let first = |pred: &dyn Fn(Real) -> bool| along.iter().position(|&v| pred(v));
        triggers
            .iter()
            .map(|t| {
                let k = match t.at {
                    TriggerAt::DistanceFromStart(x) => first(&|v| v >= x - 1e-12),
                    TriggerAt::DistanceFromEnd(x) => first(&|v| total - v <= x + 1e-12),
                    TriggerAt::Fraction(f) if total > 1e-12 => first(&|v| v >= f * total - 1e-12),
                    TriggerAt::Fraction(f) => {
                        Some(((f * cycles as Real - 1e-9).ceil() as usize).saturating_sub(1))
                    }
                    TriggerAt::TimeFromStart(s) => {
                        Some(((s / dt - 1e-9).ceil() as usize).saturating_sub(1))
                    }
                    TriggerAt::TimeFromEnd(s) => {
                        Some((last as Real - s / dt - 1e-9).ceil().max(0.0) as usize)
                    }
                };
                (k.unwrap_or(last).min(last), t.id)
            })
            .collect()
    }

    /// The resolved description of a planned move, before it runs.
    fn spec_of(&mut self, planned: &Planned) -> MoveSpec {
        let goal = planned.goal.clone();
        let target = self.tcp_of(&goal).unwrap_or_else(|_| Pose::identity());
        MoveSpec {
            target,
            via: planned.via.map(|v| self.base.inverse() * v),
            speed: planned.speed,
            acceleration: planned.acceleration,
            override_percent: self.speeds.override_percent,
            zone: planned.zone,
            profile: planned.profile,
            duration: planned.duration,
            tool: self.tool,
            base: self.base,
            triggers: planned.triggers.clone(),
            goal,
        }
    }

    /// Runs a pending tail to its end (exact stop at the corner), unless the stop input
    /// holds it.
    pub(super) fn run_tail(&mut self, p: Pending) -> Result<(), ControllerError> {
        let n = self.n();
        let m = p.tail.len() / n;
        let mut fired = 0;
        for c in 0..m {
            if self.emit(&p.tail[c * n..(c + 1) * n], p.tail_rates.at(c, n)) {
                return Err(self.stopped(p.command, (c + 1) as Real / m as Real, c + 1));
            }
            fired += self.fire_triggers(&p.triggers[fired..], c);
        }
        for &(_, id) in &p.triggers[fired..] {
            let time = self.time;
            self.notify(&Event::Trigger { id, time });
        }
        self.halt();
        let time = self.time;
        let duration = p.report.duration + (p.tail.len() / n) as Real * self.cycle_time;
        self.notify(&Event::MoveFinished {
            command: p.command,
            time,
            duration,
            origin: p.origin.clone(),
        });
        self.last_move = Some(MoveReport {
            duration,
            cycles: p.report.cycles + p.tail.len() / n,
            ..p.report
        });
        Ok(())
    }
}

/// The rates of a blended move: the pending tail's and the next move's added where they are
/// superposed (the positions are `tail + next − corner`), the tail's alone for the first
/// cycles and the next move's alone after the tail; empty if either side has none.
fn blend_rates(p: &Pending, next: &Rates, used: usize, skip: usize, n: usize) -> Rates {
    let m = p.tail.len() / n;
    let k = next.qd.len() / n;
    if p.tail_rates.qd.len() != m * n || k == 0 || used > k {
        return Rates::default();
    }
    let mut out = Rates {
        qd: Vec::with_capacity(next.qd.len() + skip * n),
        qdd: Vec::with_capacity(next.qd.len() + skip * n),
    };
    for j in 0..m {
        for i in 0..n {
            let (mut v, mut a) = (p.tail_rates.qd[j * n + i], p.tail_rates.qdd[j * n + i]);
            if j >= skip && j - skip < k {
                v += next.qd[(j - skip) * n + i];
                a += next.qdd[(j - skip) * n + i];
            }
            out.qd.push(v);
            out.qdd.push(a);
        }
    }
    out.qd.extend_from_slice(&next.qd[used * n..]);
    out.qdd.extend_from_slice(&next.qdd[used * n..]);
    out
}

/// The configuration branch a Cartesian move runs on, and the one its target asks for.
#[derive(Clone, Copy)]
struct Branches<'a> {
    current: Option<&'a Config>,
    wanted: Option<&'a Config>,
}

/// A Cartesian path of a LIN or CIRC.
enum Path {
    Lin(LinPath),
    Circ(CircPath),
}

impl Path {
    fn at(&self, s: Real) -> Pose {
        match self {
            Path::Lin(p) => p.at(s),
            Path::Circ(p) => p.at(s),
        }
    }
    fn length(&self) -> Real {
        match self {
            Path::Lin(p) => p.length(),
            Path::Circ(p) => p.length(),
        }
    }
    fn angle(&self) -> Real {
        match self {
            Path::Lin(p) => p.angle(),
            Path::Circ(p) => p.angle(),
        }
    }
    /// The TCP position's first and second derivative with respect to s (m).
    fn linear_rates(&self, s: Real) -> (Vec3, Vec3) {
        match self {
            Path::Lin(p) => (p.linear_rate(), Vec3::zeros()),
            Path::Circ(p) => p.linear_rates(s),
        }
    }
    /// The angular velocity per unit s (rad, world axes).
    fn angular_rate(&self) -> Vec3 {
        match self {
            Path::Lin(p) => p.angular_rate(),
            Path::Circ(p) => p.angular_rate(),
        }
    }
    fn describe(&self) -> String {
        let t = self.at(1.0).translation.vector;
        let kind = match self {
            Path::Lin(_) => "line",
            Path::Circ(_) => "arc",
        };
        format!(
            "{kind} of {:.1} mm to ({:.1}, {:.1}, {:.1}) mm",
            self.length() * 1e3,
            t.x * 1e3,
            t.y * 1e3,
            t.z * 1e3
        )
    }
}

/// The base-frame Jacobian at `q` as a 6×n matrix, `None` if the kinematics fail.
fn jacobian_at(
    model: &crate::model::RobotModel,
    data: &mut JacobianData,
    q: &[Real],
) -> Option<nalgebra::DMatrix<Real>> {
    jacobian(model, data, q, JacobianFrame::Base).ok()?;
    Some(nalgebra::DMatrix::from_column_slice(
        6,
        model.dof(),
        data.j.as_slice(),
    ))
}

/// `J x = b` for six joints, the least-squares solution `(JᵀJ)⁻¹Jᵀb` for fewer; `None` at
/// a singularity.
fn solve_rates(
    j: &nalgebra::DMatrix<Real>,
    b: &nalgebra::DVector<Real>,
) -> Option<nalgebra::DVector<Real>> {
    if j.ncols() == 6 {
        j.clone().lu().solve(b)
    } else {
        let jt = j.transpose();
        (&jt * j).cholesky().map(|c| c.solve(&(jt * b)))
    }
}

fn fmt_q(model: &crate::model::RobotModel, q: &[Real]) -> String {
    let parts: Vec<String> = model
        .joints
        .iter()
        .zip(q)
        .map(|(j, v)| crate::model::fmt_joint(*v, j.motion.is_revolute()))
        .collect();
    format!("[{}]", parts.join(", "))
}
