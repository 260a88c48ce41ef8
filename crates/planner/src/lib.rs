//! The gait planner of quadgait, advanced one MPC tick at a time.
//!
//! It joins the quadruped footplan and its ideal biped (`quadgait-footplan`) with the IS-MPC
//! (`quadgait-ismpc`), runs the disturbance check and the foot replacement QP after every solve
//! (seed section 7), and gives the references a whole-body controller tracks: CoM position,
//! velocity and acceleration on the LIP, the ZMP, and the four feet (stance feet fixed, swing feet on
//! the quadratic height profile). Frame: the seed's (x forward, y left, z up; the initial hind feet at
//! x = 0, the CoM at (disp_C / 2, 0)); feet are ground points (z = 0 when standing). Units: m, s.
//!
//! One tick (`dt` = the MPC's sampling time):
//! 1. the CoM state is the measured one when given (state feedback), else the planner's own LIP;
//! 2. step timing ([`Recovery`], when configured): a measured DCM ([`Planner::observe`]) far from
//!    the planned one, or an infeasible QP, cuts the step in progress short and moves the later
//!    steps earlier;
//! 3. the IS-MPC is solved on the current fictitious plan;
//! 4. disturbance check: when the MPC moves the next fictitious footstep by more than
//!    `replace_tolerance` from the support point of the planned stance, `changed` is raised and the
//!    moving feet of that step (two in trot, one in walk) are re-placed by
//!    [`quadgait_footplan::replace_feet`] so that the support point follows the MPC; later footholds
//!    of those legs shift with them and the fictitious plan is updated;
//! 5. the LIP is advanced by `dt` with the first ZMP velocity, plus the external CoM acceleration
//!    set by [`Planner::set_external_accel`] (the disturbance of seed section 8.4; 0 by default).
//!
//! Between ticks, [`Planner::sample`] interpolates the references exactly (LIP closed form, swing profile).

use nalgebra::Vector2;
use quadgait_footplan as fp;
use quadgait_ismpc as ismpc;

pub mod steer;
pub use steer::{CommandCut, CommandSegment, GaitTiming, Steering};

pub use fp::{KinematicBox, Leg, Timing, WalkOrder, WalkZmp};
pub use ismpc::{MpcConfig, QpCounts, QpLayout, Tail};

/// Everything that can go wrong while planning.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    #[error("footplan: {0}")]
    Footplan(#[from] fp::FootplanError),
    #[error("IS-MPC: {0}")]
    Mpc(#[from] ismpc::MpcError),
    #[error("invalid planner setting `{name}` = {value}: {reason}")]
    InvalidConfig { name: &'static str, value: f64, reason: &'static str },
    #[error("measured CoM state is not finite at t = {t} s")]
    NonFiniteMeasurement { t: f64 },
}

impl PlannerError {
    /// A solver that refused data the validated configuration produced: a bug, not an infeasible
    /// plan or a bad setting (the application reports it as an internal error).
    pub fn is_internal(&self) -> bool {
        matches!(
            self,
            PlannerError::Mpc(ismpc::MpcError::Setup { .. })
                | PlannerError::Footplan(fp::FootplanError::QpSetup { .. })
        )
    }
}

/// Default [`PlannerConfig::walk_zmp_clearance`], m: a larger clearance keeps the foot opposite the
/// swinging one loaded (no three-feet phase on a diagonal), a smaller one less sway toward the
/// legs' reach (docs/measurements.md, Walk ZMP clearance).
pub const WALK_ZMP_CLEARANCE: f64 = 0.01;

/// Which gait to plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gait {
    /// No steps: the MPC holds the ZMP at the initial support point.
    Stand,
    Trot,
    Walk,
}

/// Walk step time of [`PlannerConfig::seed`], s (the seed's walk, section 8).
pub const WALK_STEP_TIME: f64 = 0.5;

/// Walk swing time of [`PlannerConfig::seed`], s; also the scenario's default `gait.swing_time`
/// for a walk. The seed's walk swings 0.3 s; the 0.35 s swing leaves the feet slower touchdowns
/// while keeping a four-feet phase for the CoM feedback's gate (docs/measurements.md, Walk swing
/// time).
pub const WALK_SWING_TIME: f64 = 0.35;

/// Trot step time of [`PlannerConfig::seed`], s (the seed's trot).
pub const TROT_STEP_TIME: f64 = 0.8;

/// Trot swing time of [`PlannerConfig::seed`], s (the seed's trot).
pub const TROT_SWING_TIME: f64 = 0.5;

/// Planner settings (the root package fills them from a scenario).
#[derive(Debug, Clone)]
pub struct PlannerConfig {
    pub gait: Gait,
    /// disp_A, m.
    pub step_length: f64,
    /// phi, rad.
    pub heading_rad: f64,
    /// disp_C, m.
    pub length: f64,
    /// disp_B, m.
    pub half_width: f64,
    /// Kinematic box of each foot (F, B, I, O), m.
    pub kin: KinematicBox,
    pub timing: Timing,
    /// Apex of the swing height profile, m.
    pub swing_height: f64,
    /// Where a walk holds the ZMP while one foot swings.
    pub walk_zmp: WalkZmp,
    /// [`WalkZmp::Triangle`]: the ZMP square's clearance from the edges of the three standing
    /// feet's triangle, m (its centre is `foot_size / sqrt(2) + clearance` from every edge).
    pub walk_zmp_clearance: f64,
    /// Half width of the band around the standing diagonal that holds a trot's ZMP, m (None: the
    /// seed's square alone). Two point feet put the ZMP on the segment between them, but the ideal
    /// biped's axis-aligned square (half side `foot_size / 2`) reaches `foot_size / 2 (|cos a| +
    /// |sin a|)` off that segment's line, `a` the diagonal's direction (13.7 mm for ANYmal's
    /// 30.5 deg diagonals and 0.02 m feet): a ZMP no contact force can make. With a band the
    /// square's half side is at most `band / max(|cos a| + |sin a|)` over the plan's trot steps,
    /// so that the square lies inside the band around every standing diagonal.
    pub trot_zmp_band: Option<f64>,
    /// IS-MPC settings; its `limits` are replaced by the ideal biped's of `kin`
    /// ([`ismpc::BipedLimits::of_foot_box`]).
    pub mpc: MpcConfig,
    /// Time the plan must cover, s (the trial's duration; steps are added for the prediction horizon).
    pub duration: f64,
    /// Footstep deviation (m) of the MPC that raises `changed`. Default: half the foot square,
    /// i.e. the ZMP would leave the planned square.
    pub replace_tolerance: f64,
    /// Consecutive ticks whose QP may fail (any clarabel status but solved) before the planner
    /// gives up; during them the previous solution's ZMP velocities are applied, shifted by the
    /// ticks elapsed, and every failure is reported ([`TickReport::qp_failure`]). 0: the first
    /// failure is an error.
    pub max_failed_ticks: usize,
    /// The velocity command schedule ([`steer`]). Empty: the seed's plan along `heading_rad` with
    /// `step_length`, the body's yaw held at 0. Given, it replaces `gait`, `heading_rad` and
    /// `step_length`, and `timing.initial_stance` counts from the first moving segment.
    pub commands: Vec<CommandSegment>,
    /// Step period, swing (s) and longest step (m) of each gait of a command schedule (`timing`
    /// keeps the initial stance).
    pub gait_timing: GaitTiming,
    /// Largest change of a command schedule's body velocity, m/s² ([`Steering::max_acceleration`];
    /// infinite: step changes).
    pub max_acceleration: f64,
    /// The order a command schedule's walks step in (None: each walk by its direction,
    /// [`steer::walk_order_for`]). The seed's plans (no commands) step the seed's order.
    pub walk_order: Option<fp::WalkOrder>,
    /// The ground the plan is made for (known terrain), or None for the plane z = 0.
    pub ground: Option<KnownGround>,
    /// Recovery from pushes beyond the footstep freedom and the foot replacement (None: off).
    pub recovery: Option<Recovery>,
}

/// Recovery by step timing ([`Planner::tick`]).
///
/// The MPC plans from its own LIP, corrected by the measured CoM only in the settled four-feet
/// phase, so a push during a swing reaches it late, and the trot's 2 cm ZMP square with its next
/// footstep a step period away can capture little of it then. Step timing acts at once: when the
/// measured DCM `x + v / eta` ([`Planner::observe`]) is more than `dcm_error` from the one the
/// MPC plans from, or the MPC's QP fails, the step in progress is cut short
/// ([`fp::Timeline::cut_step`]): its swing lands `landing_time` after the cut (not before
/// `min_swing` has passed), the four-feet phase after it lasts at most `min_stance`, and every
/// later step moves earlier by the time saved, so the robot is back on four feet sooner and the
/// next footsteps come sooner. One cut per excursion of the error (armed again below half the
/// threshold). An undisturbed gait stays below the threshold, so its plan is unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recovery {
    /// DCM error between the measured and the planned state that cuts the step, m (> 0).
    pub dcm_error: f64,
    /// Time from the cut to the cut swing's touchdown and to the next step's start, at the
    /// earliest, s (>= 0; at least one tick is kept).
    pub landing_time: f64,
    /// Shortest swing a cut leaves, s (> 0).
    pub min_swing: f64,
    /// Longest four-feet phase after a cut, s (>= 0).
    pub min_stance: f64,
}

/// Terrain the planner knows: footholds and swings lift to its height and the CoM reference keeps
/// `com_height` over the feet's mean ground height ([`fp::Timeline::support_height`]).
#[derive(Debug, Clone, PartialEq)]
pub struct KnownGround {
    pub ground: quadgait_terrain::Ground,
    /// How much of the ground's inclination the base follows, in [0, 1] (0: level).
    pub follow: f64,
    /// The world position of the planner frame's origin (x, y), m: world = planner + origin.
    pub origin: [f64; 2],
    /// Radius of the foot's footprint, m: a foot stands on the highest ground within it.
    pub footprint: f64,
    /// Farthest a planned foothold moves to stand clear of an edge, m (0: never).
    pub foothold_shift: f64,
    /// Clearance between the footprint and an edge, m.
    pub edge_margin: f64,
}

impl KnownGround {
    /// Ground height a foot stands on at the planner-frame point (x, y), m
    /// ([`quadgait_terrain::Ground::footprint_height`]).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.ground.footprint_height(x + self.origin[0], y + self.origin[1], self.footprint)
    }

    /// The planner-frame foothold nearest (x, y), within `foothold_shift`, whose footprint and
    /// margin stand on one face of the ground ([`quadgait_terrain::Ground::clear_of_edges`]).
    pub fn foothold(&self, x: f64, y: f64) -> [f64; 2] {
        let [o0, o1] = self.origin;
        let r = self.footprint + self.edge_margin;
        let [wx, wy] = self.ground.clear_of_edges(x + o0, y + o1, r, self.foothold_shift);
        [wx - o0, wy - o1]
    }

    /// `plan` with every landing moved to its [`KnownGround::foothold`] (seed plans and steered
    /// ones alike: before the ideal biped and the MPC are made from it).
    fn clear_footholds(&self, mut plan: fp::Footplan) -> Result<fp::Footplan, PlannerError> {
        if self.foothold_shift <= 0.0 {
            return Ok(plan);
        }
        for k in 0..plan.steps().len() {
            let step = &plan.steps()[k];
            let moves: Vec<(fp::Leg, Vector2<f64>)> = step
                .moving
                .iter()
                .filter_map(|&leg| {
                    let p = step.feet_after[leg.index()];
                    let q = self.foothold(p.x, p.y);
                    (q != [p.x, p.y]).then(|| (leg, Vector2::from(q)))
                })
                .collect();
            for (leg, q) in moves {
                plan.move_foothold(k, leg, q)?;
            }
        }
        Ok(plan)
    }
}

impl PlannerConfig {
    /// The seed's settings (Table 1, sections 4, 5 and 8) for `gait` along `heading_deg` with
    /// `step_length`: trot 0.8 s steps with 0.5 s swings ([`TROT_STEP_TIME`], [`TROT_SWING_TIME`]),
    /// C = 160, P = 320, beta = 1e7; walk 0.5 s steps ([`WALK_STEP_TIME`]) with 0.35 s swings
    /// ([`WALK_SWING_TIME`]; the seed's are 0.3 s), C = 100, P = 200, beta = 1e9; F = B = 0.5 m,
    /// I = O = 0.4 m; 0.02 m feet; disp_C = 0.88 m, disp_B = 0.259 m, h_c = 0.50 m (reachable by
    /// ANYmal B); 0.5 s of initial stance; 20 s; a 0.03 m swing apex.
    pub fn seed(gait: Gait, heading_deg: f64, step_length: f64) -> PlannerConfig {
        let (mpc, step_time, swing_time) = match gait {
            Gait::Walk => (MpcConfig::walk(), WALK_STEP_TIME, WALK_SWING_TIME),
            _ => (MpcConfig::trot(), TROT_STEP_TIME, TROT_SWING_TIME),
        };
        let foot_size = 0.02;
        PlannerConfig {
            gait,
            step_length,
            heading_rad: heading_deg.to_radians(),
            length: 0.88,
            half_width: 0.259,
            kin: KinematicBox { forward: 0.5, backward: 0.5, inside: 0.4, outside: 0.4 },
            timing: Timing { initial_stance: 0.5, step_time, swing_time },
            swing_height: 0.03,
            walk_zmp: WalkZmp::Triangle,
            walk_zmp_clearance: WALK_ZMP_CLEARANCE,
            trot_zmp_band: None,
            mpc: MpcConfig { com_height: 0.50, foot_size, ..mpc },
            duration: 20.0,
            replace_tolerance: foot_size / 2.0,
            max_failed_ticks: 20,
            commands: Vec::new(),
            gait_timing: GaitTiming {
                trot: (TROT_STEP_TIME, TROT_SWING_TIME),
                walk: (WALK_STEP_TIME, WALK_SWING_TIME),
                max_step: (0.20, 0.15),
                min_step: (TROT_STEP_TIME, WALK_STEP_TIME),
                tick: 0.01,
            },
            max_acceleration: f64::INFINITY,
            walk_order: None,
            ground: None,
            recovery: None,
        }
    }
}

/// Measured or planned CoM state, m and m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComState {
    pub pos: [f64; 3],
    pub vel: [f64; 3],
}

/// The references at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// s.
    pub t: f64,
    /// CoM position, m (z = com_height).
    pub com: [f64; 3],
    /// m/s.
    pub com_vel: [f64; 3],
    /// LIP acceleration eta² (c - z), m/s².
    pub com_acc: [f64; 3],
    /// ZMP, m.
    pub zmp: [f64; 2],
    /// Centre of the ZMP's admissible square (moving constraint), m.
    pub zmp_center: [f64; 2],
    /// Foot ground points, indexed by [`Leg::index`] (LF, LH, RF, RH), m.
    pub feet: [[f64; 3]; 4],
    /// m/s.
    pub feet_vel: [[f64; 3]; 4],
    /// m/s² (the swing profile's; 0 standing).
    pub feet_acc: [[f64; 3]; 4],
    /// True for a foot on the ground.
    pub contact: [bool; 4],
    /// Duration of the current (or last) step's swing, s.
    pub swing_time: f64,
    /// The gait of the current (or last, before the first: the first) step.
    pub gait: Gait,
    /// Body yaw, rad (0 without a command schedule).
    pub yaw: f64,
    /// rad/s.
    pub yaw_rate: f64,
    /// Base (roll, pitch) reference, rad: 0 (level) unless the planner knows the ground
    /// ([`KnownGround::follow`]).
    pub attitude: [f64; 2],
}

/// What one tick did.
#[derive(Debug, Clone, PartialEq)]
pub struct TickReport {
    /// References at the tick's start time.
    pub reference: Reference,
    /// The disturbance check re-placed feet at this tick.
    pub changed: bool,
    /// Wall time of the MPC solve, µs (a speculative tick: the solve ahead plus this tick's move).
    pub solve_us: f64,
    /// The QP was solved ahead by [`Planner::speculate`] and moved to this tick's state.
    pub speculative: bool,
    pub iterations: u32,
    /// Distance of the ZMP outside its admissible square, m (0 inside).
    pub zmp_violation: f64,
    /// The QP of this tick failed (the message); the previous solution was applied.
    pub qp_failure: Option<String>,
    /// DCM change made by the MPC's projection (`mpc.project_dcm`) per axis, m: the tick planned
    /// (and the planner's LIP carries on) from the CoM velocity `v + eta · dcm_shift`.
    pub dcm_shift: [f64; 2],
}

/// The last solved QP, for ticks whose QP fails.
#[derive(Debug, Clone)]
struct LastSolution {
    t: f64,
    zmp_vel: [Vec<f64>; 2],
    footsteps: Vec<(usize, [f64; 2])>,
}

/// One planned foothold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foothold {
    /// Step that puts the foot there (None for the initial stance).
    pub step: Option<usize>,
    pub leg: Leg,
    /// m.
    pub pos: [f64; 2],
    /// True when foot replacement moved it from the nominal plan.
    pub replaced: bool,
    /// The body's yaw when the foot lands, rad (0 without a command schedule).
    pub yaw: f64,
    /// When the foot lands, s (None for the initial stance).
    pub t_touchdown: Option<f64>,
}

/// Feet at one time, [`Leg::index`] order: ground points (m), velocities (m/s), contact flags.
struct FeetAt {
    pos: [[f64; 3]; 4],
    vel: [[f64; 3]; 4],
    acc: [[f64; 3]; 4],
    contact: [bool; 4],
    swing_time: f64,
    gait: Gait,
}

/// The tick-by-tick planner.
pub struct Planner {
    cfg: PlannerConfig,
    /// Footplan and timing; foot replacements are written into it.
    timeline: fp::Timeline,
    fict: Vec<ismpc::FictitiousFoot>,
    mpc: ismpc::Mpc,
    eta: f64,
    tick: usize,
    /// CoM [x, y] as [pos, vel] at the current tick's start.
    com: [[f64; 2]; 2],
    zmp: [f64; 2],
    /// ZMP velocity applied during the current tick, m/s.
    zmp_vel: [f64; 2],
    /// (CoM, ZMP, t) at the start of the last tick, after feedback: what [`Planner::sample`] integrates from.
    segment: ([[f64; 2]; 2], [f64; 2], f64),
    changed_count: usize,
    last: Option<LastSolution>,
    failed_in_a_row: usize,
    qp_failures: usize,
    /// Extra CoM acceleration of the LIP, m/s² ([`Planner::set_external_accel`]).
    external_accel: [f64; 2],
    /// The realized command schedule of a steered plan.
    steering: Option<Steering>,
    /// The measured state for the next tick's [`Recovery`] check ([`Planner::observe`]).
    observed: Option<ComState>,
    /// [`Recovery`]'s DCM trigger may cut a step (its error fell below half the threshold since
    /// the last cut).
    cut_armed: bool,
    steps_cut: usize,
}

impl Planner {
    /// Builds the footplan, the fictitious plan and the MPC.
    pub fn new(cfg: PlannerConfig) -> Result<Planner, PlannerError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(PlannerError::InvalidConfig { name, value: v, reason: "must be finite and > 0" })
            }
        };
        positive("duration", cfg.duration)?;
        positive("mpc.dt", cfg.mpc.dt)?;
        if !(cfg.replace_tolerance.is_finite() && cfg.replace_tolerance > 0.0) {
            return Err(PlannerError::InvalidConfig {
                name: "replace_tolerance",
                value: cfg.replace_tolerance,
                reason: "must be finite and > 0",
            });
        }
        if !(cfg.walk_zmp_clearance.is_finite() && cfg.walk_zmp_clearance >= 0.0) {
            return Err(PlannerError::InvalidConfig {
                name: "walk_zmp_clearance",
                value: cfg.walk_zmp_clearance,
                reason: "must be finite and >= 0",
            });
        }
        if let Some(band) = cfg.trot_zmp_band {
            positive("trot_zmp_band", band)?;
        }
        if !(cfg.swing_height.is_finite() && cfg.swing_height >= 0.0) {
            return Err(PlannerError::InvalidConfig {
                name: "swing_height",
                value: cfg.swing_height,
                reason: "must be finite and >= 0",
            });
        }
        if let Some(r) = &cfg.recovery {
            let (pos, non_neg) = ("must be finite and > 0", "must be finite and >= 0");
            let checks = [
                ("recovery.dcm_error", r.dcm_error, r.dcm_error > 0.0, pos),
                ("recovery.landing_time", r.landing_time, r.landing_time >= 0.0, non_neg),
                ("recovery.min_swing", r.min_swing, r.min_swing > 0.0, pos),
                ("recovery.min_stance", r.min_stance, r.min_stance >= 0.0, non_neg),
            ];
            if let Some(&(name, value, _, reason)) = checks.iter().find(|c| !(c.1.is_finite() && c.2)) {
                return Err(PlannerError::InvalidConfig { name, value, reason });
            }
        }
        cfg.timing.validate()?;
        let steering = if cfg.commands.is_empty() {
            None
        } else {
            let s =
                Steering::new(&cfg.commands, cfg.timing.initial_stance, cfg.gait_timing, cfg.length, cfg.half_width)?;
            Some(s.with_max_acceleration(cfg.max_acceleration)?.with_walk_order(cfg.walk_order))
        };
        let mut cfg = cfg;
        if let Some(s) = &steering {
            // The gait steps from the first moving segment's start, after the initial stance.
            cfg.gait = s.gait;
            let (step_time, swing_time) = s.timing.of(s.gait);
            cfg.timing = fp::Timing { initial_stance: s.start, step_time, swing_time };
        }
        let kind = match cfg.gait {
            Gait::Walk => fp::GaitKind::Walk,
            _ => fp::GaitKind::Trot,
        };
        let horizon = cfg.duration + cfg.mpc.prediction_horizon as f64 * cfg.mpc.dt;
        let steps = match cfg.gait {
            Gait::Stand => 0,
            _ => ((horizon - cfg.timing.initial_stance).max(0.0) / cfg.timing.step_time).ceil() as usize + 2,
        };
        let params = fp::FootplanParams {
            kind,
            // A standing plan has no step; the footplan still wants a positive length.
            step_length: if cfg.gait == Gait::Stand { cfg.step_length.max(1e-3) } else { cfg.step_length },
            heading_rad: cfg.heading_rad,
            length: cfg.length,
            half_width: cfg.half_width,
            kin: cfg.kin,
            steps,
        };
        let plan = match &steering {
            None => fp::Footplan::new(&params)?,
            Some(s) => {
                let until = horizon + 2.0 * cfg.timing.step_time;
                let (l, b) = (cfg.length, cfg.half_width);
                let steps = steer::plan_steps(s, params.initial_feet(), &cfg.kin, l, b, until);
                fp::Footplan::from_steps(&params, params.initial_feet(), steps)?
            }
        };
        let plan = match &cfg.ground {
            Some(g) => g.clear_footholds(plan)?,
            None => plan,
        };
        let margin = cfg.mpc.foot_size / std::f64::consts::SQRT_2 + cfg.walk_zmp_clearance;
        let timeline = fp::Timeline::with_walk_zmp(plan, cfg.timing, cfg.walk_zmp, margin)?;
        let fict = timeline
            .fictitious_feet()
            .iter()
            .map(|f| ismpc::FictitiousFoot {
                center: [f.center.x, f.center.y],
                move_start: f.move_start,
                move_end: f.move_end,
            })
            .collect::<Vec<_>>();
        let mut mpc_cfg = cfg.mpc;
        mpc_cfg.limits =
            ismpc::BipedLimits::of_foot_box(cfg.kin.forward, cfg.kin.backward, cfg.kin.inside, cfg.kin.outside);
        if let Some(s) = steering.as_ref().filter(|s| s.turns()) {
            // The per-axis QP keeps axis-aligned boxes: inside the square and the kinematic box
            // turned by any planned yaw theta lie the axis-aligned ones shrunk by
            // 1 / (|cos theta| + |sin theta|), the worst of the plan's step yaws taken.
            let worst = timeline
                .plan()
                .steps()
                .iter()
                .map(|step| {
                    let th = s.yaw_at(step.start);
                    th.cos().abs() + th.sin().abs()
                })
                .fold(1.0, f64::max);
            mpc_cfg.foot_size /= worst;
            let l = &mpc_cfg.limits;
            let h = l.forward.min(l.backward).min(0.5 * l.lateral) / worst;
            mpc_cfg.limits = ismpc::BipedLimits { forward: h, backward: h, lateral: 2.0 * h };
        }
        if let Some(band) = cfg.trot_zmp_band {
            let worst = trot_diagonal_spread(timeline.plan().steps());
            if worst > 0.0 {
                mpc_cfg.foot_size = mpc_cfg.foot_size.min(2.0 * band / worst);
            }
        }
        let mpc = ismpc::Mpc::new(mpc_cfg)?;
        let eta = mpc.eta();
        let com0 = params.initial_com();
        let zmp = fict[0].center;
        Ok(Planner {
            cfg: PlannerConfig { mpc: mpc_cfg, ..cfg },
            timeline,
            fict,
            mpc,
            eta,
            tick: 0,
            com: [[com0.x, 0.0], [com0.y, 0.0]],
            zmp,
            zmp_vel: [0.0; 2],
            segment: ([[com0.x, 0.0], [com0.y, 0.0]], zmp, 0.0),
            changed_count: 0,
            last: None,
            failed_in_a_row: 0,
            steering,
            qp_failures: 0,
            external_accel: [0.0; 2],
            observed: None,
            cut_armed: true,
            steps_cut: 0,
        })
    }

    /// Sets the extra CoM acceleration of the planner's LIP, m/s² (world x, y; the disturbance
    /// `d` of `x'' = eta^2 (x - z) + d`, seed section 8.4). Every following [`Planner::tick`]
    /// advances its LIP over its `dt` with this constant acceleration, until it is set again;
    /// the default is `[0.0, 0.0]`. The MPC does not see it (it plans with `d = 0` and learns of
    /// it through the state), nor does [`Planner::sample`] between ticks.
    ///
    /// A disturbance window `[start, start + duration)` with acceleration `a` is applied as the
    /// former `PlannerConfig::disturbance` did when, before each tick, the caller sets `a` if
    /// `t >= start && t < start + duration` and `[0.0, 0.0]` otherwise, with `t` =
    /// [`Planner::time`] (the tick's time `tick_index as f64 * dt`) and `start + duration`
    /// computed in `f64` as written. A tick whose acceleration is not finite fails with
    /// [`PlannerError::InvalidConfig`] (`external_accel`) before changing anything.
    pub fn set_external_accel(&mut self, accel: [f64; 2]) {
        self.external_accel = accel;
    }

    /// The extra CoM acceleration the next ticks apply, m/s² ([`Planner::set_external_accel`]).
    pub fn external_accel(&self) -> [f64; 2] {
        self.external_accel
    }

    /// The settings in force (with the ideal biped's limits filled in).
    pub fn config(&self) -> &PlannerConfig {
        &self.cfg
    }

    /// LIP natural frequency `eta = sqrt(g / h_c)`, 1/s.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// Time of the next tick, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.cfg.mpc.dt
    }

    /// Ticks whose QP failed so far.
    pub fn qp_failures(&self) -> usize {
        self.qp_failures
    }

    /// Ticks with a foot replacement so far.
    pub fn changed_count(&self) -> usize {
        self.changed_count
    }

    /// Steps cut short so far ([`Recovery`]).
    pub fn steps_cut(&self) -> usize {
        self.steps_cut
    }

    /// Gives the next [`Planner::tick`] the measured CoM state (planner frame, m and m/s; not
    /// gated) for [`Recovery`]'s DCM check; it serves that tick only and is ignored without
    /// [`PlannerConfig::recovery`]. The MPC is not fed from it.
    pub fn observe(&mut self, state: ComState) {
        self.observed = Some(state);
    }

    /// QPs clarabel's tuned settings failed numerically and a robust re-solve solved
    /// ([`ismpc::Mpc::robust_solves`]).
    pub fn robust_solves(&self) -> usize {
        self.mpc.robust_solves()
    }

    /// Axis QPs of the MPC so far by method ([`ismpc::Mpc::qp_counts`]).
    pub fn qp_counts(&self) -> ismpc::QpCounts {
        self.mpc.qp_counts()
    }

    /// The body's planned yaw at `t`, rad (0 without a command schedule).
    pub fn yaw_at(&self, t: f64) -> f64 {
        self.steering.as_ref().map_or(0.0, |s| s.yaw_at(t))
    }

    /// The realized command schedule of a steered plan (None for the seed's plans).
    pub fn steering(&self) -> Option<&Steering> {
        self.steering.as_ref()
    }

    /// The current fictitious plan (index 0: the initial support).
    pub fn fictitious_feet(&self) -> &[ismpc::FictitiousFoot] {
        &self.fict
    }

    /// Every foothold of the current plan that is touched before `until` (s), in step order.
    pub fn footholds(&self, until: f64) -> Vec<Foothold> {
        let plan = self.timeline.plan();
        let initial = plan.initial_feet();
        let mut out: Vec<Foothold> = Leg::ALL
            .iter()
            .map(|&leg| {
                let p = initial[leg.index()];
                Foothold { step: None, leg, pos: [p.x, p.y], replaced: false, yaw: 0.0, t_touchdown: None }
            })
            .collect();
        for (k, step) in plan.steps().iter().enumerate() {
            if step.start >= until {
                break;
            }
            let yaw = self.yaw_at(step.start + step.swing);
            for &leg in &step.moving {
                let p = step.feet_after[leg.index()];
                let t_touchdown = Some(step.start + step.swing);
                out.push(Foothold { step: Some(k), leg, pos: [p.x, p.y], replaced: step.replaced, yaw, t_touchdown });
            }
        }
        out
    }

    /// Centre of the ZMP's admissible square at `t` (moving constraint included), m.
    pub fn zmp_center(&self, t: f64) -> [f64; 2] {
        ismpc::square_center(&self.fict, t)
    }

    /// One MPC tick at [`Planner::time`]: feedback, solve, disturbance check, LIP advance.
    pub fn tick(&mut self, measured: Option<&ComState>) -> Result<TickReport, PlannerError> {
        let t = self.time();
        if let Some(&value) = self.external_accel.iter().find(|a| !a.is_finite()) {
            return Err(PlannerError::InvalidConfig { name: "external_accel", value, reason: "must be finite" });
        }
        if let Some(m) = measured {
            if m.pos.iter().chain(m.vel.iter()).any(|v| !v.is_finite()) {
                return Err(PlannerError::NonFiniteMeasurement { t });
            }
            self.com = [[m.pos[0], m.vel[0]], [m.pos[1], m.vel[1]]];
        }
        let observed = self.observed.take();
        let mut cut = false;
        if let (Some(rc), Some(obs)) = (self.cfg.recovery, observed) {
            if obs.pos.iter().chain(obs.vel.iter()).any(|v| !v.is_finite()) {
                return Err(PlannerError::NonFiniteMeasurement { t });
            }
            // The measured DCM against the one the MPC plans from.
            let e = (0..2)
                .map(|a| obs.pos[a] + obs.vel[a] / self.eta - self.com[a][0] - self.com[a][1] / self.eta)
                .fold(0.0_f64, f64::hypot);
            if self.cut_armed && e > rc.dcm_error {
                cut = self.cut_step(t, &rc)?;
                self.cut_armed = !cut;
            } else if e < 0.5 * rc.dcm_error {
                self.cut_armed = true;
            }
        }
        let input = ismpc::MpcInput { t, com: self.com, zmp: self.zmp, plan: &self.fict, extra_accel: [0.0; 2] };
        let mut solved = self.mpc.solve(&input);
        if let Some(rc) = self.cfg.recovery {
            // No ZMP trajectory captures the state with these step times: try sooner ones.
            if !cut && matches!(solved, Err(ismpc::MpcError::Solver { .. })) && self.cut_step(t, &rc)? {
                let input =
                    ismpc::MpcInput { t, com: self.com, zmp: self.zmp, plan: &self.fict, extra_accel: [0.0; 2] };
                solved = self.mpc.solve(&input);
            }
        }
        let mut dcm_shift = [0.0; 2];
        let mut speculative = false;
        let (zmp_vel, footsteps, solve_us, iterations, qp_failure) = match solved {
            Ok(sol) => {
                self.failed_in_a_row = 0;
                dcm_shift = sol.dcm_shift;
                speculative = sol.speculative;
                for (axis, s) in sol.dcm_shift.iter().enumerate() {
                    self.com[axis][1] += self.eta * s;
                }
                let v = [sol.zmp_vel[0][0], sol.zmp_vel[1][0]];
                self.last = Some(LastSolution { t, zmp_vel: sol.zmp_vel, footsteps: sol.footsteps.clone() });
                (v, sol.footsteps, sol.solve_time_us + sol.ahead_us, sol.iterations, None)
            }
            Err(e @ ismpc::MpcError::Solver { .. }) => {
                self.failed_in_a_row += 1;
                self.qp_failures += 1;
                let Some(last) = &self.last else { return Err(e.into()) };
                let i = ((t - last.t) / self.cfg.mpc.dt).round() as usize;
                if self.failed_in_a_row > self.cfg.max_failed_ticks || i >= last.zmp_vel[0].len() {
                    return Err(e.into());
                }
                ([last.zmp_vel[0][i], last.zmp_vel[1][i]], last.footsteps.clone(), 0.0, 0, Some(e.to_string()))
            }
            Err(e) => return Err(e.into()),
        };
        let changed = qp_failure.is_none() && self.disturbance_check(t, &footsteps)?;
        self.lock_footsteps(t, &footsteps);
        if changed {
            self.changed_count += 1;
        }
        self.zmp_vel = zmp_vel;
        self.segment = (self.com, self.zmp, t);
        let reference = self.sample(t)?;
        let zmp_violation = self.zmp_violation(t, self.zmp);
        // Advance the planner's LIP to the next tick.
        let dt = self.cfg.mpc.dt;
        for (axis, d) in self.external_accel.into_iter().enumerate() {
            let [x, xd] = self.com[axis];
            let (x1, xd1) = ismpc::integrate(self.eta, x, xd, self.zmp[axis], self.zmp_vel[axis], d, dt);
            self.com[axis] = [x1, xd1];
            self.zmp[axis] += self.zmp_vel[axis] * dt;
        }
        self.tick += 1;
        Ok(TickReport { reference, changed, solve_us, speculative, iterations, zmp_violation, qp_failure, dcm_shift })
    }

    /// Solves the next tick's QP ahead ([`ismpc::Mpc::speculate`]) for the planner's own state
    /// at [`Planner::time`]; the next [`Planner::tick`] moves that solution to the measured
    /// state when the active set allows (else it solves afresh). Call it between two ticks,
    /// e.g. on another thread while the robot moves. Returns whether a solution was kept.
    pub fn speculate(&mut self) -> bool {
        let input =
            ismpc::MpcInput { t: self.time(), com: self.com, zmp: self.zmp, plan: &self.fict, extra_accel: [0.0; 2] };
        self.mpc.speculate(&input)
    }

    /// References at `t` within the last tick's interval `[t_k, t_k + dt]` (exact LIP closed form with
    /// the applied ZMP velocity, swing profiles). Before the first tick: the initial references.
    pub fn sample(&self, t: f64) -> Result<Reference, PlannerError> {
        if !t.is_finite() {
            return Err(PlannerError::InvalidConfig { name: "t", value: t, reason: "must be finite" });
        }
        let (com, zmp, t0) = self.segment;
        let tau = t - t0;
        let mut c = [0.0; 3];
        let mut cv = [0.0; 3];
        let mut ca = [0.0; 3];
        let mut z = [0.0; 2];
        for axis in 0..2 {
            let (x, xd) =
                ismpc::integrate(self.eta, com[axis][0], com[axis][1], zmp[axis], self.zmp_vel[axis], 0.0, tau);
            z[axis] = zmp[axis] + self.zmp_vel[axis] * tau;
            c[axis] = x;
            cv[axis] = xd;
            ca[axis] = self.eta * self.eta * (x - z[axis]);
        }
        c[2] = self.cfg.mpc.com_height;
        let mut attitude = [0.0; 2];
        if let Some(g) = &self.cfg.ground {
            // The CoM height over the support, its rate by a central difference (1 ms), and the base
            // following the plane of the feet.
            let heights = |t: f64| self.timeline.support_heights(t, &|x, y| g.height(x, y));
            let mean = |h: [f64; 4]| h.iter().sum::<f64>() / 4.0;
            let now = heights(t)?;
            c[2] += mean(now);
            let (lo, hi) = ((t - 5e-4).max(0.0), t + 5e-4);
            cv[2] = (mean(heights(hi)?) - mean(heights(lo)?)) / (hi - lo);
            attitude = quadgait_terrain::feet_plane_attitude(now, self.cfg.length, self.cfg.half_width, g.follow);
        }
        let feet = self.feet_at(t)?;
        Ok(Reference {
            t,
            com: c,
            com_vel: cv,
            com_acc: ca,
            zmp: z,
            zmp_center: self.zmp_center(t),
            feet: feet.pos,
            feet_vel: feet.vel,
            feet_acc: feet.acc,
            contact: feet.contact,
            swing_time: feet.swing_time,
            gait: feet.gait,
            yaw: self.yaw_at(t),
            yaw_rate: self.steering.as_ref().map_or(0.0, |s| s.yaw_rate_at(t)),
            attitude,
        })
    }

    /// Foot ground points, velocities and contact flags at `t` from the current footplan.
    fn feet_at(&self, t: f64) -> Result<FeetAt, PlannerError> {
        let states = match &self.cfg.ground {
            None => self.timeline.feet_at(t, self.cfg.swing_height, 0.0)?,
            Some(g) => self.timeline.feet_at_on(t, self.cfg.swing_height, &|x, y| g.height(x, y))?,
        };
        let phase = self.timeline.phase_at(t)?;
        let steps = self.timeline.plan().steps();
        // The current step, the last one after the end, the first one before the start.
        let step = match phase.step {
            Some(k) => steps.get(k),
            None if phase.completed > 0 => steps.get(phase.completed - 1),
            None => steps.first(),
        };
        Ok(FeetAt {
            pos: states.map(|f| [f.pos.x, f.pos.y, f.pos.z]),
            vel: states.map(|f| [f.vel.x, f.vel.y, f.vel.z]),
            acc: states.map(|f| [f.acc.x, f.acc.y, f.acc.z]),
            contact: Leg::ALL.map(|leg| !phase.in_air(leg)),
            swing_time: step.map_or(self.cfg.timing.swing_time, |s| s.swing),
            gait: match (self.cfg.gait, step.map(|s| s.kind)) {
                (Gait::Stand, _) => Gait::Stand,
                (_, Some(fp::GaitKind::Walk)) => Gait::Walk,
                (_, Some(fp::GaitKind::Trot)) => Gait::Trot,
                (g, None) => g,
            },
        })
    }

    /// The disturbance check and foot replacement of seed section 7; true when feet were re-placed.
    ///
    /// The MPC's first decision footstep `f_j` is compared with the centre `s_j` the footplan gives
    /// fictitious foot `j` (the support point of its stance); when `|f_j - s_j| > replace_tolerance`
    /// the moving feet of the step that shapes foot `j` (two in trot, one in walk), if they have not
    /// lifted off yet, are re-placed by the replacement QP so that `s_j` becomes `f_j`, as near as
    /// the kinematic boxes (and in trot the standing diagonal) allow
    /// ([`fp::Timeline::replacement_for`]). Later footholds of those legs keep their planned displacements, and the fictitious
    /// plan follows the new footholds. It reports `true` only when a foot really moved (> 1 mm).
    fn disturbance_check(&mut self, t: f64, footsteps: &[(usize, [f64; 2])]) -> Result<bool, PlannerError> {
        let Some(&(j, f)) = footsteps.first() else {
            return Ok(false);
        };
        let target = Vector2::from(f);
        let planned = Vector2::from(self.fict[j].center);
        if (target - planned).norm() <= self.cfg.replace_tolerance {
            return Ok(false);
        }
        let Some((k, new_after)) = self.timeline.replacement_for(j, t, &self.cfg.kin, target)? else {
            return Ok(false);
        };
        let step = &self.timeline.plan().steps()[k];
        let moved =
            step.moving.iter().map(|l| (new_after[l.index()] - step.feet_after[l.index()]).norm()).fold(0.0, f64::max);
        // Later steps keep their planned displacements; the fictitious plan follows from foot j on
        // (the feet before it are already fixed where the MPC put them).
        self.timeline.replace_landing(k, new_after)?;
        for (n, f) in self.timeline.fictitious_feet().iter().enumerate().skip(j) {
            self.fict[n].center = [f.center.x, f.center.y];
        }
        Ok(moved > 1e-3)
    }

    /// [`Recovery`]'s step timing at tick `t`: cuts the step in progress short
    /// ([`fp::Timeline::cut_step`], effective from the next tick) and moves the fictitious feet's
    /// ramps with it; the feet the MPC has fixed keep their centres. True when a step was cut.
    fn cut_step(&mut self, t: f64, rc: &Recovery) -> Result<bool, PlannerError> {
        let dt = self.cfg.mpc.dt;
        let earliest = t + rc.landing_time.max(dt);
        if self.timeline.cut_step(t, earliest, rc.min_swing, rc.min_stance)?.is_none() {
            return Ok(false);
        }
        for (f, g) in self.fict.iter_mut().zip(self.timeline.fictitious_feet()) {
            if f.move_start >= t - 1e-9 {
                f.center = [g.center.x, g.center.y];
            }
            (f.move_start, f.move_end) = (g.move_start, g.move_end);
        }
        self.steps_cut += 1;
        Ok(true)
    }

    /// IS-MPC keeps the footstep it chose: a fictitious foot whose move starts before the next tick
    /// leaves the decision variables, so it is fixed where the MPC put it (its deviation from the
    /// quadruped's support point is below `replace_tolerance`, or the feet were re-placed for it).
    ///
    /// With [`PlannerConfig::trot_zmp_band`] a trot footstep is fixed where its feet put the
    /// crossing of the diagonals instead (the MPC's choice is within `replace_tolerance` of it, or
    /// the feet were re-placed for it): that crossing lies on the line of the diagonal standing
    /// while the ZMP slides to it, the MPC's own choice up to `replace_tolerance` off it.
    fn lock_footsteps(&mut self, t: f64, footsteps: &[(usize, [f64; 2])]) {
        let next = t + self.cfg.mpc.dt;
        for &(j, f) in footsteps {
            if self.fict[j].move_start < next - 1e-9 {
                let realized = self.cfg.trot_zmp_band.and_then(|_| self.realized_trot_crossing(j));
                self.fict[j].center = realized.unwrap_or(f);
            }
        }
    }

    /// The crossing of the diagonals that the feet of the trot step ending at fictitious foot `j`
    /// make, m (None for a walk's or a stand's foot).
    fn realized_trot_crossing(&self, j: usize) -> Option<[f64; 2]> {
        let f = self.timeline.fictitious_feet().get(j)?;
        let same = |a: f64, b: f64| (a - b).abs() < 1e-9;
        let trot = self.timeline.plan().steps().iter().any(|s| {
            s.kind == fp::GaitKind::Trot && same(s.start, f.move_start) && same(s.start + s.swing, f.move_end)
        });
        trot.then_some([f.center.x, f.center.y])
    }

    /// Half side of the admissible square at `t`, m ([`ismpc::square_half`]).
    pub fn zmp_half(&self, t: f64) -> f64 {
        ismpc::square_half(&self.fict, t, self.cfg.mpc.foot_size, self.cfg.mpc.hold_size)
    }

    /// Euclidean distance from `z` to the admissible square at `t`, m (0 inside).
    pub fn zmp_violation(&self, t: f64, z: [f64; 2]) -> f64 {
        let c = self.zmp_center(t);
        let h = self.zmp_half(t);
        let dx = ((z[0] - c[0]).abs() - h).max(0.0);
        let dy = ((z[1] - c[1]).abs() - h).max(0.0);
        dx.hypot(dy)
    }
}

/// The largest `(|cos a| + |sin a|)` of the standing diagonals of `steps`' trot steps (two legs
/// moving), `a` a diagonal's direction: the factor by which an axis-aligned square centred on a
/// diagonal reaches further off its line than its half side. 0 without trot steps.
fn trot_diagonal_spread(steps: &[fp::Step]) -> f64 {
    steps
        .iter()
        .filter(|s| s.moving.len() == 2)
        .filter_map(|s| {
            let mut standing = Leg::ALL.iter().filter(|l| !s.moving.contains(l)).map(|l| s.feet_before[l.index()]);
            let d = standing.next()? - standing.next()?;
            let n = d.norm();
            (n > 0.0).then(|| (d.x.abs() + d.y.abs()) / n)
        })
        .fold(0.0, f64::max)
}
