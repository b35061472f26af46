//! The simulated world: a wall, its roadmap, and climbers stepping at a fixed rate.
//!
//! Each climber follows its D* Lite route over the shared roadmap one hop at a time. Its
//! gait ([`crate::gait`]) plans the whole hop for the body it has before anything moves:
//! where the torso goes, which limbs let go, and a clear joint-space path for each limb
//! that moves. The world then plays the plan back under the speed limits, each move eased
//! in and out ([`crate::EASE_SECONDS`]), every tick checking every link against the
//! rock. A hop the body cannot make is refused: that move
//! is blocked for this climber and D* Lite repairs the route around it. A climber with no
//! route left forgives what it gave up on a few times, then (a body with arms) climbs back
//! down to the hold it came from, retracing its moves, and goes another way; after that
//! it is [`Phase::Stuck`] with the reason.

use std::collections::VecDeque;

use glam::Vec2;
use ik::batch::ChainBatch;
use ik::{Chain, SolveParams, Solver};
use planner::{DStarLite, MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::body::{Body, Grip};
use crate::error::{Invalid, Item, invalid};
use crate::gait::{self, Crossings, Ctx, Gait, HopRefusal, Motion, Torso};
use crate::motion::{self, Ease, SWEEP_CLEARANCE, Scene, Waypoints};
use crate::scenario::{AgentSpec, HoldKind, Scenario, v};
use crate::{AgentError, Event, EventKind};

mod edit;

/// The simulation's fixed time step, in seconds (60 Hz).
pub const TICK: f32 = 1.0 / 60.0;

/// Seconds a hand waits for a hold another climber is using before it looks elsewhere.
const WAIT_LIMIT: f32 = 1.5;
/// How long a climber queues for holds other climbers keep, in seconds without reaching a
/// new hold, before it may give up ([`StuckReason::Crowded`]): it gives up only once no
/// climber at all has reached a new hold for [`NO_PROGRESS_LIMIT`] seconds, so a queue that
/// moves is waited out, however long.
pub const QUEUE_LIMIT: f32 = 30.0;
/// Seconds of climbing (rests aside) without finishing a move or repairing the route after
/// which the next hop is given up and the route repaired: no climber spends longer than
/// this without progress.
pub const NO_PROGRESS_LIMIT: f32 = 8.0;
/// How many times a climber with no route left forgives the moves and holds it gave up
/// on (other than slippery holds) before it is stuck.
const FORGIVENESS: u32 = 3;
/// The farthest any joint of a limb that holds on may move in one tick while the torso
/// shifts (a move takes several ticks; more than this is a teleport).
pub const MAX_JOINT_STEP: f32 = 2.0;
/// Hops a climber with no route left may plan beyond its limbs' human ranges.
const LOOSE_HOPS: u32 = 3;
/// Hops a climber with no uncrossed route left may plan crossing its limbs.
const TANGLE_HOPS: u32 = 1;
/// Times a climber is granted [`TANGLE_HOPS`] before it next comes nearer the finish; after
/// that its hops may cross whenever no uncrossed plan makes them, so that routing round
/// crossings never keeps it from the finish.
const TANGLE_GRANTS: u32 = 2;
/// Least distance every link keeps from the rock in every tick.
const TICK_CLEARANCE: f32 = 1e-3;
/// Holds a climber with arms remembers the way back to (see [`AgentStats::climbed_back`]).
const BACK_HOPS: usize = 3;
/// Times it climbs back before it next comes nearer the finish.
const BACK_LIMIT: u32 = 3;
/// Motions remembered since it reached its hold, beyond which it forgets the way back.
const BACK_MOTIONS: usize = 256;

/// What a climber is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Choosing its next move.
    Idle,
    /// Moving one limb along a planned path towards a pose whose free end reaches `target`.
    Limb {
        /// Which limb.
        limb: usize,
        /// The goal pose.
        goal: Vec<f32>,
        /// What the free end will grip, if anything.
        grip: Option<Grip>,
        /// Where that is.
        target: Vec2,
    },
    /// Moving the neck (and hips) while the holding limbs hold on.
    Shift {
        /// The neck's goal.
        neck: Vec2,
    },
    /// Falling after a slip, towards a lower hold.
    Fall {
        /// Translation still to go.
        remaining: Vec2,
        /// The hold it will regrip.
        regrip: MilestoneId,
    },
    /// Resting until its energy is back.
    Rest,
    /// At the finish.
    Done,
    /// No route left to the finish.
    Stuck(StuckReason),
}

/// How far [`World::new_reporting`] has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Progress {
    /// A stage of the roadmap build begins.
    Roadmap(planner::BuildStage),
    /// Placing climber `index` (of `of`) and checking that its body has a route.
    Climber {
        /// Which climber, from 0.
        index: usize,
        /// How many there are.
        of: usize,
    },
}

impl std::fmt::Display for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Roadmap(stage) => write!(f, "roadmap: {stage}"),
            Self::Climber { index, of } => {
                write!(
                    f,
                    "checking climber {} of {of} can reach the finish",
                    index + 1
                )
            }
        }
    }
}

/// Why a climber is stuck.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum StuckReason {
    /// Every route left to the finish needs a move this body could not make, a slippery
    /// hold, or a hold another climber keeps.
    NoRoute {
        /// Moves its body refused, over the whole climb.
        refused_hops: u32,
        /// Slippery holds it found.
        slippery_holds: u32,
        /// The last move it refused and why.
        last: Option<HopRefusal>,
    },
    /// It queued at least [`QUEUE_LIMIT`] seconds for holds other climbers keep, without
    /// reaching a new hold, and the whole wall stood still for [`NO_PROGRESS_LIMIT`] seconds
    /// (a jam).
    Crowded {
        /// Seconds it waited.
        waited: f32,
    },
}

impl std::fmt::Display for StuckReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoRoute {
                refused_hops,
                slippery_holds,
                last,
            } => {
                write!(
                    f,
                    "no route left to the finish ({refused_hops} moves its body could not make, {slippery_holds} slippery holds"
                )?;
                if let Some(r) = last {
                    write!(f, "; the last refused: {r}")?;
                }
                f.write_str(")")
            }
            Self::Crowded { waited } => write!(
                f,
                "waited {waited:.0} s for holds other climbers keep without reaching a new one"
            ),
        }
    }
}

/// What a climber did, for summaries and races.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentStats {
    /// Limb moves completed.
    pub moves: u32,
    /// Slips.
    pub slips: u32,
    /// Times the route was repaired (after a slip, a refused move or a busy hold).
    pub replans: u32,
    /// Rests taken.
    pub rests: u32,
    /// Stalled IK solves and limb moves stopped short (each recovered from or replanned
    /// around).
    pub stalls: u32,
    /// Moves its body refused (each blocked for it and routed around): those it found no
    /// way to make, the way with no limb crossing another first, while another route was
    /// left to try.
    pub refused_hops: u32,
    /// Planned motions stopped short in a tick because a link would have touched the rock
    /// or a holding limb could not keep its hold (each hop refused and routed around).
    pub aborted_moves: u32,
    /// The lowest energy reached.
    pub min_energy: f32,
    /// Distance climbed along the route, hold to hold.
    pub path_length: f32,
    /// When the finish was reached, in simulated seconds.
    pub finish_seconds: Option<f32>,
    /// The longest the climber went, in simulated seconds of climbing (rests aside),
    /// without finishing a limb or torso move or repairing its route.
    pub longest_without_progress: f32,
    /// Hops made beyond the limbs' human joint ranges, because the rock left no pose
    /// inside them ([`Body::relaxed`]): flagged, and counted apart from the others.
    pub relaxed_hops: u32,
    /// Hand hops made as a deliberate cross-through, the moving hand reaching past the
    /// staying one in front of the body (where no hop uncrossed could be made): their
    /// ticks are counted apart ([`crate::pose::PoseStats::cross_through`]).
    pub cross_throughs: u32,
    /// Times it climbed back down to the hold it came from, retracing its moves, where no
    /// way on was left from where it was (and then went another way).
    pub climbed_back: u32,
}

/// The motion a climber is in the middle of.
#[derive(Debug, Clone)]
enum Active {
    Swing {
        limb: usize,
        waypoints: Waypoints,
        next: usize,
        grip: Option<Grip>,
        target: Vec2,
        /// The limb's pose at the start, its grip then and where its free end was, for the
        /// way back.
        start: Vec<f32>,
        before: (Option<Grip>, Vec2),
        /// The swing's timing over its whole joint-space length, the clock's reading and
        /// the progress made so far.
        ease: Ease,
        clock: f32,
        done: f32,
    },
    Shift {
        from: Torso,
        to: Torso,
        /// The clock's reading (see [`Ease`]).
        done: f32,
        ease: Ease,
        /// The free limbs' poses at the start (`None` for the holding ones), and the poses
        /// they draw up to.
        carry_from: Vec<Option<Vec<f32>>>,
        carry: Vec<Option<Vec<f32>>>,
        /// Whether the free limbs turn with the torso.
        turn: bool,
    },
}

/// One climber.
#[derive(Debug, Clone)]
pub struct Agent {
    spec: AgentSpec,
    solver: Solver,
    body: Body,
    phase: Phase,
    planner: DStarLite,
    at: MilestoneId,
    energy: f32,
    stats: AgentStats,
    gait: Gait,
    /// The rest of the hop in hand.
    plan: VecDeque<Motion>,
    active: Option<Active>,
    /// The hop in hand, to refuse if it fails.
    hop: Option<(MilestoneId, MilestoneId)>,
    /// The limb a fall hangs from.
    fall_anchor: Option<usize>,
    rng: Pcg64,
    wait: f32,
    /// Seconds spent waiting for other climbers' holds since it last reached a new hold.
    queued: f32,
    /// The holds its motion in hand and its plan will grip (with exclusive holds).
    claims: Vec<MilestoneId>,
    /// Whether it has let the wall have its holds back (once done or stuck).
    freed: bool,
    residual: f32,
    color: [f32; 3],
    known_slippery: Vec<MilestoneId>,
    /// The planned route as it was just before the latest slip (report figure 13).
    route_before_slip: Vec<Vec2>,
    /// Holds given up on because another climber kept them: forgiven when no route is left.
    avoided: Vec<MilestoneId>,
    /// Moves the body refused: forgiven when no route is left.
    refused: Vec<(MilestoneId, MilestoneId)>,
    last_refusal: Option<HopRefusal>,
    retries: u32,
    /// The nearest it has come to the finish, in a straight line: reaching a hold nearer
    /// than that renews its forgiveness.
    best_distance: f32,
    /// Ticks of climbing since it last finished a move or repaired its route.
    since_progress: u32,
    /// Hops left that may be planned beyond the limbs' human ranges where no pose inside
    /// them makes the hop (granted once no route is left, see `no_route`).
    loose: u32,
    /// Whether that was granted since it last came nearer the finish.
    loosened: bool,
    /// Hops left that may be planned with a limb crossing another or the torso where no
    /// uncrossed plan makes the hop (granted once no route is left, see `no_route`).
    tangle: u32,
    /// Whether a hop was refused since that was last granted because every plan for it
    /// crossed the limbs.
    tangle_refused: bool,
    /// Times `tangle` was granted since it last came nearer the finish.
    tangle_grants: u32,
    /// The crossings (bits as [`crate::pose::crossing_pairs`]) of the deliberate
    /// cross-through it is in: set by a hop planned as one, kept while the next plans
    /// cross nothing else, cleared by a plan that may cross anything or crosses nothing.
    pub(crate) cross_through: u64,
    /// The way back: the motions that undo what it did since it reached its hold, the last
    /// first (only bodies with arms remember it).
    back_now: Vec<Motion>,
    /// For the holds before, the most recent last: the hold, the gait then, and the
    /// motions that undo the way from there to the next hold.
    back_hops: VecDeque<(MilestoneId, Gait, Vec<Motion>)>,
    /// The gait as it was when it reached its hold.
    arrived_gait: Gait,
    /// While it climbs back: the hold it climbs back to, the one it leaves and the gait it
    /// had there.
    climbing_back: Option<(MilestoneId, MilestoneId, Gait)>,
    /// Times it climbed back since it last came nearer the finish.
    backs: u32,
    /// The moves it climbed back from: never tried again (unlike `refused`).
    pub(crate) backed: Vec<(MilestoneId, MilestoneId)>,
}

/// Checks what a climber's own planner said to an update (a block, an unblock, a move)
/// made where the tick cannot return an error. A milestone that the wall's editor removed
/// since has taken its edges with it, so there is nothing left to update; any other error
/// means the planner was handed another roadmap, a bug.
fn planner_updated(result: Result<(), planner::PlannerError>, what: &str) {
    match result {
        Ok(()) | Err(planner::PlannerError::UnknownMilestone(_)) => {}
        Err(e) => debug_assert!(false, "{what}: {e}"),
    }
}

impl Agent {
    /// Forgets the way back (after a slip, a fall or an edit of the wall or the body,
    /// which it cannot retrace).
    pub(crate) fn forget_back(&mut self) {
        self.back_now.clear();
        self.back_hops.clear();
        self.climbing_back = None;
        self.arrived_gait = self.gait;
    }

    /// Remembers the motion that undoes the one in hand as far as it went: a swing back
    /// through the waypoints it passed (`reached` of them, the pose now aside) to its start
    /// and its grip then, or a shift back along its line, the free limbs drawn back as
    /// they were.
    fn remember_active(&mut self, reached: usize) {
        let undo = match &self.active {
            Some(Active::Swing {
                limb,
                waypoints,
                start,
                before,
                ..
            }) => Motion::Swing {
                limb: *limb,
                waypoints: waypoints[..reached.min(waypoints.len())]
                    .iter()
                    .rev()
                    .cloned()
                    .chain(std::iter::once(start.clone()))
                    .collect(),
                grip: before.0,
                target: before.1,
            },
            Some(Active::Shift {
                from,
                carry_from,
                turn,
                ..
            }) => Motion::Shift {
                to: *from,
                carry: carry_from.clone(),
                turn: *turn,
            },
            None => return,
        };
        self.remember_back(undo);
    }

    /// Remembers the motion that undoes one it made, unless it is climbing back.
    fn remember_back(&mut self, undo: Motion) {
        if self.climbing_back.is_some()
            || !matches!(self.gait, Gait::TwoArm { .. } | Gait::FourLimb { .. })
        {
            return;
        }
        if self.back_now.len() >= BACK_MOTIONS {
            self.forget_back();
            return;
        }
        self.back_now.push(undo);
    }

    /// Forgives the moves its body refused (they may go another way now) and counts the
    /// route repaired.
    fn forgive_refused(&mut self, roadmap: &Roadmap) {
        for (x, y) in std::mem::take(&mut self.refused) {
            let unblocked = self.planner.unblock_edge(roadmap, x, y);
            planner_updated(unblocked, "unblocking a refused move");
        }
        self.stats.replans += 1;
        self.since_progress = 0;
    }

    /// Forgives the holds it routed round because other climbers kept them.
    fn forgive_avoided(&mut self, roadmap: &Roadmap) {
        for h in std::mem::take(&mut self.avoided) {
            let unblocked = self.planner.unblock(roadmap, h);
            planner_updated(unblocked, "unblocking an avoided hold");
        }
    }

    /// The agent's scenario entry.
    #[must_use]
    pub fn spec(&self) -> &AgentSpec {
        &self.spec
    }

    /// Its name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Its IK solver.
    #[must_use]
    pub fn solver(&self) -> Solver {
        self.solver
    }

    /// Its body now.
    #[must_use]
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// What it is doing.
    #[must_use]
    pub fn phase(&self) -> &Phase {
        &self.phase
    }

    /// Why it is stuck, if it is.
    #[must_use]
    pub fn stuck_reason(&self) -> Option<StuckReason> {
        match self.phase {
            Phase::Stuck(r) => Some(r),
            _ => None,
        }
    }

    /// Its statistics.
    #[must_use]
    pub fn stats(&self) -> &AgentStats {
        &self.stats
    }

    /// Its energy now.
    #[must_use]
    pub fn energy(&self) -> f32 {
        self.energy
    }

    /// Its full energy.
    #[must_use]
    pub fn max_energy(&self) -> f32 {
        self.spec.energy
    }

    /// The milestone it climbs from (its latest hold).
    #[must_use]
    pub fn milestone(&self) -> MilestoneId {
        self.at
    }

    /// The residual of its latest IK solve.
    #[must_use]
    pub fn residual(&self) -> f32 {
        self.residual
    }

    /// The slippery holds it has found.
    #[must_use]
    pub fn known_slippery(&self) -> &[MilestoneId] {
        &self.known_slippery
    }

    /// The moves its body refused that it still avoids, as milestone pairs.
    #[must_use]
    pub fn refused_hops(&self) -> &[(MilestoneId, MilestoneId)] {
        &self.refused
    }

    /// Its planned route, as positions from its hold at the time to the finish, just before
    /// its latest slip; empty if it has not slipped. With [`Agent::planned_path`] it shows
    /// the path before and after a slip (report figure 13).
    #[must_use]
    pub fn route_before_slip(&self) -> &[Vec2] {
        &self.route_before_slip
    }

    /// Whether it reached the finish.
    #[must_use]
    pub fn finished(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Whether it is done or stuck.
    #[must_use]
    pub fn is_over(&self) -> bool {
        matches!(self.phase, Phase::Done | Phase::Stuck(_))
    }

    /// Its planned route from its current milestone.
    #[must_use]
    pub fn planned_path(&self, roadmap: &Roadmap) -> Option<planner::Path> {
        self.planner.path(roadmap)
    }

    /// Its colour for the renderer: its own colour at full energy, fading to a tired red
    /// as energy runs out.
    #[must_use]
    pub fn color(&self) -> [f32; 3] {
        energy_color(self.color, self.energy / self.spec.energy)
    }

    /// For a single 2-link body: the configuration `(θ₁, θ₂)` now and the goal of the
    /// current move, for plotting the configuration space (report figure 6).
    #[must_use]
    pub fn configuration(&self) -> Option<([f32; 2], Option<[f32; 2]>)> {
        let limb = self.body.limbs.first()?;
        if self.body.limbs.len() != 1 || limb.chain.len() != 2 {
            return None;
        }
        let now = [limb.chain.angles()[0], limb.chain.angles()[1]];
        let goal = match &self.phase {
            Phase::Limb { goal, .. } => Some([goal[0], goal[1]]),
            _ => None,
        };
        Some((now, goal))
    }

    fn agility(&self) -> f32 {
        let t = &self.spec.tuning;
        let span = (self.spec.energy - t.rest_threshold).max(1e-6);
        let level = ((self.energy - t.rest_threshold) / span).clamp(0.0, 1.0);
        t.tired_speed + (1.0 - t.tired_speed) * level
    }

    /// The torso pose after this tick of the shift in hand, if it is shifting.
    fn shift_step(&self) -> Option<(Torso, f32, bool)> {
        let Some(Active::Shift {
            from,
            to,
            done,
            ease,
            ..
        }) = &self.active
        else {
            return None;
        };
        let speed = self.spec.tuning.body_speed * self.agility();
        let done = (done + speed * TICK).min(ease.span());
        let torso = from.lerp(*to, ease.fraction(done));
        Some((torso, done, done >= ease.span()))
    }
}

/// Blends a colour towards a tired red as `level` (energy over full energy) falls.
#[must_use]
pub fn energy_color(base: [f32; 3], level: f32) -> [f32; 3] {
    let l = level.clamp(0.0, 1.0);
    let tired = [0.85, 0.15, 0.1];
    [
        tired[0] + (base[0] - tired[0]) * l,
        tired[1] + (base[1] - tired[1]) * l,
        tired[2] + (base[2] - tired[2]) * l,
    ]
}

const PALETTE: [[f32; 3]; 6] = [
    [0.2, 0.5, 0.95],
    [0.95, 0.6, 0.1],
    [0.3, 0.8, 0.35],
    [0.75, 0.3, 0.85],
    [0.1, 0.8, 0.8],
    [0.9, 0.85, 0.2],
];

/// The world: a wall, its roadmap and its climbers.
#[derive(Debug, Clone)]
pub struct World {
    scenario: Scenario,
    seed: u64,
    roadmap: Roadmap,
    /// The milestone of each scenario hold, by the hold's index.
    hold_ids: Vec<MilestoneId>,
    finish: MilestoneId,
    slippery: Vec<bool>,
    agents: Vec<Agent>,
    ticks: u64,
    /// The tick on which a climber last reached a new hold.
    last_arrival: u64,
    accumulator: f32,
    events: Vec<Event>,
    occupancy: Vec<Option<usize>>,
    /// Which climber has planned to grip each milestone next (with exclusive holds).
    claims: Vec<Option<usize>>,
    gusts: Vec<f32>,
    tracking: Tracking,
    scratch: Scratch,
}

/// Buffers a shift tick reuses instead of allocating.
#[derive(Debug, Clone, Default)]
struct Scratch {
    poses: Vec<Vec<f32>>,
    points: Vec<Vec2>,
    let_go: Vec<usize>,
    claims: Vec<MilestoneId>,
}

/// This tick's IK for every limb that holds on while its body shifts, solved as batches
/// (one per solver and link count) before the climbers move.
#[derive(Debug, Clone, Default)]
struct Tracking {
    batches: Vec<(Solver, ChainBatch, bool)>,
    /// Per agent and limb: the batch and the chain's index in it.
    slots: Vec<[Option<(usize, usize)>; 4]>,
}

impl Tracking {
    /// The solved batch chain of `limb` of agent `i`, if it was batched and solved.
    fn get(&self, i: usize, limb: usize) -> Option<(&ChainBatch, usize)> {
        let (b, ci) = (*self.slots.get(i)?.get(limb)?)?;
        let (_, batch, solved) = self.batches.get(b)?;
        solved.then_some((batch, ci))
    }
}

/// Where a grip holds on, if anywhere.
fn grip_position(roadmap: &Roadmap, grip: Option<Grip>) -> Option<Vec2> {
    match grip {
        Some(Grip::Hold(h)) => roadmap.position(h),
        Some(Grip::Point(p)) => Some(p),
        None => None,
    }
}

/// The solve parameters of a limb that holds on while the body moves: few iterations from
/// the last tick's pose, which is already close.
pub(crate) fn tracking_params() -> SolveParams {
    SolveParams {
        max_iterations: 40,
        max_restarts: 1,
        ..SolveParams::default()
    }
}

/// Whether any link of a chain comes within [`TICK_CLEARANCE`] of an obstacle.
fn chain_touches(obstacles: &[Obstacle], chain: &Chain) -> bool {
    if obstacles.is_empty() {
        return false;
    }
    let p = chain.joint_positions();
    p.windows(2).any(|w| {
        obstacles
            .iter()
            .any(|o| o.distance_to_segment(w[0], w[1]) <= TICK_CLEARANCE)
    })
}

/// Whether the torso (neck to hips, neck to head) comes within [`TICK_CLEARANCE`].
fn torso_touches(obstacles: &[Obstacle], torso: Torso, length: f32) -> bool {
    !obstacles.is_empty()
        && gait::torso_segments(torso, length).iter().any(|&(p, q)| {
            obstacles
                .iter()
                .any(|o| o.distance_to_segment(p, q) <= TICK_CLEARANCE)
        })
}

/// Whether moving `body` rigidly by `d` keeps every part clear all the way (conservative
/// advancement: a pose at distance `r` may move `r` before it could touch).
fn translation_clear(scene: &Scene, body: &Body, torso_len: f32, d: Vec2) -> bool {
    if scene.is_empty() {
        return true;
    }
    let total = d.length();
    let torso = Torso::of(body);
    let mut t = 0.0_f32;
    loop {
        let off = d * t;
        let mut least = body
            .segments()
            .map(|(a, b)| scene.segment_distance(a + off, b + off))
            .fold(f32::INFINITY, f32::min);
        if body.limbs.len() >= 2 {
            for (a, b) in gait::torso_segments(torso, torso_len) {
                least = least.min(scene.segment_distance(a + off, b + off));
            }
        }
        if least <= SWEEP_CLEARANCE {
            return false;
        }
        if t >= 1.0 {
            return true;
        }
        t = (t + ((least - 0.5 * SWEEP_CLEARANCE) / total.max(1e-6)).max(1e-4)).min(1.0);
    }
}

/// A memo of which moves a body can make at all, shared by the climbers with that body.
type HopMemo = std::collections::HashMap<(u32, u32), Result<(), HopRefusal>>;

impl World {
    /// Builds the world of a scenario with a seed (slippery milestones, first arms, gusts).
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for an invalid scenario, a climber whose body has no clear
    /// pose on its start hold, or one with no route its body can climb (naming the move it
    /// cannot make and why); [`AgentError::Planner`] if the roadmap cannot be built.
    pub fn new(scenario: Scenario, seed: u64) -> Result<Self, AgentError> {
        Self::new_reporting(scenario, seed, &mut |_| {})
    }

    /// [`World::new`], telling `report` how far it has come: each stage of the roadmap
    /// build, then each climber whose route is checked. A large wall or crowd takes
    /// seconds; `sandbox validate` and `run` show this on stderr.
    ///
    /// ```
    /// use agents::{Progress, Scenario, World};
    /// let mut seen = Vec::new();
    /// let world = World::new_reporting(Scenario::crowd(3, true), 1, &mut |p| seen.push(p))?;
    /// assert_eq!(seen.last(), Some(&Progress::Climber { index: 2, of: 3 }));
    /// # Ok::<(), agents::AgentError>(())
    /// ```
    ///
    /// # Errors
    /// As [`World::new`].
    pub fn new_reporting(
        scenario: Scenario,
        seed: u64,
        report: &mut dyn FnMut(Progress),
    ) -> Result<Self, AgentError> {
        scenario.validate()?;
        let obstacles = scenario.planner_obstacles()?;
        let r = scenario.roadmap;
        let wall = Wall {
            holds: scenario.holds.iter().map(|h| v(h.pos)).collect(),
            obstacles,
            sampling: (r.samples > 0).then_some(Sampling {
                count: r.samples,
                min: v(scenario.bounds.min),
                max: v(scenario.bounds.max),
                min_spacing: r.min_spacing,
                seed: r.seed,
            }),
        };
        let params = RoadmapParams {
            min_edge: r.min_edge,
            max_edge: r.max_edge,
            extra_edges: r.extra_edges,
        };
        let roadmap = Roadmap::build_reporting(&wall, params, &mut |s| {
            report(Progress::Roadmap(s));
        })
        .map_err(|e| match e {
            // The planner names the hold by its index among the milestones, which the holds
            // start: the scenario's index.
            planner::PlannerError::HoldInsideObstacle { hold, .. }
            | planner::PlannerError::DuplicateHold { hold, .. } => invalid(Item::Hold(hold), e),
            other => AgentError::Planner(other),
        })?;
        let finish = MilestoneId(
            scenario
                .holds
                .iter()
                .position(|h| h.kind == HoldKind::Finish)
                .ok_or_else(|| invalid(Item::Scenario, "no finish hold"))? as u32,
        );
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x5111_9933_A5A5_0F0F);
        let holds = crate::scenario::HoldIndex::new(&scenario.holds);
        let starts: Vec<usize> = scenario
            .agents
            .iter()
            .filter_map(|a| holds.at(a.start))
            .collect();
        let mut is_start = vec![false; roadmap.id_bound()];
        for &s in &starts {
            is_start[s] = true;
        }
        let mut slippery = vec![false; roadmap.id_bound()];
        for (i, s) in slippery.iter_mut().enumerate() {
            let drawn = rng.random::<f32>() < scenario.slip_probability;
            let marked = scenario
                .holds
                .get(i)
                .is_some_and(|h| h.kind == HoldKind::Slippery);
            let fixed = i == finish.index()
                || is_start[i]
                || scenario
                    .holds
                    .get(i)
                    .is_some_and(|h| h.kind != HoldKind::Normal);
            *s = marked || (drawn && !fixed);
        }
        let gusts: Vec<f32> = (0..64).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut agents = Vec::new();
        let mut memos: Vec<(crate::BodySpec, Solver, HopMemo)> = Vec::new();
        // With exclusive holds, a climber's feet start on holds no other climber starts on
        // or already grips, where there are such holds.
        let mut taken = if scenario.exclusive_holds {
            is_start
        } else {
            vec![false; roadmap.id_bound()]
        };
        for (index, spec) in scenario.agents.iter().enumerate() {
            report(Progress::Climber {
                index,
                of: scenario.agents.len(),
            });
            let item = || Item::Agent {
                index,
                name: spec.name.clone(),
            };
            let start = MilestoneId(starts[index] as u32);
            if !roadmap.connected(start, finish) {
                return Err(invalid(
                    item(),
                    format!(
                        "no route from its start hold {:?} to the finish hold; check max_edge and the obstacles",
                        spec.start
                    ),
                ));
            }
            let solver = spec.solver;
            let position = roadmap
                .position(start)
                .ok_or(AgentError::UnknownAgent(index))?;
            let mut agent_rng =
                Pcg64::seed_from_u64(seed.wrapping_mul(1_000_003).wrapping_add(index as u64));
            let k = if let Some(k) = memos
                .iter()
                .position(|(b, s, _)| *b == spec.body && *s == solver)
            {
                k
            } else {
                memos.push((spec.body.clone(), solver, HopMemo::new()));
                memos.len() - 1
            };
            let memo = &mut memos[k].2;
            let first_hand = usize::from(agent_rng.random_bool(0.5));
            let free =
                |h: MilestoneId| h == start || !taken.get(h.index()).copied().unwrap_or(true);
            let mut place = |foothold: &dyn Fn(MilestoneId) -> bool| {
                gait::start_body(
                    &mut Ctx {
                        roadmap: &roadmap,
                        spec: &spec.body,
                        tuning: &spec.tuning,
                        solver,
                        wind: Vec2::ZERO,
                        rng: &mut agent_rng,
                        foothold,
                        crossings: Crossings::Any,
                        crossed_through: 0,
                        roundabout: true,
                    },
                    start,
                    position,
                )
            };
            let body = place(&free).or_else(|_| place(&|_| true)).map_err(|e| {
                invalid(
                    item(),
                    format!(
                        "no pose on its start hold ({}, {}) clears the obstacles: {e}",
                        position.x, position.y
                    ),
                )
            })?;
            if scenario.exclusive_holds {
                for limb in &body.limbs {
                    if let Some(Grip::Hold(h)) = limb.grip
                        && let Some(t) = taken.get_mut(h.index())
                    {
                        *t = true;
                    }
                }
            }
            check_route(&roadmap, item(), spec, solver, memo, start, finish)?;
            let planner = DStarLite::new(&roadmap, start, finish)?;
            let gait = Gait::of(&spec.body, first_hand);
            agents.push(Agent {
                gait,
                spec: spec.clone(),
                solver,
                body,
                phase: if start == finish {
                    Phase::Done
                } else {
                    Phase::Idle
                },
                planner,
                at: start,
                energy: spec.energy,
                stats: AgentStats {
                    min_energy: spec.energy,
                    finish_seconds: (start == finish).then_some(0.0),
                    ..AgentStats::default()
                },
                plan: VecDeque::new(),
                active: None,
                hop: None,
                fall_anchor: None,
                rng: agent_rng,
                wait: 0.0,
                queued: 0.0,
                claims: Vec::new(),
                freed: false,
                residual: 0.0,
                color: spec.color.unwrap_or(PALETTE[index % PALETTE.len()]),
                known_slippery: Vec::new(),
                route_before_slip: Vec::new(),
                avoided: Vec::new(),
                refused: Vec::new(),
                last_refusal: None,
                retries: 0,
                best_distance: f32::INFINITY,
                since_progress: 0,
                loose: 0,
                loosened: false,
                tangle: 0,
                tangle_refused: false,
                tangle_grants: 0,
                cross_through: 0,
                back_now: Vec::new(),
                back_hops: VecDeque::new(),
                arrived_gait: gait,
                climbing_back: None,
                backs: 0,
                backed: Vec::new(),
            });
        }
        let mut world = Self {
            occupancy: vec![None; roadmap.id_bound()],
            claims: vec![None; roadmap.id_bound()],
            tracking: Tracking::default(),
            scratch: Scratch::default(),
            hold_ids: (0..scenario.holds.len() as u32).map(MilestoneId).collect(),
            scenario,
            seed,
            roadmap,
            finish,
            slippery,
            agents,
            ticks: 0,
            last_arrival: 0,
            accumulator: 0.0,
            events: Vec::new(),
            gusts,
        };
        for i in 0..world.agents.len() {
            world.occupy_grips(i);
        }
        Ok(world)
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The seed.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The roadmap.
    #[must_use]
    pub fn roadmap(&self) -> &Roadmap {
        &self.roadmap
    }

    /// The finish milestone.
    #[must_use]
    pub fn finish(&self) -> MilestoneId {
        self.finish
    }

    /// Whether a milestone is slippery (the truth, which climbers learn by grabbing it).
    #[must_use]
    pub fn is_slippery(&self, id: MilestoneId) -> bool {
        self.slippery.get(id.index()).copied().unwrap_or(false)
    }

    /// The climbers.
    #[must_use]
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Simulated seconds so far.
    #[must_use]
    pub fn time(&self) -> f32 {
        self.ticks as f32 * TICK
    }

    /// Fixed ticks run so far.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Whether every climber is done or stuck.
    #[must_use]
    pub fn is_over(&self) -> bool {
        self.agents.iter().all(Agent::is_over)
    }

    /// Sets a climber's energy (clamped to `0..=full`).
    ///
    /// # Errors
    /// [`AgentError::UnknownAgent`] or [`AgentError::Invalid`] for a non-finite value.
    pub fn set_energy(&mut self, agent: usize, energy: f32) -> Result<(), AgentError> {
        if !energy.is_finite() {
            return Err(Invalid::new(Item::Scenario, "is not finite")
                .field("energy")
                .value(energy)
                .into());
        }
        let a = self
            .agents
            .get_mut(agent)
            .ok_or(AgentError::UnknownAgent(agent))?;
        a.energy = energy.clamp(0.0, a.spec.energy);
        a.stats.min_energy = a.stats.min_energy.min(a.energy);
        Ok(())
    }

    /// Sets the wind's steady strength and direction (radians), in the scenario too, so
    /// the wall saves with it.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for a negative or non-finite value.
    pub fn set_wind(&mut self, strength: f32, direction: f32) -> Result<(), AgentError> {
        if !(strength.is_finite() && strength >= 0.0 && direction.is_finite()) {
            return Err(invalid(
                Item::Wind,
                format!(
                    "strength {strength} and direction {direction} must be finite, strength >= 0"
                ),
            ));
        }
        self.scenario.wind.strength = strength;
        self.scenario.wind.direction = direction;
        Ok(())
    }

    /// The wind now: steady plus a smooth, seeded gust.
    #[must_use]
    pub fn wind(&self) -> Vec2 {
        let t = self.time() * 0.7;
        let i = t.floor() as usize;
        let f = t - t.floor();
        let (a, b) = (
            self.gusts[i % self.gusts.len()],
            self.gusts[(i + 1) % self.gusts.len()],
        );
        let smooth = f * f * (3.0 - 2.0 * f);
        let gust = a + (b - a) * smooth;
        let w = &self.scenario.wind;
        Vec2::from_angle(w.direction) * (w.strength + w.gusts * gust).max(0.0)
    }

    /// Takes the events emitted since the last call.
    pub fn drain_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    /// Advances by `dt` seconds of real time: runs as many fixed ticks as fit, carrying the
    /// rest to the next call. The motion depends only on the number of ticks, so a viewer
    /// at any frame rate sees the same climb. Returns the ticks run.
    pub fn step(&mut self, dt: f32) -> u32 {
        if !dt.is_finite() || dt <= 0.0 {
            return 0;
        }
        self.accumulator += dt;
        let mut n = 0;
        while self.accumulator >= TICK {
            self.accumulator -= TICK;
            self.tick();
            n += 1;
        }
        n
    }

    /// One fixed tick.
    pub fn tick(&mut self) {
        self.ticks += 1;
        let wind = self.wind();
        self.track_shifts();
        for i in 0..self.agents.len() {
            self.tick_agent(i, wind);
        }
    }

    /// Solves, as batches, the IK of every holding limb of every shifting body for this
    /// tick; [`World::shift`] reads the results. A shift only moves its own body, so solving
    /// all of them before the climbers move gives what solving each in turn would. Limbs of
    /// closed-form climbers are solved one by one instead, each keeping its own elbow.
    fn track_shifts(&mut self) {
        let tracking = &mut self.tracking;
        for (_, batch, solved) in &mut tracking.batches {
            batch.clear();
            *solved = false;
        }
        tracking.slots.clear();
        tracking.slots.resize(self.agents.len(), [None; 4]);
        for (i, a) in self.agents.iter().enumerate() {
            if a.solver == Solver::ClosedForm {
                continue;
            }
            let Some((torso, _, _)) = a.shift_step() else {
                continue;
            };
            let roles = a.spec.body.roles();
            let tail = torso.tail(a.spec.body.torso_length());
            for (k, limb) in a.body.limbs.iter().enumerate().take(4) {
                let Some(target) = grip_position(&self.roadmap, limb.grip) else {
                    continue;
                };
                let base = if roles[k].is_leg() { tail } else { torso.neck };
                let links = limb.chain.len();
                let found = tracking
                    .batches
                    .iter()
                    .position(|(s, batch, _)| *s == a.solver && batch.links() == links);
                let b = if let Some(b) = found {
                    b
                } else {
                    let Ok(batch) = ChainBatch::new(links) else {
                        continue;
                    };
                    tracking.batches.push((a.solver, batch, false));
                    tracking.batches.len() - 1
                };
                if let Ok(ci) = tracking.batches[b]
                    .1
                    .push_with_base(&limb.chain, base, target)
                {
                    tracking.slots[i][k] = Some((b, ci));
                }
            }
        }
        let params = tracking_params();
        for (solver, batch, solved) in &mut tracking.batches {
            if !batch.is_empty() {
                *solved = batch.solve(*solver, &params).is_ok();
            }
        }
    }

    /// Standings: finished climbers by finish time, then the others by distance to the
    /// finish. The first is the winner if it finished.
    #[must_use]
    pub fn standings(&self) -> Vec<usize> {
        // Without a finish hold (an edit in progress) nobody is nearer than anybody.
        let goal = self.roadmap.position(self.finish);
        let mut order: Vec<usize> = (0..self.agents.len()).collect();
        let key = |i: &usize| {
            let a = &self.agents[*i];
            let reach = a
                .body
                .limbs
                .iter()
                .map(|l| goal.map_or(f32::INFINITY, |g| l.chain.end_effector().distance(g)))
                .fold(f32::INFINITY, f32::min);
            (a.stats.finish_seconds.unwrap_or(f32::INFINITY), reach)
        };
        order.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.total_cmp(&kb.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(a.cmp(b))
        });
        order
    }

    /// The winner: the first climber to finish.
    #[must_use]
    pub fn winner(&self) -> Option<usize> {
        self.standings()
            .first()
            .copied()
            .filter(|&i| self.agents[i].finished())
    }

    /// Appends one line per limb with the time, agent, limb and every joint position.
    pub fn write_trace(&self, out: &mut String) {
        for (i, a) in self.agents.iter().enumerate() {
            for (l, limb) in a.body.limbs.iter().enumerate() {
                out.push_str(&[self.ticks.to_string(), i.to_string(), l.to_string()].join(" "));
                for p in limb.chain.joint_positions() {
                    out.push(' ');
                    out.push_str(&p.x.to_string());
                    out.push(',');
                    out.push_str(&p.y.to_string());
                }
                out.push('\n');
            }
        }
    }

    fn emit(&mut self, agent: usize, kind: EventKind) {
        self.events.push(Event {
            time: self.time(),
            agent,
            kind,
        });
    }

    fn position(&self, id: MilestoneId) -> Option<Vec2> {
        self.roadmap.position(id)
    }

    /// Gives back every hold climber `i` occupies.
    fn free_holds(&mut self, i: usize) {
        for slot in &mut self.occupancy {
            if *slot == Some(i) {
                *slot = None;
            }
        }
    }

    /// Marks the holds climber `i` grips as its own.
    fn occupy_grips(&mut self, i: usize) {
        for limb in 0..self.agents[i].body.limbs.len() {
            if let Some(Grip::Hold(h)) = self.agents[i].body.limbs[limb].grip
                && let Some(slot) = self.occupancy.get_mut(h.index())
            {
                *slot = Some(i);
            }
        }
    }

    fn tick_agent(&mut self, i: usize, wind: Vec2) {
        let a = &mut self.agents[i];
        if !matches!(a.phase, Phase::Done | Phase::Stuck(_) | Phase::Rest) {
            a.since_progress += 1;
            let t = a.since_progress as f32 * TICK;
            a.stats.longest_without_progress = a.stats.longest_without_progress.max(t);
        }
        match self.agents[i].phase {
            Phase::Done | Phase::Stuck(_) => {}
            Phase::Rest => {
                let a = &mut self.agents[i];
                a.energy = (a.energy + a.spec.tuning.recovery * TICK).min(a.spec.energy);
                if a.energy >= a.spec.energy {
                    a.phase = Phase::Idle;
                    self.emit(i, EventKind::RestEnd);
                }
            }
            Phase::Fall { remaining, regrip } => self.fall(i, remaining, regrip),
            Phase::Idle | Phase::Limb { .. } | Phase::Shift { .. } => self.drive(i, wind),
        }
        if self.scenario.exclusive_holds {
            self.sync_claims(i);
        }
    }

    /// Keeps the world's claims in step with what climber `i` is about to grip: the hold
    /// its motion in hand reaches for, the holds its plan grips, the hop's target and the
    /// hold a fall lands on. Others treat a claimed hold as taken, so climbers that plan at
    /// once do not reach for the same hold. A climber that is done or stuck lets go of its claims and its holds: it
    /// has topped out or been lowered off, and holds nobody up.
    fn sync_claims(&mut self, i: usize) {
        let a = &self.agents[i];
        let over = matches!(a.phase, Phase::Done | Phase::Stuck(_));
        let want = &mut self.scratch.claims;
        want.clear();
        if !over {
            if let Some(Active::Swing {
                grip: Some(Grip::Hold(h)),
                ..
            }) = a.active
            {
                want.push(h);
            }
            for m in &a.plan {
                if let Motion::Swing {
                    grip: Some(Grip::Hold(h)),
                    ..
                } = m
                {
                    want.push(*h);
                }
            }
            want.extend(a.hop.map(|(_, to)| to));
            if let Phase::Fall { regrip, .. } = a.phase {
                want.push(regrip);
            }
            want.retain(|&h| h != self.finish);
        }
        if *want != a.claims {
            let a = &mut self.agents[i];
            for h in a.claims.drain(..) {
                if let Some(slot) = self.claims.get_mut(h.index())
                    && *slot == Some(i)
                {
                    *slot = None;
                }
            }
            for &h in want.iter() {
                if let Some(slot) = self.claims.get_mut(h.index())
                    && slot.is_none()
                {
                    *slot = Some(i);
                }
            }
            a.claims.extend_from_slice(want);
        }
        if over && !self.agents[i].freed {
            self.agents[i].freed = true;
            self.free_holds(i);
        }
    }

    /// Runs the climber's plan: starts its next motion when none is in hand (planning the
    /// next hop when the plan is empty), then advances the motion by one tick.
    fn drive(&mut self, i: usize, wind: Vec2) {
        if self.agents[i].active.is_none() && !self.start_next(i, wind) {
            return;
        }
        match self.agents[i].active {
            Some(Active::Swing { .. }) => self.swing(i, wind),
            Some(Active::Shift { .. }) => self.shift(i),
            None => {}
        }
    }

    /// Starts the next motion of the plan; `false` when none started this tick (a rest, a
    /// wait, a refused hop, no route).
    fn start_next(&mut self, i: usize, wind: Vec2) -> bool {
        for _ in 0..8 {
            let a = &mut self.agents[i];
            if a.spec.tuning.energy_enabled && a.energy <= a.spec.tuning.rest_threshold {
                a.stats.rests += 1;
                a.phase = Phase::Rest;
                self.emit(i, EventKind::RestStart);
                return false;
            }
            let Some(motion) = self.agents[i].plan.pop_front() else {
                if !self.decide(i, wind) {
                    return false;
                }
                continue;
            };
            match motion {
                Motion::Lift { limb } => {
                    let a = &mut self.agents[i];
                    let l = &a.body.limbs[limb];
                    if let Some(grip) = l.grip {
                        // Back: the limb takes its grip again where it is.
                        let undo = Motion::Swing {
                            limb,
                            waypoints: vec![l.chain.angles().to_vec()],
                            grip: Some(grip),
                            target: l.chain.end_effector(),
                        };
                        a.remember_back(undo);
                    }
                    self.release(i, limb);
                }
                Motion::Pivot => {
                    let a = &mut self.agents[i];
                    a.gait.after_grab(&mut a.body, 0);
                }
                Motion::Swing {
                    limb,
                    waypoints,
                    grip,
                    target,
                } => {
                    let l = &self.agents[i].body.limbs[limb];
                    let start = l.chain.angles().to_vec();
                    let before = (l.grip, l.chain.end_effector());
                    if self.agents[i].body.limbs[limb].grip.is_some() {
                        self.release(i, limb);
                    }
                    let a = &mut self.agents[i];
                    a.phase = Phase::Limb {
                        limb,
                        goal: waypoints.last().cloned().unwrap_or_default(),
                        grip,
                        target,
                    };
                    let chain = &a.body.limbs[limb].chain;
                    let mut at = chain.angles();
                    let mut length = 0.0;
                    for w in &waypoints {
                        length += motion::joint_span(chain, at, w);
                        at = w.as_slice();
                    }
                    let ramp = a.spec.tuning.limb_speed * motion::EASE_SECONDS;
                    a.active = Some(Active::Swing {
                        limb,
                        waypoints,
                        next: 0,
                        grip,
                        target,
                        start,
                        before,
                        ease: Ease::new(length, ramp),
                        clock: 0.0,
                        done: 0.0,
                    });
                    return true;
                }
                Motion::Shift { to, carry, turn } => {
                    let a = &mut self.agents[i];
                    let carry_from = a
                        .body
                        .limbs
                        .iter()
                        .map(|l| l.grip.is_none().then(|| l.chain.angles().to_vec()))
                        .collect();
                    let from = Torso::of(&a.body);
                    let len = a.spec.body.torso_length();
                    // As long as the torso's travel, or the free limbs' turn at their own
                    // speed, whichever takes longer.
                    let t = &a.spec.tuning;
                    let limbs_turn = a
                        .body
                        .limbs
                        .iter()
                        .zip(&carry)
                        .filter_map(|(l, goal)| {
                            let goal = goal.as_ref()?;
                            (l.grip.is_none())
                                .then(|| motion::joint_span(&l.chain, l.chain.angles(), goal))
                        })
                        .fold(0.0, f32::max);
                    let length = from
                        .neck
                        .distance(to.neck)
                        .max(from.tail(len).distance(to.tail(len)))
                        .max(limbs_turn * t.body_speed / t.limb_speed);
                    a.phase = Phase::Shift { neck: to.neck };
                    let ramp = t.body_speed * motion::EASE_SECONDS;
                    a.active = Some(Active::Shift {
                        from,
                        to,
                        done: 0.0,
                        ease: Ease::new(length, ramp),
                        carry_from,
                        carry,
                        turn,
                    });
                    return true;
                }
            }
        }
        false
    }

    /// Chooses and plans the climber's next hop (or sets its feet first); `true` when a plan
    /// was made.
    fn decide(&mut self, i: usize, wind: Vec2) -> bool {
        if let Some((to, from, gait)) = self.agents[i].climbing_back.take() {
            self.climbed_back(i, to, from, gait);
        }
        let finish = self.finish;
        let at = self.agents[i].at;
        let next = self.agents[i].planner.next_milestone(&self.roadmap);
        if self.agents[i].since_progress as f32 * TICK > NO_PROGRESS_LIMIT {
            // Too long without reaching a hold: give up the next move and go round.
            if let Some(next) = next {
                self.refuse(i, at, next, HopRefusal::NoClearPath);
            }
            self.agents[i].since_progress = 0;
            return false;
        }
        let exclusive = self.scenario.exclusive_holds;
        let busy = |occupancy: &[Option<usize>], claims: &[Option<usize>], h: MilestoneId| {
            exclusive && (kept_by_other(occupancy, h, i) || kept_by_other(claims, h, i))
        };
        let Agent {
            spec,
            solver,
            body,
            planner,
            gait,
            rng,
            plan,
            hop,
            wait,
            stats,
            loose,
            cross_through,
            tangle,
            tangle_refused,
            ..
        } = &mut self.agents[i];
        // Limbs that moved beyond their ranges and are back inside take them again.
        body.restore_anatomy();
        let (occupancy, claims) = (&self.occupancy, &self.claims);
        let foothold =
            |h: MilestoneId| h != finish && !planner.is_blocked(h) && !busy(occupancy, claims, h);
        let mut ctx = Ctx {
            roadmap: &self.roadmap,
            spec: &spec.body,
            tuning: &spec.tuning,
            solver: *solver,
            wind,
            rng,
            foothold: &foothold,
            crossings: Crossings::Never,
            crossed_through: 0,
            roundabout: true,
        };
        // Every plan is tried with no limb crossing another or the torso, then (a body
        // already tangled) crossing only where it already does, then any way; a hand hop
        // made only those last two ways is refused while another route may go uncrossed
        // (see `tangle`). Which parts
        // already cross is found only once a plan with none crossing has failed: a climber
        // queueing for a hold comes here every tick.
        let mut tangled = None;
        let mut looser = |body: &Body, through: bool| {
            let t = *tangled.get_or_insert_with(|| crate::pose::body_crossings(body));
            [
                through.then_some(Crossings::Through),
                (t != 0).then_some(Crossings::Kept(t)),
                Some(Crossings::Any),
            ]
        };
        let hands = matches!(gait, Gait::TwoArm { .. } | Gait::FourLimb { .. });
        // (A body with nothing to tidy is not asked three times over.)
        let feet = if gait.needs_tidy(body) {
            gait.plan_tidy(&mut ctx, body).or_else(|| {
                looser(body, false).iter().flatten().find_map(|&c| {
                    ctx.crossings = c;
                    gait.plan_tidy(&mut ctx, body)
                })
            })
        } else {
            None
        };
        if let Some(feet) = feet {
            if ctx.crossings == Crossings::Any {
                *cross_through = 0;
            }
            *plan = feet;
            *hop = None;
            return true;
        }
        let Some(next) = next else {
            self.no_route(i);
            return false;
        };
        if next == at {
            return false;
        }
        // A hold another climber keeps or reaches for: queue a little, then look elsewhere.
        // Queueing is not the body failing, so it does not count against its progress.
        if next != finish && busy(occupancy, claims, next) {
            self.queue_for(i, next);
            return false;
        }
        // A hand passes close-set holds along the route to one an easy reach away on its
        // own side, where that hop can be made with no limb crossing another; else the
        // next hold, first with no limb crossing another or the torso, then any way.
        ctx.crossings = Crossings::Never;
        let route = match gait {
            Gait::TwoArm { .. } | Gait::FourLimb { .. } => {
                planner.path_ahead(&self.roadmap, crate::gait::LOOK_AHEAD)
            }
            Gait::Cartwheel | Gait::Worm => Vec::new(),
        };
        let ahead = gait.hop_ahead(&ctx, body, &route, finish).and_then(|t| {
            ctx.roundabout = false;
            let planned = gait.plan_hop(&mut ctx, body, at, t).ok().map(|m| (m, t));
            ctx.roundabout = true;
            planned
        });
        let target = ahead.as_ref().map_or(next, |a| a.1);
        let planned = if let Some((motions, _)) = ahead {
            Ok(motions)
        } else {
            let mut planned = gait.plan_hop(&mut ctx, body, at, next);
            if planned.is_err() && hands && *tangle == 0 {
                // A hand hop with no uncrossed plan is given up while another route may go
                // uncrossed (a deliberate cross-through aside), and the planner routes
                // round it; once no route is left the next hop may cross (`no_route`).
                // Only the uncrossed plans are tried meanwhile. Trying every way and
                // refusing only the hops that cross anew read worse on the suite slice
                // (4.1% of four-limb ticks crossing against 3.4%).
                ctx.crossings = Crossings::Through;
                let through = gait.plan_hop(&mut ctx, body, at, next);
                if through.is_ok() {
                    planned = through;
                } else {
                    *tangle_refused = true;
                }
            } else if planned.is_err() {
                for &c in looser(body, hands).iter().flatten() {
                    ctx.crossings = c;
                    planned = gait.plan_hop(&mut ctx, body, at, next);
                    if planned.is_ok() {
                        break;
                    }
                }
                if hands
                    && planned.is_ok()
                    && matches!(ctx.crossings, Crossings::Any | Crossings::Kept(_))
                {
                    *tangle = tangle.saturating_sub(1);
                }
            }
            planned
        };
        // A hop no human pose can make, once no route is left (`no_route`), is planned
        // again with the limbs free, and flagged: the rock decides, not the anatomy.
        let planned = planned.or_else(|reason| {
            if *loose == 0 {
                return Err(reason);
            }
            let loose = body.relaxed();
            if loose == *body {
                return Err(reason);
            }
            ctx.crossings = Crossings::Any;
            let motions = gait
                .plan_hop(&mut ctx, &loose, at, next)
                .map_err(|_| reason)?;
            *body = loose;
            stats.relaxed_hops += 1;
            Ok(motions)
        });
        match planned {
            Ok(motions) => {
                // The hop may grip more holds than its target (a matching hand, a foot):
                // none of them may be another climber's.
                let taken = motions.iter().find_map(|m| match m {
                    Motion::Swing {
                        grip: Some(Grip::Hold(h)),
                        ..
                    } if *h != finish && busy(occupancy, claims, *h) => Some(*h),
                    _ => None,
                });
                if let Some(h) = taken {
                    self.queue_for(i, h);
                    return false;
                }
                *wait = 0.0;
                *plan = motions;
                *hop = Some((at, target));
                if ctx.crossed_through != 0 {
                    *cross_through = ctx.crossed_through;
                    stats.cross_throughs += 1;
                } else if matches!(ctx.crossings, Crossings::Never | Crossings::Any) {
                    // Crossing nothing (the body uncrossed), or anything.
                    *cross_through = 0;
                }
                true
            }
            Err(reason) => {
                self.refuse(i, at, next, reason);
                false
            }
        }
    }

    /// Climber `i` needs hold `h`, which another climber keeps or reaches for: it queues a
    /// little, then looks elsewhere. Queueing is not the body failing, so it does not count
    /// against its progress; only a jam of the whole wall ends it ([`QUEUE_LIMIT`]).
    fn queue_for(&mut self, i: usize, h: MilestoneId) {
        let jammed = (self.ticks - self.last_arrival) as f32 * TICK > NO_PROGRESS_LIMIT;
        let a = &mut self.agents[i];
        a.wait += TICK;
        a.queued += TICK;
        a.since_progress = a.since_progress.saturating_sub(1);
        if a.queued > QUEUE_LIMIT && jammed {
            a.phase = Phase::Stuck(StuckReason::Crowded { waited: a.queued });
            a.plan.clear();
            a.active = None;
            a.hop = None;
            self.emit(i, EventKind::Stuck);
        } else if a.wait > WAIT_LIMIT {
            a.wait = 0.0;
            self.avoid(i, h);
        }
    }

    /// The body cannot make the move from `from` to `to`: block it for this climber and
    /// repair the route.
    fn refuse(&mut self, i: usize, from: MilestoneId, to: MilestoneId, reason: HopRefusal) {
        let a = &mut self.agents[i];
        if a.planner.block_edge(&self.roadmap, from, to).is_ok() {
            a.refused.push((from, to));
        }
        a.last_refusal = Some(reason);
        a.since_progress = 0;
        a.stats.refused_hops += 1;
        a.stats.replans += 1;
        a.plan.clear();
        a.hop = None;
        self.emit(i, EventKind::Replan);
    }

    /// No route is left: forgive what was given up on (never the slippery holds) and try
    /// again, a few times; then the climber is stuck.
    fn no_route(&mut self, i: usize) {
        let a = &mut self.agents[i];
        if !a.avoided.is_empty() {
            // Only holds other climbers kept were in the way: queue for them again (the
            // queue's own limit ends this).
            a.forgive_avoided(&self.roadmap);
            a.stats.replans += 1;
            self.emit(i, EventKind::Replan);
            return;
        }
        if a.tangle_refused && a.tangle == 0 {
            // Only tangled plans were left for some hops: let the next one cross, and once
            // that was granted a few times without coming nearer the finish, every one.
            a.tangle_refused = false;
            a.tangle_grants += 1;
            a.tangle = if a.tangle_grants > TANGLE_GRANTS {
                u32::MAX
            } else {
                TANGLE_HOPS
            };
            a.forgive_refused(&self.roadmap);
            self.emit(i, EventKind::Replan);
            return;
        }
        if !a.refused.is_empty() && a.retries < FORGIVENESS {
            a.retries += 1;
            a.forgive_refused(&self.roadmap);
            self.emit(i, EventKind::Replan);
            return;
        }
        if !a.loosened && a.body.relaxed() != a.body {
            // The last resort before giving up: the next few hops may go beyond the limbs'
            // human ranges where nothing inside them makes the hop.
            a.loosened = true;
            a.loose = LOOSE_HOPS;
            a.tangle = u32::MAX;
            a.retries = 0;
            a.forgive_refused(&self.roadmap);
            self.emit(i, EventKind::Replan);
            return;
        }
        if self.climb_back(i) {
            return;
        }
        let a = &mut self.agents[i];
        a.phase = Phase::Stuck(StuckReason::NoRoute {
            refused_hops: a.stats.refused_hops,
            slippery_holds: a.known_slippery.len() as u32,
            last: a.last_refusal,
        });
        a.plan.clear();
        a.active = None;
        self.emit(i, EventKind::Stuck);
    }

    /// With no way on from its hold, a climber with arms climbs back down to the hold it
    /// came from as a climber reverses a move: its last motions undone in turn, the last
    /// first, each back along the way it went (and checked against the rock every tick
    /// again). There it never tries that move again and goes another way. `false` where
    /// it remembers no way back, climbed back too often without coming nearer the finish,
    /// or the way back grips a hold another climber keeps.
    fn climb_back(&mut self, i: usize) -> bool {
        let exclusive = self.scenario.exclusive_holds;
        let a = &self.agents[i];
        if a.backs >= BACK_LIMIT || a.climbing_back.is_some() {
            return false;
        }
        let Some((to, gait, hop)) = a.back_hops.back() else {
            return false;
        };
        let undo: VecDeque<Motion> = a
            .back_now
            .iter()
            .rev()
            .chain(hop.iter().rev())
            .cloned()
            .collect();
        let taken = undo.iter().any(|m| {
            matches!(m, Motion::Swing { grip: Some(Grip::Hold(h)), .. }
                if exclusive && (kept_by_other(&self.occupancy, *h, i) || kept_by_other(&self.claims, *h, i)))
        });
        if taken || undo.is_empty() {
            return false;
        }
        let (to, gait) = (*to, *gait);
        let a = &mut self.agents[i];
        a.back_hops.pop_back();
        a.back_now.clear();
        a.climbing_back = Some((to, a.at, gait));
        a.backs += 1;
        a.stats.climbed_back += 1;
        a.stats.replans += 1;
        a.plan = undo;
        a.hop = None;
        a.since_progress = 0;
        self.emit(i, EventKind::Replan);
        true
    }

    /// A climb back (see [`World::climb_back`]) is done: the climber is at the hold it
    /// climbed back to, with the gait it had there, and routes round the move it undid.
    fn climbed_back(&mut self, i: usize, to: MilestoneId, from: MilestoneId, gait: Gait) {
        let a = &mut self.agents[i];
        a.at = to;
        a.gait = gait;
        a.arrived_gait = gait;
        let moved = a.planner.move_to(&self.roadmap, to);
        planner_updated(moved, "moving back to the hold climbed back to");
        a.forgive_refused(&self.roadmap);
        if a.planner.block_edge(&self.roadmap, to, from).is_ok() {
            a.backed.push((to, from));
        }
        // A fresh start from here: the last resorts may be granted again.
        a.retries = 0;
        a.loosened = false;
        a.tangle = 0;
        a.tangle_grants = 0;
        a.tangle_refused = false;
        self.emit(i, EventKind::Replan);
    }

    /// Marks a milestone another climber keeps as unusable for climber `i` and repairs its
    /// route. The finish is never given up this way (everyone may touch it).
    fn avoid(&mut self, i: usize, h: MilestoneId) {
        if h == self.finish {
            return;
        }
        let a = &mut self.agents[i];
        if a.planner.block(&self.roadmap, h).is_ok() {
            a.since_progress = 0;
            a.avoided.push(h);
            a.stats.replans += 1;
            self.emit(i, EventKind::Replan);
        }
    }

    /// A limb lets go: it costs a move's energy.
    fn release(&mut self, i: usize, limb: usize) {
        let a = &self.agents[i];
        if let Some(Grip::Hold(h)) = a.body.limbs[limb].grip
            && self.occupancy.get(h.index()) == Some(&Some(i))
            && !a
                .body
                .limbs
                .iter()
                .enumerate()
                .any(|(k, l)| k != limb && l.grip == Some(Grip::Hold(h)))
        {
            self.occupancy[h.index()] = None;
        }
        let a = &mut self.agents[i];
        a.body.limbs[limb].grip = None;
        if a.spec.tuning.energy_enabled {
            a.energy -= a.spec.tuning.move_cost * a.energy;
            a.stats.min_energy = a.stats.min_energy.min(a.energy);
        }
        self.emit(i, EventKind::Release { limb });
    }

    /// A planned motion cannot go on (the rock, or a hold out of reach): it stops where it
    /// is, the hop in hand is refused, and the climber plans again from here.
    fn abort_hop(&mut self, i: usize) {
        let a = &mut self.agents[i];
        if a.climbing_back.is_some() {
            // The way back is not clear after all: it plans on from where it stopped.
            a.forget_back();
        } else if let Some(Active::Swing { next, .. }) = a.active {
            a.remember_active(next);
        } else {
            a.remember_active(0);
        }
        a.stats.stalls += 1;
        a.stats.aborted_moves += 1;
        a.active = None;
        a.phase = Phase::Idle;
        let hop = a.hop.take();
        a.plan.clear();
        self.emit(i, EventKind::Stall);
        if let Some((from, to)) = hop {
            self.refuse(i, from, to, HopRefusal::NoClearPath);
        }
    }

    /// One tick of a limb's swing along its waypoints.
    fn swing(&mut self, i: usize, wind: Vec2) {
        let a = &mut self.agents[i];
        let agility = a.agility();
        let Some(Active::Swing {
            limb,
            waypoints,
            next,
            grip,
            target,
            ease,
            clock,
            done: progress,
            ..
        }) = &mut a.active
        else {
            return;
        };
        let (limb, grip, target) = (*limb, *grip, *target);
        let chain = &a.body.limbs[limb].chain;
        let heading = (target - chain.end_effector()).normalize_or_zero();
        let push = (1.0 + 0.5 * wind.dot(heading)).clamp(0.3, 1.7);
        let speed = a.spec.tuning.limb_speed * agility * push;
        // The clock runs at the swing's speed; the limb moves by the eased progress it
        // reads, which never outruns it. At the end of the clock the rest is walked
        // whole, whatever rounding left over.
        *clock += speed * TICK;
        let mut budget = if *clock >= ease.span() {
            f32::INFINITY
        } else {
            let goal = ease.at(*clock).max(*progress);
            let step = goal - *progress;
            *progress = goal;
            step
        };
        let mut pose = chain.angles().to_vec();
        let mut k = *next;
        while budget > 0.0 && k < waypoints.len() {
            let span = motion::joint_span(chain, &pose, &waypoints[k]);
            if span <= budget {
                pose.clone_from(&waypoints[k]);
                budget -= span;
                k += 1;
            } else {
                let from = pose.clone();
                motion::interpolate_into(chain, &from, &waypoints[k], budget / span, &mut pose);
                budget = 0.0;
            }
        }
        let done = k >= waypoints.len();
        let passed = waypoints.len().saturating_sub(1);
        let mut moved = chain.clone();
        if moved.set_angles(&pose).is_err() || chain_touches(self.roadmap.obstacles(), &moved) {
            self.abort_hop(i);
            return;
        }
        let a = &mut self.agents[i];
        if let Some(Active::Swing { next, .. }) = &mut a.active {
            *next = k;
        }
        a.body.limbs[limb].chain = moved;
        if done {
            a.remember_active(passed);
            a.active = None;
            if let Some(grip) = grip {
                self.grab(i, limb, grip, target);
            } else {
                a.stats.moves += 1;
                a.since_progress = 0;
                a.phase = Phase::Idle;
            }
        }
    }

    /// One tick of a torso shift: the neck (and hips) move on while the holding limbs keep
    /// their grips; a limb that cannot stops the shift where it is.
    fn shift(&mut self, i: usize) {
        let obstacles = self.roadmap.obstacles();
        let tracking = &self.tracking;
        let scratch = &mut self.scratch;
        let a = &mut self.agents[i];
        let Some((torso, done, arrived)) = a.shift_step() else {
            return;
        };
        let len = a.spec.body.torso_length();
        let roles = a.spec.body.roles();
        let Some(Active::Shift {
            carry_from,
            carry,
            ease,
            turn,
            from,
            ..
        }) = &a.active
        else {
            return;
        };
        let t = ease.fraction(done);
        let turn = turn.then(|| ik::wrap_angle(torso.tilt - from.tilt));
        let (neck, tail) = (torso.neck, torso.tail(len));
        // Every limb's pose after this tick, worked out before the body changes: a limb
        // that cannot keep its grip or would touch the rock stops the shift where it is.
        scratch.poses.resize_with(a.body.limbs.len(), Vec::new);
        scratch.let_go.clear();
        let mut ok = !torso_touches(obstacles, torso, len);
        for (k, limb) in a.body.limbs.iter().enumerate() {
            if !ok {
                break;
            }
            let base = if roles[k].is_leg() { tail } else { neck };
            let pose = &mut scratch.poses[k];
            pose.clear();
            pose.extend_from_slice(limb.chain.angles());
            if let Some(Some(start)) = carry_from.get(k) {
                // A free limb draws up as the torso moves, or is held along it.
                pose.clone_from(start);
                if let Some(Some(goal)) = carry.get(k) {
                    motion::interpolate_into(&limb.chain, start, goal, t, pose);
                } else if let Some(turn) = turn {
                    pose[0] = ik::wrap_angle(pose[0] + turn);
                }
            }
            let touches = |pose: &[f32], points: &mut Vec<Vec2>| {
                motion::joints(base, limb.chain.lengths(), pose, points);
                points.windows(2).any(|w| {
                    obstacles
                        .iter()
                        .any(|o| o.distance_to_segment(w[0], w[1]) <= TICK_CLEARANCE)
                })
            };
            // Whether `pose` is already known to clear the rock.
            let mut clear = false;
            if let Some(target) = grip_position(&self.roadmap, limb.grip) {
                // The batch solved this limb at the start of the tick. Its pose is taken if
                // it reached, kept the bend and is clear; else the scalar solve from last
                // tick's pose, as the plan was checked with.
                let batched = tracking.get(i, k).and_then(|(batch, ci)| {
                    let report = batch.report(ci)?;
                    batch.angles_into(ci, pose).then_some(report)
                });
                let same_bend =
                    pose.len() != 2 || (pose[1] >= 0.0) == (limb.chain.angles()[1] >= 0.0);
                let mut reached = matches!(batched, Some(r) if r.reached) && same_bend;
                if let Some(r) = batched {
                    a.stats.stalls += r.stalls;
                    a.residual = r.distance;
                }
                clear = reached && (obstacles.is_empty() || !touches(pose, &mut scratch.points));
                if !clear {
                    let mut moved = limb.chain.clone();
                    reached = moved.set_base(base).is_ok()
                        && gait::hold_pose(&moved, target, a.solver).is_some_and(|p| {
                            pose.clone_from(&p);
                            true
                        });
                }
                if reached {
                    // A pose that would move a joint further than a limb can move in a tick
                    // (a hand folded onto its shoulder spinning round it) is no pose to
                    // track: the limb cannot keep its grip this way.
                    let old = limb.chain.joint_positions();
                    motion::joints(base, limb.chain.lengths(), pose, &mut scratch.points);
                    reached = old
                        .iter()
                        .zip(&scratch.points)
                        .all(|(p, q)| p.distance(*q) <= MAX_JOINT_STEP);
                }
                if !reached {
                    if roles[k].is_leg() {
                        // A foot that can no longer reach lets go and hangs.
                        scratch.let_go.push(k);
                        pose.clear();
                        pose.extend_from_slice(limb.chain.angles());
                    } else {
                        ok = false;
                        break;
                    }
                }
            }
            if !clear && !obstacles.is_empty() && touches(pose, &mut scratch.points) {
                ok = false;
            }
        }
        if !ok {
            self.abort_hop(i);
            return;
        }
        a.body.neck = neck;
        a.body.tail = tail;
        for (k, limb) in a.body.limbs.iter_mut().enumerate() {
            let base = if roles[k].is_leg() { tail } else { neck };
            let set = limb.chain.set_base(base).is_ok()
                && limb.chain.set_angles(&scratch.poses[k]).is_ok();
            debug_assert!(set, "every pose above is finite and inside the limits");
        }
        if let Some(Active::Shift { done: d, .. }) = &mut a.active {
            *d = done;
        }
        if arrived {
            a.remember_active(0);
            a.active = None;
            a.since_progress = 0;
            a.phase = Phase::Idle;
        }
        // A foot that let go frees its hold.
        for k in std::mem::take(&mut scratch.let_go) {
            let a = &mut self.agents[i];
            if let Some(Grip::Hold(h)) = a.body.limbs[k].grip.take() {
                let held = a.body.limbs.iter().any(|l| l.grip == Some(Grip::Hold(h)));
                if !held && self.occupancy.get(h.index()) == Some(&Some(i)) {
                    self.occupancy[h.index()] = None;
                }
            }
        }
    }

    /// The free end of `limb` arrives on its grip.
    fn grab(&mut self, i: usize, limb: usize, grip: Grip, target: Vec2) {
        let finish = self.finish;
        let a = &mut self.agents[i];
        a.stats.moves += 1;
        a.since_progress = 0;
        a.body.limbs[limb].grip = Some(grip);
        a.phase = Phase::Idle;
        if let Grip::Hold(h) = grip {
            self.emit(
                i,
                EventKind::Grab {
                    hold: h,
                    at: target,
                },
            );
            let a = &self.agents[i];
            let arrival = Gait::makes_hops(&a.spec.body, limb) && a.hop.map(|x| x.1) == Some(h);
            if arrival && self.slippery[h.index()] && h != finish {
                self.slip(i, limb, h, target);
                return;
            }
            if let Some(slot) = self.occupancy.get_mut(h.index()) {
                *slot = Some(i);
            }
            if arrival {
                let from = self.position(self.agents[i].at).unwrap_or(target);
                let a = &mut self.agents[i];
                a.stats.path_length += from.distance(target);
                // The way back to the hold it leaves: what it did since it got there.
                let undo = std::mem::take(&mut a.back_now);
                a.back_hops.push_back((a.at, a.arrived_gait, undo));
                if a.back_hops.len() > BACK_HOPS {
                    a.back_hops.pop_front();
                }
                a.at = h;
                a.hop = None;
                a.queued = 0.0;
                a.loose = a.loose.saturating_sub(1);
                self.last_arrival = self.ticks;
                // Holds given up because others kept them were busy only for a while.
                a.forgive_avoided(&self.roadmap);
                let left = self
                    .roadmap
                    .position(finish)
                    .map_or(0.0, |f| f.distance(target));
                if left < a.best_distance - 1.0 {
                    a.best_distance = left;
                    a.retries = 0;
                    a.loosened = false;
                    a.tangle = 0;
                    a.tangle_grants = 0;
                    a.backs = 0;
                }
                let moved = a.planner.move_to(&self.roadmap, h);
                planner_updated(moved, "moving to the hold reached");
                if h == finish {
                    a.phase = Phase::Done;
                    a.stats.finish_seconds = Some(self.ticks as f32 * TICK);
                    a.plan.clear();
                    self.emit(i, EventKind::Finish);
                    return;
                }
            }
        }
        let a = &mut self.agents[i];
        a.gait.after_grab(&mut a.body, limb);
        if a.hop.is_none() && a.climbing_back.is_none() && a.back_now.is_empty() {
            // It just reached this hold (or has done nothing since): the gait as it is now
            // is the one to go back to.
            a.arrived_gait = a.gait;
        }
    }

    /// A slip: the climber learns the hold is bad and drops to a lower hold, hanging from
    /// the limb that slipped; with no clear fall, that limb slides off and the climber
    /// plans again from the holds it has.
    fn slip(&mut self, i: usize, limb: usize, hold: MilestoneId, at: Vec2) {
        self.emit(i, EventKind::Slip { hold, at });
        let a = &mut self.agents[i];
        a.forget_back();
        a.stats.slips += 1;
        a.route_before_slip = a
            .planner
            .path(&self.roadmap)
            .map(|p| {
                p.milestones
                    .iter()
                    .filter_map(|&m| self.roadmap.position(m))
                    .collect()
            })
            .unwrap_or_default();
        a.known_slippery.push(hold);
        let blocked = a.planner.block(&self.roadmap, hold);
        planner_updated(blocked, "blocking a slippery hold");
        a.stats.replans += 1;
        a.plan.clear();
        a.hop = None;
        a.active = None;
        // What lands on the lower hold: the pivot of a serial body, else the slipping hand.
        let serial = a.body.limbs.len() == 1;
        let anchor = if serial {
            a.body.limbs[0].chain.base()
        } else {
            at
        };
        let drop_to = at - Vec2::new(0.0, a.spec.tuning.slip_drop);
        let reach = a.spec.body.reach();
        let len = a.spec.body.torso_length();
        let scene = Scene::around(
            self.roadmap.obstacles(),
            drop_to,
            2.0 * reach + a.spec.tuning.slip_drop + 2.0 * len + 2.0 * a.spec.body.reach(),
        );
        let mut candidates: Vec<MilestoneId> = self
            .roadmap
            .within(drop_to, reach)
            .into_iter()
            .filter(|&m| {
                self.roadmap.position(m).is_some_and(|p| p.y < at.y - 1.0)
                    && m != hold
                    && !a.planner.is_blocked(m)
                    && !self.roadmap.is_covered(m)
                    && self.roadmap.connected(m, self.finish)
                    && !kept_by_other(&self.occupancy, m, i)
                    && !kept_by_other(&self.claims, m, i)
            })
            .collect();
        candidates.truncate(8);
        for m in candidates {
            let Some(p) = self.roadmap.position(m) else {
                continue;
            };
            let d = p - anchor;
            if translation_clear(&scene, &a.body, len, d) {
                self.free_holds(i);
                let a = &mut self.agents[i];
                for l in &mut a.body.limbs {
                    l.grip = None;
                }
                a.fall_anchor = (!serial).then_some(limb);
                a.phase = Phase::Fall {
                    remaining: d,
                    regrip: m,
                };
                self.emit(i, EventKind::Fall);
                return;
            }
        }
        // Nowhere clear to fall to: the limb slides off; the others hold.
        let a = &mut self.agents[i];
        a.body.limbs[limb].grip = None;
        a.phase = Phase::Idle;
        if serial {
            // The free end let go; the pivot still holds the climber's hold.
        }
    }

    fn fall(&mut self, i: usize, remaining: Vec2, regrip: MilestoneId) {
        let a = &mut self.agents[i];
        let step = remaining.clamp_length_max(a.spec.tuning.fall_speed * TICK);
        let moved = a.body.translate(step);
        debug_assert!(moved.is_ok(), "a fall moves by a finite step: {moved:?}");
        let left = remaining - step;
        if left.length() > 1e-4 {
            a.phase = Phase::Fall {
                remaining: left,
                regrip,
            };
            return;
        }
        // Land exactly on the hold: the pivot, or the hand that slipped, grips it.
        let Some(p) = self.roadmap.position(regrip) else {
            a.phase = Phase::Idle;
            return;
        };
        let anchor = match a.fall_anchor {
            Some(k) => a.body.limbs[k].chain.end_effector(),
            None => a.body.limbs[0].chain.base(),
        };
        let moved = a.body.translate(p - anchor);
        debug_assert!(moved.is_ok(), "a regrip moves by a finite step: {moved:?}");
        if let Some(k) = a.fall_anchor.take() {
            a.body.limbs[k].grip = Some(Grip::Hold(regrip));
        }
        a.at = regrip;
        a.since_progress = 0;
        let moved = a.planner.move_to(&self.roadmap, regrip);
        planner_updated(moved, "moving to the regripped hold");
        a.phase = Phase::Idle;
        if let Some(slot) = self.occupancy.get_mut(regrip.index()) {
            *slot = Some(i);
        }
        self.emit(
            i,
            EventKind::Grab {
                hold: regrip,
                at: p,
            },
        );
    }
}

/// Whether `slots` (the occupancy or the claims) gives milestone `h` to a climber other
/// than `i`.
fn kept_by_other(slots: &[Option<usize>], h: MilestoneId, i: usize) -> bool {
    slots
        .get(h.index())
        .copied()
        .flatten()
        .is_some_and(|o| o != i)
}

/// Checks that a climber's body has a route it can climb from `start` to `finish`: a lazy
/// A* over the roadmap that asks, of each move it would take, whether the body can make it
/// at all ([`gait::hop_feasible`]).
fn check_route(
    roadmap: &Roadmap,
    item: Item,
    spec: &AgentSpec,
    solver: Solver,
    memo: &mut HopMemo,
    start: MilestoneId,
    finish: MilestoneId,
) -> Result<(), AgentError> {
    let mut rng = Pcg64::seed_from_u64(0x0A11_0F7E);
    let mut refused: Option<(f32, Vec2, Vec2, HopRefusal)> = None;
    let goal = roadmap
        .position(finish)
        .ok_or(planner::PlannerError::UnknownMilestone(finish))?;
    let found = roadmap.astar_lazy(start, finish, |a, b| {
        let (Some(pa), Some(pb)) = (roadmap.position(a), roadmap.position(b)) else {
            return false;
        };
        let verdict = *memo.entry((a.0, b.0)).or_insert_with(|| {
            gait::hop_feasible(&spec.body, roadmap.obstacles(), solver, &mut rng, pa, pb)
        });
        if let Err(reason) = verdict {
            let d = pb.distance(goal);
            if refused.is_none_or(|r| d < r.0) {
                refused = Some((d, pa, pb, reason));
            }
        }
        verdict.is_ok()
    })?;
    if found.is_some() {
        return Ok(());
    }
    Err(invalid(
        item,
        match refused {
            Some((_, a, b, reason)) => format!(
                "no route its body can climb from {:?} to the finish; the move nearest the finish it cannot make is ({:.1}, {:.1}) to ({:.1}, {:.1}): {reason}",
                spec.start, a.x, a.y, b.x, b.y
            ),
            None => format!(
                "no route from its start hold {:?} to the finish hold",
                spec.start
            ),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn four_limb() -> World {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/walls/four-limb.ron"
        );
        World::new(Scenario::load(path).expect("shipped wall"), 1).expect("valid world")
    }

    #[test]
    fn shifting_limbs_are_solved_by_the_batch() {
        let mut world = four_limb();
        let mut batched_ticks = 0;
        for _ in 0..2_000 {
            world.tick();
            let solved: usize = world
                .tracking
                .batches
                .iter()
                .filter(|(_, _, solved)| *solved)
                .map(|(_, b, _)| b.len())
                .sum();
            if solved > 0 {
                batched_ticks += 1;
                for i in 0..world.agents.len() {
                    for k in 0..4 {
                        if let Some((batch, ci)) = world.tracking.get(i, k) {
                            assert!(batch.report(ci).is_some());
                        }
                    }
                }
            }
            if world.agents.iter().all(Agent::finished) {
                break;
            }
        }
        assert!(
            batched_ticks > 10,
            "only {batched_ticks} ticks used the batch"
        );
    }

    #[test]
    fn the_batch_gives_the_scalar_pose() {
        // Run to the first shift, then compare the batch's pose with a scalar solve.
        let mut world = four_limb();
        for _ in 0..5_000 {
            world.tick();
            let Some((batch, ci)) = world.tracking.get(0, 0) else {
                continue;
            };
            let limb = &world.agents[0].body.limbs[0];
            let target = batch.target(ci).expect("batched chain");
            let mut chain = limb.chain.clone();
            let scalar = world.agents[0]
                .solver
                .solve(&mut chain, target, &tracking_params())
                .expect("valid");
            let report: ik::SolveReport = batch.report(ci).expect("batched chain");
            assert_eq!(report.reached, scalar.reached);
            assert!(report.end.distance(scalar.end) < 1e-3 * chain.reach());
            return;
        }
        panic!("no shift in 5,000 ticks");
    }
}
