//! Gaits: how each body kind climbs, planned one hop at a time for the body it has.
//!
//! The roadmap (Delaunay neighbours, D* Lite) says which hold comes next; the gait plans
//! how *this* body gets there: where the torso goes, which limb lets go, the joint-space
//! path of every limb that moves, and where the feet stand. Every motion of a hop is
//! checked before the first one starts: the limbs that hold on must reach their holds all
//! the way, and no link, torso or head touches an obstacle (see [`crate::motion`]). A hop
//! that cannot be planned is refused with its reason, and the climber's D* Lite route goes
//! round it.
//!
//! - **Cartwheel**: the free end swings to the next hold and becomes the pivot.
//! - **Worm**: the tail bunches up behind the head (as close as the next hop needs), then
//!   the head stretches to the next hold: a hop up to the chain's full reach works.
//! - **Two-arm**: the neck moves to a spot within reach of the hold it keeps and the next
//!   one, chosen by a small search (below the holds, clear of the rock, little motion);
//!   then the trailing hand goes to the next hold.
//! - **Four-limb**: as two-arm, with hips below the neck whose tilt is part of the search;
//!   feet that cannot stay on through the move let go first, and after the hop each free
//!   foot finds a foothold within reach below the hips, or smears on bare rock.

use std::collections::VecDeque;

use glam::Vec2;
use ik::{Chain, Elbow, SolveParams, Solver};
use planner::{MilestoneId, Obstacle, Roadmap};
use rand_pcg::Pcg64;

use crate::body::{Body, Grip, HEAD, reversed};
use crate::motion::{
    self, Checker, POSE_CLEARANCE, SWEEP_CLEARANCE, Scene, SwingRefusal, Waypoints,
};
use crate::scenario::{BodySpec, Tuning};

/// Which side of the body a limb is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The climber's left (towards -X, facing the wall).
    Left,
    /// The climber's right.
    Right,
}

impl Side {
    /// -1 for the left, +1 for the right.
    #[must_use]
    pub fn sign(self) -> f32 {
        match self {
            Self::Left => -1.0,
            Self::Right => 1.0,
        }
    }
}

/// What a limb of a body is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LimbRole {
    /// The one chain of a cartwheel or a worm.
    Chain,
    /// An arm, on the neck.
    Arm(Side),
    /// A leg, on the hips.
    Leg(Side),
}

impl LimbRole {
    /// Whether the limb is a leg.
    #[must_use]
    pub fn is_leg(self) -> bool {
        matches!(self, Self::Leg(_))
    }
}

const CHAIN_ROLES: [LimbRole; 1] = [LimbRole::Chain];
const ARM_ROLES: [LimbRole; 2] = [LimbRole::Arm(Side::Left), LimbRole::Arm(Side::Right)];
const LIMB_ROLES: [LimbRole; 4] = [
    LimbRole::Arm(Side::Left),
    LimbRole::Arm(Side::Right),
    LimbRole::Leg(Side::Left),
    LimbRole::Leg(Side::Right),
];

impl BodySpec {
    /// The role of each limb, in the order of [`Body::limbs`].
    ///
    /// ```
    /// use agents::{BodySpec, JointRanges, LimbRole, Side};
    /// let body = BodySpec::TwoArm {
    ///     arm: vec![8.0, 8.0],
    ///     neck_offset: 6.0,
    ///     limits: JointRanges::default(),
    /// };
    /// assert_eq!(body.roles(), &[LimbRole::Arm(Side::Left), LimbRole::Arm(Side::Right)]);
    /// ```
    #[must_use]
    pub fn roles(&self) -> &'static [LimbRole] {
        match self {
            Self::Cartwheel { .. } | Self::Worm { .. } => &CHAIN_ROLES,
            Self::TwoArm { .. } => &ARM_ROLES,
            Self::FourLimb { .. } => &LIMB_ROLES,
        }
    }

    /// Neck-to-hips length (0 for bodies without hips).
    pub(crate) fn torso_length(&self) -> f32 {
        match self {
            Self::FourLimb { body, .. } => *body,
            _ => 0.0,
        }
    }
}

/// Why a hop cannot be made by a body.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum HopRefusal {
    /// The next hold is farther than the body can reach from where it holds on.
    OutOfReach {
        /// How far the hop is.
        hop: f32,
        /// The longest hop the body can make.
        reach: f32,
    },
    /// The free end cannot come that near its pivot (the links fold only so far).
    TooNear {
        /// How far the hop is.
        hop: f32,
        /// The nearest the free end comes to the pivot.
        inner: f32,
    },
    /// Every pose that reaches the hold touches an obstacle.
    NoClearPose,
    /// No torso position within reach of both holds clears the obstacles.
    NoClearTorso,
    /// Poses reach the hold, but no clear way there was found.
    NoClearPath,
    /// No limb holds the climber's current hold (it has let go of everything).
    NoSupport,
}

impl std::fmt::Display for HopRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::OutOfReach { hop, reach } => write!(
                f,
                "the hop is {hop:.1} long and the body reaches {reach:.1}"
            ),
            Self::TooNear { hop, inner } => write!(
                f,
                "the hop is {hop:.1} long and the links fold no nearer than {inner:.1}"
            ),
            Self::NoClearPose => {
                f.write_str("every pose that reaches the hold touches an obstacle")
            }
            Self::NoClearTorso => {
                f.write_str("no torso position within reach of both holds clears the obstacles")
            }
            Self::NoClearPath => f.write_str("no clear way to the hold was found"),
            Self::NoSupport => f.write_str("no limb holds the current hold"),
        }
    }
}

impl From<SwingRefusal> for HopRefusal {
    fn from(r: SwingRefusal) -> Self {
        match r {
            SwingRefusal::OutOfReach | SwingRefusal::NoClearPose => Self::NoClearPose,
            SwingRefusal::NoClearPath => Self::NoClearPath,
        }
    }
}

/// A torso pose: the neck, and the hips' tilt from straight below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Torso {
    pub(crate) neck: Vec2,
    /// Radians from straight down, counter-clockwise.
    pub(crate) tilt: f32,
}

impl Torso {
    /// The hips, `length` from the neck.
    pub(crate) fn tail(self, length: f32) -> Vec2 {
        self.neck + Vec2::from_angle(-std::f32::consts::FRAC_PI_2 + self.tilt) * length
    }

    /// The torso a fraction `t` of the way to `to`: the neck in a straight line, the hips
    /// turning the shorter way round.
    pub(crate) fn lerp(self, to: Self, t: f32) -> Self {
        Self {
            neck: self.neck.lerp(to.neck, t),
            tilt: ik::wrap_angle(self.tilt + ik::wrap_angle(to.tilt - self.tilt) * t),
        }
    }

    /// The torso of a body as it is.
    pub(crate) fn of(body: &Body) -> Self {
        let d = body.tail - body.neck;
        let tilt = if d.length_squared() > 1e-12 {
            ik::wrap_angle(d.to_angle() + std::f32::consts::FRAC_PI_2)
        } else {
            0.0
        };
        Self {
            neck: body.neck,
            tilt,
        }
    }
}

/// One motion of a planned hop.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Motion {
    /// A holding limb lets go, to be carried by the body through the next shift.
    Lift {
        /// Which limb.
        limb: usize,
    },
    /// A limb lets go (if it holds) and follows joint-space waypoints, then grips (or
    /// stays free, drawn up out of the way).
    Swing {
        /// Which limb.
        limb: usize,
        /// Poses after its current one, the goal last.
        waypoints: Waypoints,
        /// What it grips at the end, if anything.
        grip: Option<Grip>,
        /// Where that is.
        target: Vec2,
    },
    /// The torso moves in a straight line while the holding limbs hold on.
    Shift {
        /// Where it goes.
        to: Torso,
        /// For each limb that does not hold on, the pose it draws up to on the way (`None`,
        /// or no entry: it keeps its pose).
        carry: Vec<Option<Vec<f32>>>,
        /// Whether the limbs that do not hold on turn with the torso (held along it)
        /// rather than hang as they are.
        turn: bool,
    },
    /// A serial body whose free end holds pivots on that end (nothing moves).
    Pivot,
}

/// A body kind's gait, with its own cycle state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Gait {
    /// A serial chain cartwheeling from hold to hold.
    Cartwheel,
    /// A serial chain whose head leads and whose tail follows.
    Worm,
    /// Two arms; `next_hand` is the arm to move when both hold the same hold.
    TwoArm {
        /// 0 left, 1 right.
        next_hand: usize,
    },
    /// Two arms and two legs.
    FourLimb {
        /// 0 left, 1 right.
        next_hand: usize,
    },
}

/// What a gait needs to know to plan.
pub(crate) struct Ctx<'a> {
    pub(crate) roadmap: &'a Roadmap,
    pub(crate) spec: &'a BodySpec,
    pub(crate) tuning: &'a Tuning,
    pub(crate) solver: Solver,
    pub(crate) wind: Vec2,
    pub(crate) rng: &'a mut Pcg64,
    /// Whether a milestone may take a foot (not the finish, not known slippery, not
    /// another climber's).
    pub(crate) foothold: &'a dyn Fn(MilestoneId) -> bool,
    /// Which limbs may cross each other or the torso in the poses the plan passes through
    /// (none on the first try of every hop; a hop that cannot be made so is planned again
    /// with only the crossings the body already has, then with any).
    pub(crate) crossings: Crossings,
    /// Set by a hop planned as a cross-through ([`Crossings::Through`]): the pairs it may
    /// cross (bits as [`crate::pose::crossing_pairs`]).
    pub(crate) crossed_through: u64,
    /// Whether a hop that cannot be made directly may be made after a few limb moves (the
    /// legs drawn up, the staying hand regripped) or by a way round a crossing; off for a
    /// try that has a plain fallback of its own.
    pub(crate) roundabout: bool,
}

/// Which crossings of a limb with another limb or the torso a plan may pass through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Crossings {
    /// None.
    Never,
    /// Only these pairs (bits as [`crate::pose::crossing_pairs`]): those the body
    /// already has, so that a body once tangled is not left to tangle further.
    Kept(u64),
    /// For a hand hop whose moving hand reaches past the staying one, a deliberate
    /// cross-through: the moving arm may cross the staying arm and the torso (and the body
    /// keep the crossings it already has). Any other hop is refused.
    Through,
    /// Any.
    Any,
}

impl Crossings {
    /// The pairs that may cross; `None` when any may.
    pub(crate) fn allowed(self) -> Option<u64> {
        match self {
            Self::Never | Self::Through => Some(0),
            Self::Kept(bits) => Some(bits),
            Self::Any => None,
        }
    }
}

impl Ctx<'_> {
    fn obstacles(&self) -> &[Obstacle] {
        self.roadmap.obstacles()
    }

    fn position(&self, id: MilestoneId) -> Option<Vec2> {
        self.roadmap.position(id)
    }
}

/// The farthest a holding hand is planned from its shoulder, as a fraction of the reach:
/// a little slack, so that tracking never needs a fully straight arm.
const COMFORT: f32 = 0.95;
/// The nearest a holding hand is planned to its shoulder, as a fraction of the arm's
/// reach: nearer, an arm of equal links is folded flat, the hand on the shoulder, where
/// the arm's direction is undefined and tracking spins it.
const NEAREST_HAND: f32 = 0.1;
/// How finely a shift is checked, in units of neck or hip travel.
const SHIFT_STEP: f32 = 0.15;
/// How finely a shift over bare rock is checked (see [`Shift::check`]).
const OPEN_SHIFT_STEP: f32 = 1.0;
/// Torso positions evaluated fully per hop before it is refused.
const TORSO_TRIES: usize = 24;
/// Torso positions a search may look for a way to, when no straight way is clear.
const TORSO_SEARCHES: usize = 8;
/// Tries of that search.
const TORSO_SEARCH: usize = 4000;
/// What tilting the hips from straight below the neck costs a torso candidate, per radian,
/// as a share of the arm's reach the neck would move for it.
const TILT_COST: f32 = 0.4;
/// The share of a whole-body search's samples whose carried limbs are drawn up as a
/// climber draws them rather than anyhow.
const NATURAL_SAMPLES: f64 = 0.85;
/// The most the hips tilt from straight below the neck, either way, in the search for a way
/// through: all the way round, hips over the head, where the rock leaves nothing else.
const MAX_TILT: f32 = std::f32::consts::PI;

/// The nearest a limb's free end comes to its base within its joint limits: a two-link
/// limb whose elbow or knee folds only so far stays that far out (the law of cosines);
/// otherwise the chain's own inner reach, which ignores limits.
pub(crate) fn folded_reach(chain: &Chain) -> f32 {
    let free = chain.inner_reach();
    match (chain.lengths(), chain.limits()) {
        ([l1, l2], [_, Some(limit)]) => {
            let fold = limit
                .min
                .abs()
                .max(limit.max.abs())
                .min(std::f32::consts::PI);
            let d2 = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * fold.cos();
            free.max(d2.max(0.0).sqrt())
        }
        _ => free,
    }
}

/// A limb's pose that reaches `target` from its base, keeping its current bend: the closed
/// form for two links (the same elbow), else `solver` from the current pose.
pub(crate) fn hold_pose(chain: &Chain, target: Vec2, solver: Solver) -> Option<Vec<f32>> {
    // Nearer than the limb folds, or farther than it stretches: no pose, and no solve
    // spent finding that out.
    let d = chain.base().distance(target);
    if d > chain.reach() * (1.0 + 1e-4) || d + 1e-4 * chain.reach() < folded_reach(chain) {
        return None;
    }
    let mut trial = chain.clone();
    let report = if chain.len() == 2 {
        let elbow = if chain.angles()[1] < 0.0 {
            Elbow::Negative
        } else {
            Elbow::Positive
        };
        // The one pose with this bend, solved free and then held to the limits: outside
        // them the limb cannot hold on this way (the other bend would flip the elbow or
        // knee through the body in one tick, and no refinement reaches the hold).
        let limits = chain.limits().to_vec();
        trial.set_limits(&[None, None]).ok()?;
        let report = Solver::ClosedForm.solve(
            &mut trial,
            target,
            &SolveParams {
                elbow,
                ..SolveParams::default()
            },
        );
        let inside = trial
            .angles()
            .iter()
            .zip(&limits)
            .all(|(&a, l)| l.is_none_or(|l| l.contains(a)));
        if !inside {
            return None;
        }
        trial.set_limits(&limits).ok()?;
        report
    } else {
        solver.solve(&mut trial, target, &crate::world::tracking_params())
    };
    report
        .ok()
        .filter(|r| r.reached)
        .map(|_| trial.angles().to_vec())
}

/// The pose of a two-link limb on `base` that holds `target` with the bend of `pose`, inside
/// its limits: [`hold_pose`]'s closed form without a chain to solve on, for checks that
/// sample many. `None` where the limb cannot hold on this way, or has other than two links.
fn two_link_hold(chain: &Chain, pose: &[f32], base: Vec2, target: Vec2) -> Option<[f32; 2]> {
    let (&[l1, l2], &[first, bend]) = (chain.lengths(), pose) else {
        return None;
    };
    let d = base.distance(target);
    let reach = l1 + l2;
    if d > reach * (1.0 + 1e-4) || d + 1e-4 * reach < folded_reach(chain) {
        return None;
    }
    let elbow = if bend < 0.0 {
        Elbow::Negative
    } else {
        Elbow::Positive
    };
    // Each angle the turn nearest the pose's own, as the solve keeps it.
    let angles = ik::solvers::closed_form::two_link_angles(l1, l2, target - base, elbow, first);
    let angles = [0, 1].map(|j| pose[j] + ik::wrap_angle(angles[j] - pose[j]));
    angles
        .iter()
        .zip(chain.limits())
        .all(|(&a, l)| l.is_none_or(|l| l.contains(a)))
        .then_some(angles)
}

/// Where each limb's free end is held, if anywhere.
fn grip_point(roadmap: &Roadmap, grip: Option<Grip>) -> Option<Vec2> {
    match grip {
        Some(Grip::Hold(h)) => roadmap.position(h),
        Some(Grip::Point(p)) => Some(p),
        None => None,
    }
}

/// The segments of a torso: neck to hips (when there are hips) and neck to head.
pub(crate) fn torso_segments(torso: Torso, length: f32) -> [(Vec2, Vec2); 2] {
    let tail = torso.tail(length);
    let up = (torso.neck - tail).try_normalize().unwrap_or(Vec2::Y);
    [(torso.neck, tail), (torso.neck, torso.neck + up * HEAD)]
}

impl Gait {
    /// The gait of a body kind; `first_hand` is the arm that moves first.
    pub(crate) fn of(spec: &BodySpec, first_hand: usize) -> Self {
        match spec {
            BodySpec::Cartwheel { .. } => Self::Cartwheel,
            BodySpec::Worm { .. } => Self::Worm,
            BodySpec::TwoArm { .. } => Self::TwoArm {
                next_hand: first_hand,
            },
            BodySpec::FourLimb { .. } => Self::FourLimb {
                next_hand: first_hand,
            },
        }
    }

    /// Whether a limb's grab of the next hold completes a hop (and moves the climber's
    /// place on its route): every limb but a leg.
    pub(crate) fn makes_hops(spec: &BodySpec, limb: usize) -> bool {
        !spec.roles().get(limb).is_some_and(|r| r.is_leg())
    }

    /// After `limb` gripped: a serial body pivots on the end that gripped; a hand that
    /// moved leaves the other hand to move next.
    pub(crate) fn after_grab(&mut self, body: &mut Body, limb: usize) {
        match self {
            Self::Cartwheel | Self::Worm => {
                if let Ok(r) = reversed(&body.limbs[0].chain) {
                    body.limbs[0].chain = r;
                }
                body.neck = body.limbs[0].chain.base();
                body.tail = body.neck;
            }
            Self::TwoArm { next_hand } | Self::FourLimb { next_hand } => {
                if limb < 2 {
                    *next_hand = 1 - limb;
                }
            }
        }
    }

    /// Plans the hop from `at` to `next`.
    ///
    /// # Errors
    /// Why this body cannot make the hop from where it is.
    pub(crate) fn plan_hop(
        &self,
        ctx: &mut Ctx<'_>,
        body: &Body,
        at: MilestoneId,
        next: MilestoneId,
    ) -> Result<VecDeque<Motion>, HopRefusal> {
        let (Some(from), Some(to)) = (ctx.position(at), ctx.position(next)) else {
            return Err(HopRefusal::NoSupport);
        };
        match *self {
            Self::Cartwheel => plan_cartwheel(ctx, body, from, to, next),
            Self::Worm => plan_worm(ctx, body, (at, from), to, next),
            Self::TwoArm { next_hand } | Self::FourLimb { next_hand } => {
                plan_hands(ctx, body, at, from, to, next, next_hand)
            }
        }
    }

    /// The hold the moving hand takes next, passing close-set holds along the route: near
    /// the farthest hold of `path` (the route from the climber's hold on) within an easy
    /// reach of the climber's hold ([`EASY_REACH`]), a hold out on that hand's own side of
    /// the route ([`OWN_SIDE_OUT`]) and of the hand that stays, the route's own hold or
    /// one beside it ([`BESIDE`]). A route over close-set holds would otherwise bunch both
    /// hands over the head. `None` for a serial body, or where nothing better than the
    /// next hold qualifies; the search stops at a route hold this climber may not take.
    pub(crate) fn hop_ahead(
        &self,
        ctx: &Ctx<'_>,
        body: &Body,
        path: &[MilestoneId],
        finish: MilestoneId,
    ) -> Option<MilestoneId> {
        let (Self::TwoArm { next_hand } | Self::FourLimb { next_hand }) = *self else {
            return None;
        };
        let (&at, rest) = path.split_first()?;
        let &next = rest.first()?;
        let (from, to) = (ctx.position(at)?, ctx.position(next)?);
        let (_, trail, _) = hands(body, at, (from, to), next_hand)?;
        let reach = body.limbs[trail].chain.reach();
        let right = right_of(body);
        let side = hand_side(trail);
        let held: Vec<Vec2> = body
            .limbs
            .iter()
            .filter_map(|l| grip_point(ctx.roadmap, l.grip))
            .collect();
        let own_side = |p: Vec2| (p - from).dot(right) * side >= CROSS_SIDE * reach;
        let fits = |h: MilestoneId, p: Vec2| {
            p.distance(from) <= EASY_REACH * reach
                && own_side(p)
                && held
                    .iter()
                    .all(|q| q.distance(p) >= 4.0 * crate::pose::TOGETHER)
                && (ctx.foothold)(h)
        };
        let mut best = None;
        for &m in rest {
            let p = ctx.position(m)?;
            if p.distance(from) > EASY_REACH * reach || !(m == finish || (ctx.foothold)(m)) {
                break;
            }
            if m == finish {
                // The finish itself, never a hold beside it.
                if own_side(p) {
                    best = Some(m);
                }
                break;
            }
            let ideal = p + right * (side * OWN_SIDE_OUT * reach);
            let near = std::iter::once(m).chain(ctx.roadmap.within(p, BESIDE * reach));
            if let Some((_, h)) = near
                .filter_map(|h| Some((ctx.position(h)?, h)))
                .filter(|&(q, h)| fits(h, q))
                .map(|(q, h)| (q.distance(ideal), h))
                .min_by(|a, b| a.0.total_cmp(&b.0))
            {
                best = Some(h);
            }
        }
        best.filter(|&h| h != next)
    }

    /// Motions that set the body up before its next hop: the four-limb body's free feet
    /// onto footholds. `None` when nothing needs doing (or nothing can be done).
    pub(crate) fn plan_tidy(&self, ctx: &mut Ctx<'_>, body: &Body) -> Option<VecDeque<Motion>> {
        if !self.needs_tidy(body) {
            return None;
        }
        for leg in [2, 3] {
            if body.limbs[leg].grip.is_none()
                && let Some(m) = plan_foot(ctx, body, leg)
            {
                return Some(VecDeque::from([m]));
            }
        }
        None
    }

    /// Whether [`Gait::plan_tidy`] has anything to try: a four-limb body with a free foot.
    pub(crate) fn needs_tidy(&self, body: &Body) -> bool {
        matches!(self, Self::FourLimb { .. }) && body.limbs[2..4].iter().any(|l| l.grip.is_none())
    }
}

fn plan_cartwheel(
    ctx: &mut Ctx<'_>,
    body: &Body,
    from: Vec2,
    to: Vec2,
    next: MilestoneId,
) -> Result<VecDeque<Motion>, HopRefusal> {
    let chain = &body.limbs[0].chain;
    if chain.base().distance(from) > 1e-2 {
        return Err(HopRefusal::NoSupport);
    }
    reach_check(chain, from.distance(to))?;
    let scene = Scene::around(ctx.obstacles(), from, chain.reach() + 1.0);
    let mut checker = Checker::new(&scene, chain);
    let waypoints = motion::plan_swing(chain, to, ctx.solver, &mut checker, ctx.rng)?;
    Ok(VecDeque::from([Motion::Swing {
        limb: 0,
        waypoints,
        grip: Some(Grip::Hold(next)),
        target: to,
    }]))
}

fn reach_check(chain: &Chain, hop: f32) -> Result<(), HopRefusal> {
    if hop > chain.reach() * (1.0 + 1e-4) {
        return Err(HopRefusal::OutOfReach {
            hop,
            reach: chain.reach(),
        });
    }
    if hop + 1e-4 * chain.reach() < chain.inner_reach() {
        return Err(HopRefusal::TooNear {
            hop,
            inner: chain.inner_reach(),
        });
    }
    Ok(())
}

/// The tail's spots for a bunch before a hop from `head` to `to`: behind the head as far as
/// the hop leaves room for (at most a third of the reach), turned a little either way,
/// then nearer.
fn bunch_spots(chain: &Chain, head: Vec2, to: Vec2) -> Vec<Vec2> {
    let reach = chain.reach();
    let hop = head.distance(to);
    let u = (to - head).normalize_or(Vec2::Y);
    let room = (0.97 * reach - hop).max(0.0).min(reach / 3.0);
    let mut spots = Vec::new();
    for b in [room, 0.5 * room, 0.0] {
        for turn in [0.0_f32, 25.0, -25.0, 50.0, -50.0, 90.0, -90.0] {
            let t = head - Vec2::from_angle(turn.to_radians()).rotate(u) * b;
            if spots.iter().all(|s: &Vec2| s.distance(t) > 0.2) {
                spots.push(t);
            }
        }
    }
    spots
}

fn plan_worm(
    ctx: &mut Ctx<'_>,
    body: &Body,
    (at, from): (MilestoneId, Vec2),
    to: Vec2,
    next: MilestoneId,
) -> Result<VecDeque<Motion>, HopRefusal> {
    let mut chain = body.limbs[0].chain.clone();
    let mut motions = VecDeque::new();
    if chain.base().distance(from) > 1e-2 {
        let end_holds =
            grip_point(ctx.roadmap, body.limbs[0].grip).is_some_and(|p| p.distance(from) <= 1e-2);
        if !end_holds {
            // The head slid off the next hold and hangs from the tail's smear: it
            // reaches back for the climber's hold first.
            if body.limbs[0].grip.is_some() {
                return Err(HopRefusal::NoSupport);
            }
            let scene = Scene::around(ctx.obstacles(), chain.base(), chain.reach() + 1.0);
            let mut checker = Checker::new(&scene, &chain);
            let back = motion::plan_swing(&chain, from, ctx.solver, &mut checker, ctx.rng)
                .map_err(HopRefusal::from)?;
            let goal = back.last().ok_or(HopRefusal::NoClearPath)?;
            chain
                .set_angles(goal)
                .map_err(|_| HopRefusal::NoClearPath)?;
            motions.push_back(Motion::Swing {
                limb: 0,
                waypoints: back,
                grip: Some(Grip::Hold(at)),
                target: from,
            });
        }
        // Mid-hop: the free end holds the climber's hold; pivot there first.
        chain = reversed(&chain).map_err(|_| HopRefusal::NoSupport)?;
        motions.push_back(Motion::Pivot);
    }
    let reach = chain.reach();
    let hop = from.distance(to);
    if hop > reach * (1.0 + 1e-4) {
        return Err(HopRefusal::OutOfReach { hop, reach });
    }
    let scene = Scene::around(ctx.obstacles(), from, 2.0 * reach + 1.0);
    let mut last = HopRefusal::NoClearPath;
    for spot in bunch_spots(&chain, from, to) {
        let d = spot.distance(to);
        if d > reach * 0.999 || d + 1e-3 < chain.inner_reach() {
            continue;
        }
        if spot.distance(from) + 1e-3 < chain.inner_reach()
            || scene.point_distance(spot) <= 2.0 * POSE_CLEARANCE
        {
            continue;
        }
        let mut checker = Checker::new(&scene, &chain);
        let bunch = match motion::plan_swing(&chain, spot, ctx.solver, &mut checker, ctx.rng) {
            Ok(w) => w,
            Err(e) => {
                last = e.into();
                continue;
            }
        };
        let mut bunched = chain.clone();
        let Some(goal) = bunch.last() else { continue };
        if bunched.set_angles(goal).is_err() {
            continue;
        }
        let Ok(stretch_from) = reversed(&bunched) else {
            continue;
        };
        let mut checker = Checker::new(&scene, &stretch_from);
        match motion::plan_swing(&stretch_from, to, ctx.solver, &mut checker, ctx.rng) {
            Ok(stretch) => {
                motions.push_back(Motion::Swing {
                    limb: 0,
                    waypoints: bunch,
                    grip: Some(Grip::Point(spot)),
                    target: spot,
                });
                motions.push_back(Motion::Swing {
                    limb: 0,
                    waypoints: stretch,
                    grip: Some(Grip::Hold(next)),
                    target: to,
                });
                return Ok(motions);
            }
            Err(e) => last = e.into(),
        }
    }
    Err(last)
}

/// How many holds along the route a moving hand looks at for its next hold ([`EASY_REACH`]
/// ends the look sooner on all but the most close-set holds).
pub(crate) const LOOK_AHEAD: usize = 16;

/// How far from the hold of the hand that stays the other hand reaches along the route in
/// one move, as a fraction of its reach: about half, the span of an easy move.
const EASY_REACH: f32 = 0.5;

/// How far out to its own side of the route a moving hand would like its hold, as a
/// fraction of its reach: the hands apart, each on its side of the body line.
const OWN_SIDE_OUT: f32 = 0.2;
/// How far beside a hold of the route a moving hand may take another, as a fraction of its
/// reach.
const BESIDE: f32 = 0.2;

/// How far to one side of the hand that stays the next hold must be, as a fraction of an
/// arm's reach, before only the hand on that side may take it without crossing.
const CROSS_SIDE: f32 = 0.15;

/// The body's right, across its axis (the hips up through the neck; upright without hips).
fn right_of(body: &Body) -> Vec2 {
    let up = (body.neck - body.tail).try_normalize().unwrap_or(Vec2::Y);
    Vec2::new(up.y, -up.x)
}

/// The side of hand `k` (0 left, 1 right): -1 or +1.
fn hand_side(k: usize) -> f32 {
    if k == 0 { -1.0 } else { 1.0 }
}

/// Which hand of a two-arm or four-limb body stays (on `at`, at `from`) and which moves
/// to `to`, and whether the moving one would cross the other to get there.
///
/// With both hands on `at`, the hand on the side of the next hold moves (`next_hand`
/// when the hold is straight above or below). With one hand on `at`, the other moves; it
/// crosses when the next hold lies beyond the staying hand on that hand's side.
fn hands(
    body: &Body,
    at: MilestoneId,
    (from, to): (Vec2, Vec2),
    next_hand: usize,
) -> Option<(usize, usize, bool)> {
    let on = |k: usize| body.limbs[k].grip == Some(Grip::Hold(at));
    if !on(0) && !on(1) {
        return None;
    }
    let lateral = (to - from).dot(right_of(body));
    let margin = CROSS_SIDE * body.limbs[0].chain.reach();
    // The hand on the side the next hold lies, if it lies clearly to one side.
    let side = if lateral < -margin {
        Some(0)
    } else if lateral > margin {
        Some(1)
    } else {
        None
    };
    let (lead, trail) = match (on(0), on(1)) {
        (true, true) => {
            let trail = side.unwrap_or(next_hand);
            (1 - trail, trail)
        }
        (true, false) => (0, 1),
        (false, true) => (1, 0),
        (false, false) => return None,
    };
    Some((lead, trail, side == Some(lead)))
}

/// Projects `p` into the intersection of discs (alternating projections, which converge
/// for convex sets).
fn into_discs(mut p: Vec2, discs: &[(Vec2, f32)]) -> Vec2 {
    for _ in 0..12 {
        let mut moved = false;
        for &(c, r) in discs {
            let d = p - c;
            if d.length() > r {
                p = c + d.normalize_or_zero() * r;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    p
}

/// A whole-body pose in a way search: the torso and the carried limbs' joint angles.
type BodyPose = (Torso, Vec<Vec<f32>>);

/// What [`torso_candidates`] searches around.
#[derive(Clone, Copy)]
struct TorsoQuery {
    /// The two hands' holds (the same hold twice for one hand).
    a: Vec2,
    b: Vec2,
    /// The arms' reach and inner reach.
    reach: f32,
    inner: f32,
    /// How far below the hands the neck likes to hang.
    hang: f32,
    /// The torso now.
    now: Torso,
    /// Whether the body has hips that tilt.
    hips: bool,
    /// The wind's push on the neck.
    sway: Vec2,
    /// Rock in reach: search a grid over the whole reach.
    dense: bool,
    /// The side of the hand on `a` and of the hand on `b` (-1 left, +1 right), when each
    /// hand should stay on its own side of the neck; `None` for a match.
    sides: Option<(f32, f32)>,
    /// The way the climb goes in this move, a unit vector (zero: nowhere): over bare rock
    /// the torso leans with it ([`LEAN`]).
    heading: Vec2,
}

/// How far the torso leans with a move across the wall, in radians at a level move: the
/// neck leads going up or across, the hips going down.
const LEAN: f32 = 0.35;

/// The torso's tilt ([`Torso::tilt`]) that leans with a move along `heading`: the neck
/// towards it going up or across, the hips towards it going down, and upright for a move
/// straight up or down.
fn lean_tilt(heading: Vec2) -> f32 {
    let leads = ((heading.y + 0.4) / 0.4).clamp(-1.0, 1.0);
    -LEAN * heading.x * leads
}

/// Torso candidates for hands on `a` and `b`, the most comfortable first: the neck within
/// reach of both, near a spot hanging `hang` below their middle (pushed by the wind) and
/// near where it is now, the hips below or tilted any way round. `dense` (there is rock
/// in reach) adds a grid over the whole reach; without it the most comfortable spot alone
/// is given where it fits.
fn torso_candidates(q: &TorsoQuery) -> Vec<Torso> {
    let TorsoQuery {
        a,
        b,
        reach,
        inner,
        hang,
        now,
        hips,
        sway,
        dense,
        sides,
        heading,
    } = *q;
    let r = COMFORT * reach;
    // Among the rock the torso turns as the rock lets it; over bare rock it leans with the
    // move (leaning among the rock too crossed the limbs more: see BENCHMARKS.md).
    let lean = if hips && !dense {
        lean_tilt(heading)
    } else {
        0.0
    };
    // A hand on the far side of the neck crosses the other arm: such spots come after
    // every other, nearest first. The sides are the wall's, not the tilted torso's: hips
    // swung out under a hand do not make it the hand's own side.
    let crossed = |p: Vec2| match sides {
        Some((sa, sb)) => [(a, sa), (b, sb)]
            .iter()
            .map(|&(h, s)| (-(h.x - p.x) * s).max(0.0))
            .sum::<f32>(),
        None => 0.0,
    };
    let discs = [(a, r), (b, r)];
    let ideal = (a + b) * 0.5 - Vec2::Y * hang + sway;
    let centre = into_discs(ideal, &discs);
    // Turns from the lean, every way round.
    let tilts: &[f32] = if hips {
        &[
            0.0, 0.45, -0.45, 0.9, -0.9, 1.4, -1.4, 2.0, -2.0, 2.6, -2.6, 3.1,
        ]
    } else {
        &[0.0]
    };
    let fits = |p: Vec2| {
        discs.iter().all(|&(c, r)| {
            let d = p.distance(c);
            d <= r + 1e-4 && d >= (inner + 0.05 * reach).max(NEAREST_HAND * reach)
        })
    };
    if !dense && fits(centre) && crossed(centre) == 0.0 {
        // Without rock in reach nothing can be in the way: the most comfortable spot does.
        return vec![Torso {
            neck: centre,
            tilt: lean,
        }];
    }
    let mut out: Vec<(f32, Torso)> = Vec::new();
    let consider = |p: Vec2, out: &mut Vec<(f32, Torso)>| {
        if !fits(p) {
            return;
        }
        for &turn in tilts {
            let tilt = ik::wrap_angle(lean + turn);
            let wrong = crossed(p);
            let cost = p.distance_squared(centre)
                + 0.1 * p.distance_squared(now.neck)
                + (TILT_COST * reach * turn).powi(2)
                + if wrong > 0.0 {
                    100.0 * reach * reach + wrong * wrong
                } else {
                    0.0
                };
            out.push((cost, Torso { neck: p, tilt }));
        }
    };
    consider(centre, &mut out);
    for ring in [0.08_f32, 0.16, 0.3, 0.45, 0.65, 0.9] {
        let radius = ring * reach;
        let n = if ring < 0.2 { 8 } else { 12 };
        for k in 0..n {
            let angle = std::f32::consts::TAU * (k as f32 + 0.5 * (ring * 10.0).fract()) / n as f32;
            consider(centre + Vec2::from_angle(angle) * radius, &mut out);
        }
    }
    if dense {
        // Among the rock, the spot that works can be anywhere in reach: a grid over it.
        let spacing = 0.1 * reach;
        let (lo, hi) = (a.min(b) - Vec2::splat(r), a.max(b) + Vec2::splat(r));
        let mut y = lo.y;
        while y <= hi.y {
            let mut x = lo.x;
            while x <= hi.x {
                consider(Vec2::new(x, y), &mut out);
                x += spacing;
            }
            y += spacing;
        }
    }
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out.into_iter().map(|(_, t)| t).collect()
}

/// What each limb does through a shift: holds on (to its grip point) or is carried.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Through {
    Holds(Vec2),
    Carried,
}

/// What a shift check needs besides the path.
struct Shift<'a> {
    scene: &'a Scene,
    body: &'a Body,
    torso_len: f32,
    through: &'a [Through],
    /// For each carried limb, the pose it draws up to over the first leg of the path
    /// (`None`, or a missing entry: it keeps its pose).
    carry: &'a [Option<Vec<f32>>],
    /// Whether carried limbs turn with the torso.
    turn: bool,
    solver: Solver,
    roles: &'a [LimbRole],
    /// The pairs of limbs (or a limb and the torso) that may cross; `None`: any (see
    /// [`Ctx::crossings`]).
    allowed: Option<u64>,
    /// The farthest a holding hand's joints may move per unit the torso moves (see
    /// [`joint_lever`]).
    lever: f32,
}

/// The farthest a holding hand's joints may move per unit the torso moves, so that none
/// moves more than [`crate::MAX_JOINT_STEP`] in a tick at the torso's top speed, with a
/// margin for the samples between which the plan does not look: a torso passing close by
/// a hand turns its shoulder fast, and a shift planned so stalls in the tick it gets
/// there.
fn joint_lever(tuning: &Tuning) -> f32 {
    let top = tuning.body_speed * crate::world::TICK;
    if top > 0.0 {
        0.75 * crate::MAX_JOINT_STEP / top
    } else {
        f32::INFINITY
    }
}

impl Shift<'_> {
    /// Checks the legs through `path` from the torso `start` with the limbs at `poses`.
    fn check(
        &self,
        start: Torso,
        mut poses: Vec<Vec<f32>>,
        path: &[Torso],
    ) -> Option<Vec<Vec<f32>>> {
        let Self {
            scene,
            body,
            torso_len,
            through,
            carry,
            turn,
            solver,
            roles,
            allowed,
            lever,
        } = *self;
        let mut limb_points: Vec<Vec<Vec2>> = vec![Vec::new(); body.limbs.len()];
        let mut points = Vec::new();
        let mut from = start;
        // Every limb's joints at the last sample, for the sweep's clearance among the rock.
        let mut last_points: Vec<Vec<Vec2>> = if scene.is_empty() {
            Vec::new()
        } else {
            body.limbs
                .iter()
                .enumerate()
                .map(|(i, limb)| {
                    let base = if roles[i].is_leg() {
                        start.tail(torso_len)
                    } else {
                        start.neck
                    };
                    let mut p = Vec::new();
                    motion::joints(base, limb.chain.lengths(), &poses[i], &mut p);
                    p
                })
                .collect()
        };
        // Each holding limb's chain, set to every sample in turn.
        let mut chains: Vec<Option<Chain>> = vec![None; body.limbs.len()];
        for (leg, &to) in path.iter().enumerate() {
            // Carried limbs hang as they are (a limp limb does not turn with the hips),
            // and on the first leg draw up as they go.
            let leg_start = poses.clone();
            // Fine enough for every point: the torso's travel plus the farthest any point
            // of a limb drawing up moves.
            let drawing: f32 = (0..body.limbs.len())
                .filter_map(|i| match (leg, through[i], carry.get(i)) {
                    (0, Through::Carried, Some(Some(goal))) => {
                        let chain = &body.limbs[i].chain;
                        let levers = motion::lever_arms(chain.lengths());
                        Some(motion::sweep_length(chain, &levers, &leg_start[i], goal))
                    }
                    _ => None,
                })
                .fold(0.0, f32::max);
            let travel = from
                .neck
                .distance(to.neck)
                .max(from.tail(torso_len).distance(to.tail(torso_len)))
                + drawing;
            // Among the rock every point of the way is checked. On bare rock only the
            // holding limbs' reach matters, which is nearly convex (a disc less the arcs
            // the joint limits shut off): a coarser check does.
            let step = if scene.is_empty() {
                OPEN_SHIFT_STEP
            } else {
                SHIFT_STEP
            };
            let steps = ((travel / step).ceil() as usize).max(1);
            let mut last = from;
            for k in 1..=steps {
                let t = k as f32 / steps as f32;
                let torso = from.lerp(to, t);
                let tail = torso.tail(torso_len);
                // How far the torso moved since the last sample.
                let torso_moved = last
                    .neck
                    .distance(torso.neck)
                    .max(last.tail(torso_len).distance(tail));
                last = torso;
                if !scene.is_empty()
                    && torso_segments(torso, torso_len)
                        .iter()
                        .any(|&(p, q)| scene.segment_distance(p, q) <= POSE_CLEARANCE)
                {
                    return None;
                }
                for (i, limb) in body.limbs.iter().enumerate() {
                    let base = if roles[i].is_leg() { tail } else { torso.neck };
                    if let (0, Through::Carried, Some(Some(goal))) = (leg, through[i], carry.get(i))
                    {
                        motion::interpolate_into(
                            &limb.chain,
                            &leg_start[i],
                            goal,
                            t,
                            &mut poses[i],
                        );
                    } else if turn && through[i] == Through::Carried {
                        poses[i].clone_from(&leg_start[i]);
                        poses[i][0] =
                            ik::wrap_angle(poses[i][0] + ik::wrap_angle(torso.tilt - from.tilt));
                    }
                    if let Through::Holds(target) = through[i] {
                        // Reach is a disc less the arcs the joint limits shut off (and an
                        // inner hole, checked below for bare rock): each sample is solved.
                        if base.distance(target) > COMFORT * limb.chain.reach() + 1e-4 {
                            return None;
                        }
                        if scene.is_empty() && k < steps && limb.chain.len() == 2 {
                            // On the way over bare rock only whether it holds matters, and
                            // the pose for the crossing check: the closed form alone.
                            let pose = two_link_hold(&limb.chain, &poses[i], base, target)?;
                            poses[i].copy_from_slice(&pose);
                        } else {
                            let chain = chains[i].get_or_insert_with(|| limb.chain.clone());
                            if chain.set_base(base).is_err() || chain.set_angles(&poses[i]).is_err()
                            {
                                return None;
                            }
                            poses[i] = hold_pose(chain, target, solver)?;
                        }
                        let inner = folded_reach(&limb.chain);
                        if scene.is_empty() && inner > 0.0 {
                            let (a, b) = if roles[i].is_leg() {
                                (from.tail(torso_len), to.tail(torso_len))
                            } else {
                                (from.neck, to.neck)
                            };
                            if planner::obstacles::point_segment_distance(target, a, b) < inner {
                                return None;
                            }
                        }
                    }
                    if !scene.is_empty() {
                        motion::joints(base, limb.chain.lengths(), &poses[i], &mut points);
                        // A holding limb's elbow can swing faster than the torso moves: the
                        // clearance covers half its move since the last sample too.
                        let moved = last_points[i]
                            .iter()
                            .zip(&points)
                            .map(|(p, q)| p.distance(*q))
                            .fold(0.0, f32::max);
                        if scene.polyline_distance(&points)
                            <= POSE_CLEARANCE.max(0.5 * moved + SWEEP_CLEARANCE)
                        {
                            return None;
                        }
                        if matches!(through[i], Through::Holds(_))
                            && !roles[i].is_leg()
                            && moved > lever * torso_moved + 1e-3
                        {
                            // Tracking would spin the arm round its hand faster than a
                            // limb moves (a foot would let go instead, and hang).
                            return None;
                        }
                        last_points[i].clone_from(&points);
                    }
                    if allowed.is_some() {
                        motion::joints(base, limb.chain.lengths(), &poses[i], &mut limb_points[i]);
                    }
                }
                let body_axis = Some((torso.neck, tail));
                match allowed {
                    Some(0) if crate::pose::limbs_cross(&limb_points, body_axis) => return None,
                    Some(bits)
                        if bits != 0
                            && crate::pose::crossing_pairs(&limb_points, body_axis) & !bits
                                != 0 =>
                    {
                        return None;
                    }
                    _ => {}
                }
            }
            from = to;
        }
        Some(poses)
    }

    /// The pose at the end of the straight way from `from` to `to` (the torso in a line,
    /// every carried limb's joints turning evenly), if it is clear.
    fn edge(
        &self,
        (from, from_poses): (Torso, &[Vec<f32>]),
        (to, to_poses): (Torso, &[Vec<f32>]),
    ) -> Option<Vec<Vec<f32>>> {
        let carry: Vec<Option<Vec<f32>>> = (0..self.body.limbs.len())
            .map(|k| (self.through[k] == Through::Carried).then(|| to_poses[k].clone()))
            .collect();
        let edge = Shift {
            carry: &carry,
            ..*self
        };
        edge.check(from, from_poses.to_vec(), &[to])
    }

    /// `path` (from its first pose, which it leaves out, to its last) with the detours a
    /// random search leaves cut short: from each pose kept, the farthest later one (of the
    /// last, then halfway back, a quarter, ...) that a straight way reaches is kept next.
    fn shortcut(&self, path: &[BodyPose]) -> Vec<BodyPose> {
        let mut out = Vec::new();
        let Some(mut at) = path.first().cloned() else {
            return out;
        };
        let last = path.len() - 1;
        let mut i = 0;
        while i < last {
            let mut gap = last - i;
            let (j, poses) = loop {
                if gap <= 1 {
                    // A step of the search itself, already checked.
                    break (i + 1, path[i + 1].1.clone());
                }
                let (to, to_poses) = &path[i + gap];
                if let Some(poses) = self.edge((at.0, &at.1), (*to, to_poses)) {
                    break (i + gap, poses);
                }
                gap /= 2;
            };
            at = (path[j].0, poses);
            out.push(at.clone());
            i = j;
        }
        out
    }

    /// A way for the whole body from `start` (its torso and every limb's pose) to one of
    /// `goals` (each a torso and every limb's pose there), found by seeded RRT-Connect
    /// (Kuffner and LaValle, 2000): one tree from the start and one from the goals, each
    /// growing towards random whole-body poses (the neck within `discs`, the hips' tilt all
    /// the way round, every carried limb's joints) and then reaching for the other. Returns
    /// the waypoints, each a torso and every limb's pose there, ending at a goal, and that
    /// goal's index.
    fn search(
        &self,
        start: BodyPose,
        goals: &[BodyPose],
        discs: &[(Vec2, f32)],
        rng: &mut Pcg64,
    ) -> Option<(Vec<BodyPose>, usize)> {
        use rand::RngExt;
        #[derive(Clone)]
        struct Node {
            torso: Torso,
            poses: Vec<Vec<f32>>,
            parent: usize,
            /// Which goal a node of the goals' tree grew from.
            root: usize,
        }
        /// A tree's nodes, with their torsos and carried joints also laid out flat (a row
        /// of `width` joints per node) for the nearest-node scan.
        #[derive(Default)]
        struct Tree {
            nodes: Vec<Node>,
            torsos: Vec<Torso>,
            joints: Vec<f32>,
        }
        impl Tree {
            fn push(&mut self, node: Node, row_of: &impl Fn(&[Vec<f32>], &mut Vec<f32>)) {
                self.torsos.push(node.torso);
                row_of(&node.poses, &mut self.joints);
                self.nodes.push(node);
            }
            /// Node `i`'s row of carried joints.
            fn row(&self, i: usize, width: usize) -> &[f32] {
                &self.joints[i * width..(i + 1) * width]
            }
        }
        let hips = self.torso_len > 0.0;
        let limbs = &self.body.limbs;
        let levers: Vec<Vec<f32>> = limbs
            .iter()
            .map(|l| motion::lever_arms(l.chain.lengths()))
            .collect();
        let carried: Vec<usize> = (0..limbs.len())
            .filter(|&k| self.through[k] == Through::Carried)
            .collect();
        // Where each carried limb's joints sit in a node's row of `Tree::joints`.
        let mut spans = Vec::with_capacity(carried.len());
        let mut width = 0;
        for &k in &carried {
            let n = limbs[k].chain.len();
            spans.push((k, width..width + n));
            width += n;
        }
        let row_of = |poses: &[Vec<f32>], out: &mut Vec<f32>| {
            for &k in &carried {
                out.extend_from_slice(&poses[k]);
            }
        };
        // The distance from a node (its torso and its row of carried joints) to a torso and
        // every limb's pose: the neck's travel, the hips' turn and the carried limbs' sweeps.
        // The torso's part of it comes first, so that a scan can pass over a node whose
        // torso alone is no nearer than the best so far (each sweep only adds).
        let torso_metric = |node: Torso, torso: Torso| {
            node.neck.distance(torso.neck)
                + 0.6 * self.torso_len * ik::wrap_angle(node.tilt - torso.tilt).abs()
        };
        // Adding the carried limbs' sweeps stops once the sum reaches `bound`.
        let limbs_metric = |mut d: f32, row: &[f32], poses: &[Vec<f32>], bound: f32| {
            for (k, span) in &spans {
                if d >= bound {
                    break;
                }
                let (chain, levers) = (&limbs[*k].chain, &levers[*k]);
                d += 0.5 * motion::sweep_length(chain, levers, &row[span.clone()], &poses[*k]);
            }
            d
        };
        let metric = |node: Torso, row: &[f32], torso: Torso, poses: &[Vec<f32>]| {
            limbs_metric(torso_metric(node, torso), row, poses, f32::INFINITY)
        };
        let (mut lo, mut hi) = (Vec2::splat(f32::NEG_INFINITY), Vec2::splat(f32::INFINITY));
        for &(c, r) in discs {
            lo = lo.max(c - Vec2::splat(r));
            hi = hi.min(c + Vec2::splat(r));
        }
        if lo.x > hi.x || lo.y > hi.y || goals.is_empty() {
            return None;
        }
        let inside = |p: Vec2| discs.iter().all(|&(c, r)| p.distance(c) <= r);
        let step = 3.0_f32;
        // One step from `from` towards (torso, poses): the new node's torso and poses, if
        // the way there is clear.
        let extend = |tree: &Tree,
                      i: usize,
                      torso: Torso,
                      poses: &[Vec<f32>]|
         -> Option<(Torso, Vec<Vec<f32>>, bool)> {
            let from = &tree.nodes[i];
            let d = metric(from.torso, tree.row(i, width), torso, poses);
            let f = if d <= step { 1.0 } else { step / d };
            let new_torso = from.torso.lerp(torso, f);
            let mut new_poses = from.poses.clone();
            for &k in &carried {
                motion::interpolate_into(
                    &limbs[k].chain,
                    &from.poses[k],
                    &poses[k],
                    f,
                    &mut new_poses[k],
                );
            }
            let end = self.edge((from.torso, &from.poses), (new_torso, &new_poses))?;
            Some((new_torso, end, f >= 1.0))
        };
        // The first node nearest by `metric`, read from the tree's flat rows (a failing
        // search scans thousands of nodes per sample). The neck's distance is where the
        // metric starts and each further part only adds to it, so a node is passed over as
        // soon as its sum so far is no nearer than the best.
        let nearest = |tree: &Tree, torso: Torso, poses: &[Vec<f32>]| {
            let (mut best, mut best_d) = (0, f32::INFINITY);
            for (i, node) in tree.torsos.iter().enumerate() {
                if node.neck.distance(torso.neck) >= best_d {
                    continue;
                }
                let d = limbs_metric(
                    torso_metric(*node, torso),
                    tree.row(i, width),
                    poses,
                    best_d,
                );
                if d < best_d {
                    (best, best_d) = (i, d);
                }
            }
            best
        };
        let mut trees = [Tree::default(), Tree::default()];
        trees[0].push(
            Node {
                torso: start.0,
                poses: start.1,
                parent: usize::MAX,
                root: 0,
            },
            &row_of,
        );
        for (g, (torso, poses)) in goals.iter().enumerate() {
            trees[1].push(
                Node {
                    torso: *torso,
                    poses: poses.clone(),
                    parent: usize::MAX,
                    root: g,
                },
                &row_of,
            );
        }
        let mut a = 0;
        for _ in 0..TORSO_SEARCH {
            let torso = Torso {
                neck: Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y)),
                tilt: if hips {
                    rng.random_range(-MAX_TILT..MAX_TILT)
                } else {
                    0.0
                },
            };
            // Carried limbs mostly drawn up as a climber draws them (elbows and knees
            // out), now and then anyhow, so that no way the rock leaves is out of reach.
            let down = torso.tail(1.0) - torso.neck;
            let mut poses = trees[0].nodes[0].poses.clone();
            for &k in &carried {
                if rng.random_bool(NATURAL_SAMPLES) {
                    let out = rng.random_range(0.0..2.0);
                    let fold = rng.random_range(0.3..2.5);
                    poses[k] = drawn_up(self.roles[k], down, out, fold, poses[k].len());
                } else {
                    for x in &mut poses[k] {
                        *x = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
                    }
                }
            }
            if !inside(torso.neck) {
                continue;
            }
            let near = nearest(&trees[a], torso, &poses);
            let Some((t_new, p_new, _)) = extend(&trees[a], near, torso, &poses) else {
                a = 1 - a;
                continue;
            };
            let root = trees[a].nodes[near].root;
            trees[a].push(
                Node {
                    torso: t_new,
                    poses: p_new.clone(),
                    parent: near,
                    root,
                },
                &row_of,
            );
            let new_a = trees[a].nodes.len() - 1;
            // The other tree reaches for it.
            let b = 1 - a;
            let mut at = nearest(&trees[b], t_new, &p_new);
            while let Some((t, p, arrived)) = extend(&trees[b], at, t_new, &p_new) {
                let root = trees[b].nodes[at].root;
                trees[b].push(
                    Node {
                        torso: t,
                        poses: p,
                        parent: at,
                        root,
                    },
                    &row_of,
                );
                at = trees[b].nodes.len() - 1;
                if arrived {
                    let walk = |tree: &Tree, mut i: usize| {
                        let tree = &tree.nodes;
                        let mut out = vec![(tree[i].torso, tree[i].poses.clone())];
                        while tree[i].parent != usize::MAX {
                            i = tree[i].parent;
                            out.push((tree[i].torso, tree[i].poses.clone()));
                        }
                        out
                    };
                    let (from_start, to_goal, goal) = if a == 0 {
                        (
                            walk(&trees[0], new_a),
                            walk(&trees[1], at),
                            trees[1].nodes[at].root,
                        )
                    } else {
                        (
                            walk(&trees[0], at),
                            walk(&trees[1], new_a),
                            trees[1].nodes[new_a].root,
                        )
                    };
                    let mut path: Vec<BodyPose> = from_start.into_iter().rev().collect();
                    path.extend(to_goal.into_iter().skip(1));
                    return Some((self.shortcut(&path), goal));
                }
                if trees[b].nodes.len() > 4 * TORSO_SEARCH {
                    break;
                }
            }
            a = 1 - a;
        }
        None
    }
}

/// The links of every limb but `except`, each at its pose in `poses` on the torso `torso`,
/// and the torso itself: what a moving limb may not cross. Parts that `except` may cross
/// (bits of `allowed`, as [`crate::pose::crossing_pairs`]) are left out.
fn body_segments(
    body: &Body,
    roles: &[LimbRole],
    torso: Torso,
    torso_len: f32,
    poses: &[Vec<f32>],
    (except, allowed): (usize, u64),
) -> Vec<(Vec2, Vec2)> {
    let tail = torso.tail(torso_len);
    let mut out = Vec::new();
    if torso_len > 0.0 && allowed & crate::pose::torso_bit(except) == 0 {
        out.push((torso.neck, tail));
    }
    let mut points = Vec::new();
    for (k, limb) in body.limbs.iter().enumerate() {
        if k == except || allowed & crate::pose::pair_bit(k, except) != 0 {
            continue;
        }
        let base = if roles[k].is_leg() { tail } else { torso.neck };
        let pose = poses.get(k).map_or(limb.chain.angles(), Vec::as_slice);
        motion::joints(base, limb.chain.lengths(), pose, &mut points);
        out.extend(points.windows(2).map(|w| (w[0], w[1])));
    }
    out
}

/// Ways for the torso from `now` to `to`: straight; turning the hips first; moving first
/// and turning last; and upright through both ends.
fn shift_paths(now: Torso, to: Torso, hips: bool) -> Vec<Vec<Torso>> {
    let mut paths = vec![vec![to]];
    if hips {
        let turn_first = Torso {
            neck: now.neck,
            tilt: to.tilt,
        };
        let turn_last = Torso {
            neck: to.neck,
            tilt: now.tilt,
        };
        paths.push(vec![turn_first, to]);
        paths.push(vec![turn_last, to]);
        paths.push(vec![
            Torso {
                neck: now.neck,
                tilt: 0.0,
            },
            Torso {
                neck: to.neck,
                tilt: 0.0,
            },
            to,
        ]);
    }
    paths
}

/// The joint angles of a limb in role `role` drawn up as a climber does, on a torso whose
/// hips lie along `down` from the neck: the first link `out` radians out to the limb's own
/// side from straight down (legs) or up (arms), every later joint folded by `fold` the way
/// it bends (the knee out to its side, the shin back under it).
fn drawn_up(role: LimbRole, down: Vec2, out: f32, fold: f32, joints: usize) -> Vec<f32> {
    let (dir, side, bend) = match role {
        LimbRole::Leg(side) => (down, side.sign(), -side.sign()),
        LimbRole::Arm(side) => (-down, side.sign(), side.sign()),
        LimbRole::Chain => (-down, 1.0, 1.0),
    };
    let across = Vec2::new(-down.y, down.x) * side;
    let mut angles = vec![bend * fold; joints];
    if let Some(first) = angles.first_mut() {
        *first = (dir * out.cos() + across * out.sin()).to_angle();
    }
    angles
}

/// For each carried limb, a pose drawn up out of the way: folded at the second joint, the
/// first link pointing up (arms) or down (legs) from the torso, whichever of a few clears
/// the rock best at the torso `to`. `None` for holding limbs, or when none is clear.
fn tucked(
    scene: &Scene,
    body: &Body,
    to: Torso,
    torso_len: f32,
    through: &[Through],
    roles: &[LimbRole],
) -> Vec<Option<Vec<f32>>> {
    let tail = to.tail(torso_len);
    let down = (tail - to.neck).try_normalize().unwrap_or(-Vec2::Y);
    let mut points = Vec::new();
    body.limbs
        .iter()
        .enumerate()
        .map(|(i, limb)| {
            if through[i] != Through::Carried {
                return None;
            }
            // Drawn up as a climber does: the knee (or elbow) out to its own side, the
            // shin (or forearm) folded back under it, the way the joint bends. The most
            // natural clear pose wins; where no anatomical one is clear, any fold will do.
            let base = if roles[i].is_leg() { tail } else { to.neck };
            let dir = if roles[i].is_leg() { down } else { -down };
            let n = limb.chain.len();
            let natural = [1.2_f32, 0.9, 1.5, 0.6, 1.8, 0.3]
                .into_iter()
                .flat_map(move |out| [1.4, 2.2, 0.7].map(|fold| (out, fold)))
                .map(|(out, fold)| drawn_up(roles[i], down, out, fold, n));
            let any = [0.0_f32, 0.5, -0.5, 1.0, -1.0]
                .into_iter()
                .flat_map(move |turn| [2.7_f32, -2.7].map(|fold| (dir.to_angle() + turn, fold)))
                .map(|(first, fold)| {
                    let mut angles = vec![fold; n];
                    angles[0] = first;
                    angles
                });
            for angles in natural.chain(any) {
                let mut chain = limb.chain.clone();
                if chain.set_angles(&angles).is_err() {
                    continue;
                }
                let angles = chain.angles().to_vec();
                motion::joints(base, chain.lengths(), &angles, &mut points);
                if scene.polyline_distance(&points) > POSE_CLEARANCE {
                    return Some(angles);
                }
            }
            None
        })
        .collect()
}

fn plan_hands(
    ctx: &mut Ctx<'_>,
    body: &Body,
    at: MilestoneId,
    from: Vec2,
    to: Vec2,
    next: MilestoneId,
    next_hand: usize,
) -> Result<VecDeque<Motion>, HopRefusal> {
    // Neither hand on the climber's hold (a hand that moved on from it was stopped short):
    // the hop starts from a hand's own hold, the one nearer the next hold.
    let (at, from) = if hands(body, at, (from, to), next_hand).is_some() {
        (at, from)
    } else {
        let held = (0..2).filter_map(|k| match body.limbs[k].grip {
            Some(Grip::Hold(h)) => ctx.position(h).map(|p| (h, p)),
            _ => None,
        });
        held.min_by(|a, b| a.1.distance(to).total_cmp(&b.1.distance(to)))
            .ok_or(HopRefusal::NoSupport)?
    };
    let Some((lead, trail, crosses)) = hands(body, at, (from, to), next_hand) else {
        return Err(HopRefusal::NoSupport);
    };
    let reach = body.limbs[trail].chain.reach();
    let hop = from.distance(to);
    if hop > 2.0 * COMFORT * reach {
        return Err(HopRefusal::OutOfReach {
            hop,
            reach: 2.0 * COMFORT * reach,
        });
    }
    let torso_len = ctx.spec.torso_length();
    let leg_reach = body.limbs.get(2).map_or(0.0, |l| l.chain.reach());
    let scene = Scene::around(
        ctx.obstacles(),
        (from + to) * 0.5,
        hop * 0.5 + reach + torso_len + leg_reach + HEAD + 1.0,
    );
    if ctx.crossings == Crossings::Through {
        // A cross-through: the moving hand past the staying one, in front of the body.
        if (to - from).dot(right_of(body)) * hand_side(lead) <= 0.0 {
            return Err(HopRefusal::NoClearPath);
        }
        let bits = crate::pose::pair_bit(lead, trail) | crate::pose::torso_bit(trail);
        ctx.crossings = Crossings::Kept(bits | crate::pose::body_crossings(body));
        let planned = hand_hop(ctx, &scene, body, (lead, trail), from, to, next);
        ctx.crossings = Crossings::Through;
        if planned.is_ok() {
            ctx.crossed_through = bits;
        }
        return planned;
    }
    if crosses
        && ctx.roundabout
        && let Some(uncrossed) = uncross(ctx, &scene, body, (lead, trail), at, from, (to, next))
    {
        return Ok(uncrossed);
    }
    let first = hand_hop(ctx, &scene, body, (lead, trail), from, to, next);
    let Err(refusal) = first else {
        return first;
    };
    if !ctx.roundabout {
        return Err(refusal);
    }
    // Fallbacks, each a few limb moves before the hop: the legs drawn up out of the way;
    // the hand that stays taking its hold again with the other bend (it may be bent the
    // wrong way for every torso position), hanging on the other hand meanwhile; both.
    let mut starts: Vec<(Body, VecDeque<Motion>)> = Vec::new();
    if let Some(t) = tuck_legs(ctx, &scene, body) {
        starts.push(t);
    }
    let mut regripped = Vec::new();
    for (b, prefix) in std::iter::once((body.clone(), VecDeque::new())).chain(starts.clone()) {
        for (rb, m) in regrips(ctx, &scene, &b, lead, trail, at, from) {
            let mut p = prefix.clone();
            p.push_back(m);
            regripped.push((rb, p));
        }
    }
    starts.extend(regripped);
    for (b, prefix) in starts {
        if let Ok(rest) = hand_hop(ctx, &scene, &b, (lead, trail), from, to, next) {
            let mut motions = prefix;
            motions.extend(rest);
            return Ok(motions);
        }
    }
    Err(refusal)
}

/// Ways round a hop whose moving hand (`trail`) would cross the hand that stays on `at`
/// (`lead`), in the order a climber tries them:
/// 1. the other hand moves instead: `lead` goes on from `at` to the next hold while
///    `trail` keeps its own hold, where that is within reach and does not cross;
/// 2. `trail` follows to a hold beside `at` on its own side (the hop is then planned
///    again from there, and goes by 1);
/// 3. `trail` matches on `at` (both hands on one hold: the hand on the next hold's side
///    moves from there).
///
/// `None` when none of them can be made: the hand crosses.
fn uncross(
    ctx: &mut Ctx<'_>,
    scene: &Scene,
    body: &Body,
    (lead, trail): (usize, usize),
    at: MilestoneId,
    from: Vec2,
    (to, next): (Vec2, MilestoneId),
) -> Option<VecDeque<Motion>> {
    let right = right_of(body);
    let reach = body.limbs[lead].chain.reach();
    let margin = CROSS_SIDE * reach;
    if let Some(Grip::Hold(other)) = body.limbs[trail].grip
        && let Some(kept) = ctx.position(other)
        && kept.distance(to) <= 2.0 * COMFORT * reach
        && (to - kept).dot(right) * hand_side(lead) >= -margin
        && let Ok(m) = hand_hop(ctx, scene, body, (trail, lead), kept, to, next)
    {
        return Some(m);
    }
    let beside = from + right * (hand_side(trail) * 1.5 * margin);
    let is_beside = |p: Vec2| {
        p.distance(from) <= 0.5 * reach && (p - from).dot(right) * hand_side(trail) >= margin
    };
    // A hand already beside `at` followed before, and the other hand could not go on
    // from there: it matches instead (following again would go round in circles).
    let followed = match body.limbs[trail].grip {
        Some(Grip::Hold(h)) => ctx.position(h).is_some_and(is_beside),
        _ => false,
    };
    let mut follows: Vec<(f32, MilestoneId, Vec2)> = ctx
        .roadmap
        .within(from, 0.5 * reach)
        .into_iter()
        .filter(|&h| !followed && h != at && h != next && (ctx.foothold)(h))
        .filter_map(|h| {
            let p = ctx.position(h)?;
            (is_beside(p) && p.distance(to) <= 2.0 * COMFORT * reach)
                .then(|| (p.distance(beside), h, p))
        })
        .collect();
    follows.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, h, p) in follows.into_iter().take(3) {
        if let Ok(m) = hand_hop(ctx, scene, body, (lead, trail), from, p, h) {
            return Some(m);
        }
    }
    hand_hop(ctx, scene, body, (lead, trail), from, from, at).ok()
}

/// The body with its legs drawn up (folded, clear of the rock, free) and the swings that
/// do it; `None` when no leg can be drawn up or none needs it.
fn tuck_legs(ctx: &mut Ctx<'_>, scene: &Scene, body: &Body) -> Option<(Body, VecDeque<Motion>)> {
    let roles = ctx.spec.roles();
    if !roles.iter().any(|r| r.is_leg()) {
        return None;
    }
    let torso_len = ctx.spec.torso_length();
    let through: Vec<Through> = roles
        .iter()
        .map(|r| {
            if r.is_leg() {
                Through::Carried
            } else {
                Through::Holds(Vec2::ZERO)
            }
        })
        .collect();
    let tucks = tucked(scene, body, Torso::of(body), torso_len, &through, roles);
    let mut out = body.clone();
    let mut motions = VecDeque::new();
    for (k, tuck) in tucks.into_iter().enumerate() {
        let Some(tuck) = tuck else { continue };
        let chain = &body.limbs[k].chain;
        if motion::joint_span(chain, chain.angles(), &tuck) < 0.1 {
            continue;
        }
        let mut checker = Checker::new(scene, chain);
        let Ok(waypoints) = motion::plan_swing_to(chain, &tuck, &mut checker, ctx.rng) else {
            continue;
        };
        if out.limbs[k].chain.set_angles(&tuck).is_err() {
            continue;
        }
        out.limbs[k].grip = None;
        motions.push_back(Motion::Swing {
            limb: k,
            waypoints,
            grip: None,
            target: out.limbs[k].chain.end_effector(),
        });
    }
    (!motions.is_empty()).then_some((out, motions))
}

/// The staying hand taking its hold again with another bend, while the other hand holds
/// on: the bodies after it, with the swing that does it.
fn regrips(
    ctx: &mut Ctx<'_>,
    scene: &Scene,
    body: &Body,
    lead: usize,
    trail: usize,
    at: MilestoneId,
    from: Vec2,
) -> Vec<(Body, Motion)> {
    let mut out = Vec::new();
    let Some(Grip::Hold(other)) = body.limbs[trail].grip else {
        return out;
    };
    let Some(other_at) = ctx.position(other) else {
        return out;
    };
    if other_at.distance(body.neck) > COMFORT * body.limbs[trail].chain.reach() {
        return out;
    }
    let chain = &body.limbs[lead].chain;
    let mut checker = Checker::new(scene, chain);
    let Ok(goals) = motion::goal_poses(chain, from, ctx.solver, &mut checker, ctx.rng) else {
        return out;
    };
    for goal in goals
        .into_iter()
        .filter(|g| motion::joint_span(chain, chain.angles(), g) > 0.2)
    {
        let mut checker = Checker::new(scene, chain);
        let Ok(waypoints) = motion::plan_swing_to(chain, &goal, &mut checker, ctx.rng) else {
            continue;
        };
        let mut b = body.clone();
        if b.limbs[lead].chain.set_angles(&goal).is_err() {
            continue;
        }
        out.push((
            b,
            Motion::Swing {
                limb: lead,
                waypoints,
                grip: Some(Grip::Hold(at)),
                target: from,
            },
        ));
    }
    out
}

/// The swing of the moving hand `trail` to `to` from the body at `torso` with every limb at
/// `poses`, clear of the rock and crossing no part of the body the plan may not
/// ([`Ctx::crossings`]); `None` when the hand cannot be set at that pose.
fn trail_swing(
    ctx: &mut Ctx<'_>,
    scene: &Scene,
    body: &Body,
    trail: usize,
    (torso, poses): (Torso, &[Vec<f32>]),
    to: Vec2,
) -> Option<Result<Waypoints, SwingRefusal>> {
    let mut chain = body.limbs[trail].chain.clone();
    if chain.set_base(torso.neck).is_err() || chain.set_angles(&poses[trail]).is_err() {
        return None;
    }
    let mut checker = Checker::new(scene, &chain).preferring(&body.limbs[trail].anatomy);
    if let Some(allowed) = ctx.crossings.allowed() {
        checker = checker.avoiding(body_segments(
            body,
            ctx.spec.roles(),
            torso,
            ctx.spec.torso_length(),
            poses,
            (trail, allowed),
        ));
    }
    Some(motion::plan_swing(
        &chain,
        to,
        ctx.solver,
        &mut checker,
        ctx.rng,
    ))
}

/// The hop with `hands.0` staying on `from` and `hands.1` moving to `to`: the torso to a
/// comfortable clear spot (with the limbs that cannot hold on through the move let go
/// first), then the moving hand's swing.
fn hand_hop(
    ctx: &mut Ctx<'_>,
    scene: &Scene,
    body: &Body,
    (lead, trail): (usize, usize),
    from: Vec2,
    to: Vec2,
    next: MilestoneId,
) -> Result<VecDeque<Motion>, HopRefusal> {
    let roles = ctx.spec.roles();
    let arm = &body.limbs[trail].chain;
    let reach = arm.reach();
    let torso_len = ctx.spec.torso_length();
    let hang = match ctx.spec {
        BodySpec::TwoArm { neck_offset, .. } | BodySpec::FourLimb { neck_offset, .. } => {
            neck_offset.min(COMFORT * reach)
        }
        _ => 0.0,
    };
    let now = Torso::of(body);
    let candidates = torso_candidates(&TorsoQuery {
        a: from,
        b: to,
        reach,
        inner: folded_reach(arm),
        hang,
        now,
        hips: torso_len > 0.0,
        sway: ctx.wind * ctx.tuning.sway,
        dense: !scene.is_empty(),
        sides: Some((hand_side(lead), hand_side(trail))),
        heading: (to
            - grip_point(ctx.roadmap, body.limbs[trail].grip)
                .unwrap_or_else(|| body.limbs[trail].chain.end_effector()))
        .normalize_or_zero(),
    });
    let grips: Vec<Option<Vec2>> = body
        .limbs
        .iter()
        .map(|l| grip_point(ctx.roadmap, l.grip))
        .collect();
    let mut last = HopRefusal::NoClearTorso;
    let mut tried = 0;
    let mut failed: Vec<Torso> = Vec::new();
    let mut search_goals: Vec<Torso> = Vec::new();
    let mut points = Vec::new();
    for torso in candidates {
        if tried >= TORSO_TRIES {
            break;
        }
        if !scene.is_empty()
            && torso_segments(torso, torso_len)
                .iter()
                .any(|&(p, q)| scene.segment_distance(p, q) <= POSE_CLEARANCE)
        {
            continue;
        }
        // The hand that stays must reach its hold from here, clear of the rock.
        let mut lead_chain = body.limbs[lead].chain.clone();
        if lead_chain.set_base(torso.neck).is_err() {
            continue;
        }
        let Some(lead_pose) = hold_pose(&lead_chain, from, ctx.solver) else {
            continue;
        };
        if !scene.is_empty() {
            motion::joints(torso.neck, lead_chain.lengths(), &lead_pose, &mut points);
            if scene.polyline_distance(&points) <= POSE_CLEARANCE {
                continue;
            }
        }
        // One try per neighbourhood: a candidate next to one that failed fails the same way.
        if failed.iter().any(|f: &Torso| {
            f.neck.distance(torso.neck) < 0.06 * reach
                && ik::wrap_angle(f.tilt - torso.tilt).abs() < 0.3
        }) {
            continue;
        }
        failed.push(torso);
        tried += 1;
        let tail = torso.tail(torso_len);
        let tail_now = now.tail(torso_len);
        // Each other limb holds on through the shift if its grip stays within reach at
        // both ends; else it lets go first and is carried.
        let through: Vec<Through> = (0..body.limbs.len())
            .map(|k| {
                let Some(g) = grips[k] else {
                    return Through::Carried;
                };
                if k == lead {
                    return Through::Holds(g);
                }
                let (b0, b1) = if roles[k].is_leg() {
                    (tail_now, tail)
                } else {
                    (now.neck, torso.neck)
                };
                let r = COMFORT * body.limbs[k].chain.reach();
                // A foot stays only where it stays below the hips on its own side.
                let placed = match roles[k] {
                    LimbRole::Leg(side) => foot_spot(torso.neck, tail, side.sign(), g),
                    _ => true,
                };
                if g.distance(b0) <= r && g.distance(b1) <= r && placed {
                    Through::Holds(g)
                } else {
                    Through::Carried
                }
            })
            .collect();
        let only_lead: Vec<Through> = (0..body.limbs.len())
            .map(|k| {
                if k == lead {
                    through[k]
                } else {
                    Through::Carried
                }
            })
            .collect();
        let mut plan = None;
        let none = vec![None; body.limbs.len()];
        'paths: for path in shift_paths(now, torso, torso_len > 0.0) {
            for attempt in [&through, &only_lead] {
                // Carried limbs as they are, then drawn up out of the way.
                let tucks = tucked(scene, body, torso, torso_len, attempt, roles);
                for carry in [&none, &tucks] {
                    let shift = Shift {
                        scene,
                        body,
                        torso_len,
                        through: attempt,
                        carry,
                        turn: false,
                        solver: ctx.solver,
                        roles,
                        allowed: ctx.crossings.allowed(),
                        lever: joint_lever(ctx.tuning),
                    };
                    if let Some(poses) = shift.check(
                        now,
                        body.limbs
                            .iter()
                            .map(|l| l.chain.angles().to_vec())
                            .collect(),
                        &path,
                    ) {
                        plan = Some((attempt.clone(), path, poses, carry.clone()));
                        break 'paths;
                    }
                    if tucks.iter().all(Option::is_none) {
                        break;
                    }
                }
                if through == only_lead {
                    break;
                }
            }
        }
        if plan.is_none() && search_goals.len() < TORSO_SEARCHES {
            search_goals.push(torso);
        }
        let Some((through, path, poses, carry)) = plan else {
            last = HopRefusal::NoClearPath;
            continue;
        };
        let Some(swing) = trail_swing(ctx, scene, body, trail, (torso, &poses), to) else {
            continue;
        };
        match swing {
            Ok(waypoints) => {
                let mut motions = VecDeque::new();
                for (k, t) in through.iter().enumerate() {
                    if *t == Through::Carried && grips[k].is_some() {
                        motions.push_back(Motion::Lift { limb: k });
                    }
                }
                // Each leg as checked: the first one draws the carried limbs up, even where
                // the torso stays put.
                let mut at = now;
                let drawing = carry.iter().any(Option::is_some);
                let mut carry = Some(carry);
                for (k, w) in path.into_iter().enumerate() {
                    let moves = w.neck.distance(at.neck) > 1e-4
                        || ik::wrap_angle(w.tilt - at.tilt).abs() > 1e-4;
                    let carry = carry.take().unwrap_or_default();
                    if moves || (k == 0 && drawing) {
                        motions.push_back(Motion::Shift {
                            to: w,
                            carry,
                            turn: false,
                        });
                    }
                    at = w;
                }
                motions.push_back(Motion::Swing {
                    limb: trail,
                    waypoints,
                    grip: Some(Grip::Hold(next)),
                    target: to,
                });
                return Ok(motions);
            }
            Err(e) => last = e.into(),
        }
    }
    // No straight way to any: the climber hangs on the staying hand alone while a search
    // over its whole body (the torso and every other limb's joints) finds a way to one of
    // the first few torso positions from which the moving hand can reach the next hold.
    // The search is the expensive last resort, tried as every plan is: first with no limb
    // crossing another, then (the plan without that rule) any way.
    if search_goals.is_empty() {
        return Err(last);
    }
    let only_lead: Vec<Through> = (0..body.limbs.len())
        .map(|k| {
            if k == lead {
                Through::Holds(from)
            } else {
                Through::Carried
            }
        })
        .collect();
    let shift = Shift {
        scene,
        body,
        torso_len,
        through: &only_lead,
        carry: &[],
        turn: false,
        solver: ctx.solver,
        roles,
        allowed: ctx.crossings.allowed(),
        lever: joint_lever(ctx.tuning),
    };
    let discs = [(from, COMFORT * body.limbs[lead].chain.reach())];
    // Each goal: the torso there, the staying hand on its hold, the other limbs drawn up,
    // and the moving hand's swing from there already planned.
    let mut goals: Vec<BodyPose> = Vec::new();
    let mut swings: Vec<Waypoints> = Vec::new();
    for &torso in &search_goals {
        let tucks = tucked(scene, body, torso, torso_len, &only_lead, roles);
        let mut poses: Vec<Vec<f32>> = body
            .limbs
            .iter()
            .enumerate()
            .map(|(k, l)| {
                tucks[k]
                    .clone()
                    .unwrap_or_else(|| l.chain.angles().to_vec())
            })
            .collect();
        let mut lead_chain = body.limbs[lead].chain.clone();
        let Some(lead_pose) = lead_chain
            .set_base(torso.neck)
            .ok()
            .and_then(|()| hold_pose(&lead_chain, from, ctx.solver))
        else {
            continue;
        };
        poses[lead] = lead_pose;
        // The goal pose itself must be clear.
        if shift.check(torso, poses.clone(), &[torso]).is_none() {
            continue;
        }
        if let Some(Ok(w)) = trail_swing(ctx, scene, body, trail, (torso, &poses), to) {
            goals.push((torso, poses));
            swings.push(w);
        }
    }
    let start: Vec<Vec<f32>> = body
        .limbs
        .iter()
        .map(|l| l.chain.angles().to_vec())
        .collect();
    let Some((path, goal)) = shift.search((now, start), &goals, &discs, ctx.rng) else {
        return Err(HopRefusal::NoClearPath);
    };
    let waypoints = swings.swap_remove(goal);
    let mut motions: VecDeque<Motion> = (0..body.limbs.len())
        .filter(|&j| j != lead && grips[j].is_some())
        .map(|limb| Motion::Lift { limb })
        .collect();
    motions.extend(path.into_iter().map(|(to, poses)| {
        Motion::Shift {
            to,
            carry: poses
                .into_iter()
                .enumerate()
                .map(|(k, p)| (k != lead).then_some(p))
                .collect(),
            turn: false,
        }
    }));
    motions.push_back(Motion::Swing {
        limb: trail,
        waypoints,
        grip: Some(Grip::Hold(next)),
        target: to,
    });
    Ok(motions)
}

/// Whether `p` is a place for the foot on side `sign` (-1 left, +1 right): below the hips
/// and on its own side of them, along the body's axis.
fn foot_spot(neck: Vec2, tail: Vec2, sign: f32, p: Vec2) -> bool {
    let up = (neck - tail).try_normalize().unwrap_or(Vec2::Y);
    let right = Vec2::new(up.y, -up.x);
    let d = p - tail;
    d.dot(up) < -1.0 && d.dot(right) * sign >= 0.0
}

/// A swing of a free foot onto a foothold within reach below the hips, or onto bare rock.
fn plan_foot(ctx: &mut Ctx<'_>, body: &Body, leg: usize) -> Option<Motion> {
    let BodySpec::FourLimb { leg_offset, .. } = ctx.spec else {
        return None;
    };
    let chain = &body.limbs[leg].chain;
    let reach = chain.reach();
    let hips = body.tail;
    let side = ctx.spec.roles()[leg];
    let sign = match side {
        LimbRole::Leg(s) => s.sign(),
        _ => 1.0,
    };
    let tilt = Torso::of(body).tilt;
    let mut ideal = Vec2::new(sign * leg_offset.0, -leg_offset.1);
    let lo = folded_reach(chain) + 0.1 * reach;
    let hi = 0.9 * reach;
    ideal = ideal.clamp_length(lo.min(hi), hi);
    let ideal = hips + Vec2::from_angle(tilt).rotate(ideal);
    let scene = Scene::around(ctx.obstacles(), hips, reach + 1.0);
    // The footholds in reach, nearest the hips first (ties by id): only the few below the
    // hips on the foot's own side are kept, and only those sorted.
    let mut holds: Vec<(f32, MilestoneId, Vec2)> = Vec::new();
    ctx.roadmap.for_each_within(hips, hi, |h, p, d| {
        if foot_spot(body.neck, body.tail, sign, p) && d >= lo && (ctx.foothold)(h) {
            holds.push((d, h, p));
        }
    });
    holds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut candidates: Vec<(f32, Grip, Vec2)> = holds
        .into_iter()
        .map(|(_, h, p)| (p.distance(ideal) - 1.5, Grip::Hold(h), p))
        .collect();
    for turn in [0.0_f32, 20.0, -20.0, 40.0, -40.0] {
        for scale in [1.0_f32, 0.8] {
            let p = hips + Vec2::from_angle(turn.to_radians()).rotate(ideal - hips) * scale;
            if scene.point_distance(p) > 0.5 {
                candidates.push((p.distance(ideal), Grip::Point(p), p));
            }
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let others = if let Some(allowed) = ctx.crossings.allowed() {
        let poses: Vec<Vec<f32>> = body
            .limbs
            .iter()
            .map(|l| l.chain.angles().to_vec())
            .collect();
        let torso_len = ctx.spec.torso_length();
        body_segments(
            body,
            ctx.spec.roles(),
            Torso::of(body),
            torso_len,
            &poses,
            (leg, allowed),
        )
    } else {
        Vec::new()
    };
    for (_, grip, target) in candidates.into_iter().take(8) {
        let mut checker = Checker::new(&scene, chain)
            .preferring(&body.limbs[leg].anatomy)
            .avoiding(others.clone());
        if let Ok(waypoints) = motion::plan_swing(chain, target, ctx.solver, &mut checker, ctx.rng)
        {
            return Some(Motion::Swing {
                limb: leg,
                waypoints,
                grip: Some(grip),
                target,
            });
        }
    }
    None
}

/// The body of a climber gripping its start hold `start` at `at`, in a pose clear of the
/// obstacles: a serial chain standing off the hold (upright if it can), arms both on the
/// hold with the torso hanging below, feet on the rock below the hips where they reach.
///
/// # Errors
/// [`HopRefusal::NoClearPose`] or [`HopRefusal::NoClearTorso`] when no such pose is found.
pub(crate) fn start_body(
    ctx: &mut Ctx<'_>,
    start: MilestoneId,
    at: Vec2,
) -> Result<Body, HopRefusal> {
    let spec = ctx.spec;
    let mut body = Body::new(spec, start, at).map_err(|_| HopRefusal::NoClearPose)?;
    let reach = spec.reach();
    let scene = Scene::around(
        ctx.obstacles(),
        at,
        2.0 * reach + spec.torso_length() + HEAD + 1.0,
    );
    if scene.is_empty() {
        return Ok(body);
    }
    let mut points = Vec::new();
    match spec {
        BodySpec::Cartwheel { .. } | BodySpec::Worm { .. } => {
            let chain = &mut body.limbs[0].chain;
            let n = chain.len();
            let mut tries: Vec<Vec<f32>> = Vec::new();
            for k in 0..24 {
                let first = std::f32::consts::FRAC_PI_2 + k as f32 * std::f32::consts::TAU / 24.0;
                let mut straight = vec![0.0; n];
                straight[0] = first;
                tries.push(straight);
                if n >= 2 {
                    let mut folded = vec![0.0; n];
                    folded[0] = first;
                    folded[1] = 2.5;
                    tries.push(folded);
                }
            }
            for angles in tries {
                motion::joints(at, chain.lengths(), &angles, &mut points);
                if scene.polyline_distance(&points) > POSE_CLEARANCE {
                    chain
                        .set_angles(&angles)
                        .map_err(|_| HopRefusal::NoClearPose)?;
                    return Ok(body);
                }
            }
            Err(HopRefusal::NoClearPose)
        }
        BodySpec::TwoArm { arm, .. } | BodySpec::FourLimb { arm, .. } => {
            let reach: f32 = arm.iter().sum();
            let inner = folded_reach(&body.limbs[0].chain);
            let hang = match spec {
                BodySpec::TwoArm { neck_offset, .. } | BodySpec::FourLimb { neck_offset, .. } => {
                    neck_offset.min(COMFORT * reach)
                }
                _ => 0.0,
            };
            let torso_len = spec.torso_length();
            let now = Torso::of(&body);
            for torso in torso_candidates(&TorsoQuery {
                a: at,
                b: at,
                reach,
                inner,
                hang,
                now,
                hips: torso_len > 0.0,
                sway: Vec2::ZERO,
                dense: true,
                sides: None,
                heading: Vec2::ZERO,
            }) {
                if torso_segments(torso, torso_len)
                    .iter()
                    .any(|&(p, q)| scene.segment_distance(p, q) <= POSE_CLEARANCE)
                {
                    continue;
                }
                let mut trial = body.clone();
                trial.neck = torso.neck;
                trial.tail = torso.tail(torso_len);
                let mut ok = true;
                for k in 0..2 {
                    let chain = &mut trial.limbs[k].chain;
                    let placed = chain.set_base(torso.neck).is_ok()
                        && hold_pose(chain, at, ctx.solver)
                            .is_some_and(|pose| chain.set_angles(&pose).is_ok());
                    let clear = placed && {
                        motion::joints(torso.neck, chain.lengths(), chain.angles(), &mut points);
                        scene.polyline_distance(&points) > POSE_CLEARANCE
                    };
                    ok &= clear;
                }
                if !ok {
                    continue;
                }
                // Legs: on their spot if clear, else hanging clear, else folded up.
                let mut legs_ok = true;
                for k in 2..trial.limbs.len() {
                    let tail = trial.tail;
                    let limb = &mut trial.limbs[k];
                    if limb.chain.set_base(tail).is_err() {
                        legs_ok = false;
                        break;
                    }
                    let clear = |chain: &Chain, points: &mut Vec<Vec2>| {
                        motion::joints(chain.base(), chain.lengths(), chain.angles(), points);
                        scene.polyline_distance(points) > POSE_CLEARANCE
                    };
                    if clear(&limb.chain, &mut points) {
                        continue;
                    }
                    limb.grip = None;
                    let n = limb.chain.len();
                    let mut placed = false;
                    for k in 0..12 {
                        let mut angles = vec![0.0; n];
                        angles[0] =
                            -std::f32::consts::FRAC_PI_2 + k as f32 * std::f32::consts::TAU / 12.0;
                        if n >= 2 {
                            angles[1] = 2.6;
                        }
                        if limb.chain.set_angles(&angles).is_ok() && clear(&limb.chain, &mut points)
                        {
                            placed = true;
                            break;
                        }
                    }
                    legs_ok &= placed;
                }
                if legs_ok {
                    return Ok(trial);
                }
            }
            Err(HopRefusal::NoClearTorso)
        }
    }
}

/// Whether the body can make the hop from `from` to `to` at all, whatever pose it is in:
/// the reach, and a clear pose at the end of the move (for two-arm and four-limb bodies, a
/// clear torso with both hands on their holds). A hop that fails here fails in any climb;
/// one that passes may still need its swing planned around the rock.
pub(crate) fn hop_feasible(
    spec: &BodySpec,
    obstacles: &[Obstacle],
    solver: Solver,
    rng: &mut Pcg64,
    from: Vec2,
    to: Vec2,
) -> Result<(), HopRefusal> {
    let hop = from.distance(to);
    match spec {
        BodySpec::Cartwheel { links } => {
            let chain = Chain::straight(from, links).map_err(|_| HopRefusal::NoClearPose)?;
            reach_check(&chain, hop)?;
            let scene = Scene::around(obstacles, from, chain.reach() + 1.0);
            let mut checker = Checker::new(&scene, &chain);
            motion::goal_poses(&chain, to, solver, &mut checker, rng)?;
            Ok(())
        }
        BodySpec::Worm { links } => {
            let chain = Chain::straight(from, links).map_err(|_| HopRefusal::NoClearPose)?;
            let reach = chain.reach();
            if hop > reach * (1.0 + 1e-4) {
                return Err(HopRefusal::OutOfReach { hop, reach });
            }
            let scene = Scene::around(obstacles, from, 2.0 * reach + 1.0);
            let reversed_links: Vec<f32> = links.iter().rev().copied().collect();
            let mut last = HopRefusal::NoClearPose;
            for spot in bunch_spots(&chain, from, to) {
                let d = spot.distance(to);
                if d > reach * 0.999
                    || d + 1e-3 < chain.inner_reach()
                    || spot.distance(from) + 1e-3 < chain.inner_reach()
                    || scene.point_distance(spot) <= 2.0 * POSE_CLEARANCE
                {
                    continue;
                }
                let mut checker = Checker::new(&scene, &chain);
                if let Err(e) = motion::goal_poses(&chain, spot, solver, &mut checker, rng) {
                    last = e.into();
                    continue;
                }
                let tail =
                    Chain::straight(spot, &reversed_links).map_err(|_| HopRefusal::NoClearPose)?;
                let mut checker = Checker::new(&scene, &tail);
                match motion::goal_poses(&tail, to, solver, &mut checker, rng) {
                    Ok(_) => return Ok(()),
                    Err(e) => last = e.into(),
                }
            }
            Err(last)
        }
        BodySpec::TwoArm {
            arm, neck_offset, ..
        }
        | BodySpec::FourLimb {
            arm, neck_offset, ..
        } => {
            let reach: f32 = arm.iter().sum();
            if hop > 2.0 * COMFORT * reach {
                return Err(HopRefusal::OutOfReach {
                    hop,
                    reach: 2.0 * COMFORT * reach,
                });
            }
            let torso_len = spec.torso_length();
            let scene = Scene::around(
                obstacles,
                (from + to) * 0.5,
                hop * 0.5 + reach + torso_len + HEAD + 1.0,
            );
            let shoulder = |neck: Vec2, side: f32| {
                let mut angles = vec![0.0; arm.len()];
                angles[0] = std::f32::consts::FRAC_PI_2 - 0.3 * side;
                Chain::new(neck, arm, &angles).ok()
            };
            let inner = shoulder(from, 1.0).map_or(0.0, |c| c.inner_reach());
            let now = Torso {
                neck: from - Vec2::Y * neck_offset.min(COMFORT * reach),
                tilt: 0.0,
            };
            let mut points = Vec::new();
            for torso in torso_candidates(&TorsoQuery {
                a: from,
                b: to,
                reach,
                inner,
                hang: neck_offset.min(COMFORT * reach),
                now,
                hips: torso_len > 0.0,
                sway: Vec2::ZERO,
                dense: !scene.is_empty(),
                sides: None,
                heading: Vec2::ZERO,
            }) {
                if scene.is_empty() {
                    return Ok(());
                }
                if torso_segments(torso, torso_len)
                    .iter()
                    .any(|&(p, q)| scene.segment_distance(p, q) <= POSE_CLEARANCE)
                {
                    continue;
                }
                let clear_to = |hold: Vec2, side: f32, points: &mut Vec<Vec2>| {
                    shoulder(torso.neck, side)
                        .and_then(|c| hold_pose(&c, hold, solver).map(|p| (c, p)))
                        .is_some_and(|(c, pose)| {
                            motion::joints(torso.neck, c.lengths(), &pose, points);
                            scene.polyline_distance(points) > POSE_CLEARANCE
                        })
                };
                let fits = [-1.0, 1.0]
                    .into_iter()
                    .any(|s| clear_to(from, s, &mut points))
                    && [-1.0, 1.0]
                        .into_iter()
                        .any(|s| clear_to(to, s, &mut points));
                if fits {
                    return Ok(());
                }
            }
            Err(HopRefusal::NoClearTorso)
        }
    }
}
