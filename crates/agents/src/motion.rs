//! Local planning for one limb: a joint-space path, clear of every obstacle, from the
//! limb's pose to one whose free end reaches a target.
//!
//! Collision checks are certified, not sampled: a pose's distance `d` to the obstacles
//! bounds how far any point of the chain may move before it could touch one, and a joint
//! change `Δθ` moves no point further than `Σ |Δθᵢ| · rᵢ`, where `rᵢ` is the length of the
//! chain from joint `i` on. A path is walked in steps of that size ("conservative
//! advancement"), so every pose between two checked ones keeps at least
//! [`SWEEP_CLEARANCE`] from every obstacle, not only the poses that were looked at.
//!
//! The alternatives, in the order tried:
//! 1. goal poses from several solves: both elbows for the closed form; the current pose,
//!    its mirror image and seeded random starts for the iterative solvers (a two-link
//!    limb stops once a bent pose has reached for each way it bends: no start finds more);
//! 2. for each goal (nearest first), the straight path in joint space;
//! 3. the first joint turning the other way round;
//! 4. via-points: the free end first to a point off to either side, then to the target;
//! 5. a seeded RRT-Connect search in joint space between the pose and every goal.

use glam::Vec2;
use ik::{Chain, Elbow, SolveParams, Solver, wrap_angle};
use planner::Obstacle;
use rand::RngExt;
use rand_pcg::Pcg64;

/// Least distance a planned pose keeps from every obstacle.
pub(crate) const POSE_CLEARANCE: f32 = 0.1;
/// Least distance every pose between two planned ones keeps (see the module docs).
pub(crate) const SWEEP_CLEARANCE: f32 = 0.04;
/// How finely a path is looked at for crossing the rest of the body: the farthest a point
/// of the limb moves between two looks.
const BODY_STEP: f32 = 0.5;

/// How long a move takes, at full speed, to speed up from rest and again to slow down to
/// rest: every limb swing and torso shift eases in and out over this much time.
pub const EASE_SECONDS: f32 = 0.15;

/// The timing of one move of `length` (radians of the fastest joint for a swing, units for
/// a shift): a clock that runs at the move's speed, from 0 to [`span`](Self::span), and
/// the progress [`at`](Self::at) each reading.
///
/// The progress never runs faster than the clock, so no joint exceeds the move's speed,
/// and its speed and acceleration start and end at zero. A move longer than the `ramp`
/// (the distance the clock runs in [`EASE_SECONDS`] at full speed) speeds up over `ramp`,
/// with a smoothstep velocity, cruises at full speed and slows down the same way, taking
/// `ramp` longer than at constant speed; a shorter one follows the minimum-jerk profile
/// `10x³ - 15x⁴ + 6x⁵`, whose top speed (1.875 times its mean) is the move's speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ease {
    length: f32,
    /// 0 for the minimum-jerk profile of a short move.
    ramp: f32,
    span: f32,
}

/// The minimum-jerk profile's top speed over its mean.
const MIN_JERK_PEAK: f32 = 1.875;

impl Ease {
    /// The timing of a move of `length` whose speed-up takes `ramp` of the clock.
    pub(crate) fn new(length: f32, ramp: f32) -> Self {
        let length = length.max(0.0);
        if ramp > 0.0 && length >= ramp {
            Self {
                length,
                ramp,
                span: length + ramp,
            }
        } else {
            Self {
                length,
                ramp: 0.0,
                span: MIN_JERK_PEAK * length,
            }
        }
    }

    /// How far the clock runs from the start of the move to its end.
    pub(crate) fn span(&self) -> f32 {
        self.span
    }

    /// The progress, from 0 to the move's length, at clock reading `u`.
    pub(crate) fn at(&self, u: f32) -> f32 {
        if u >= self.span {
            return self.length;
        }
        if u <= 0.0 {
            return 0.0;
        }
        let r = self.ramp;
        if r == 0.0 {
            // Minimum jerk, worked from the nearer end: s(1 - x) = 1 - s(x), and near 0 the
            // polynomial loses no digits.
            let s = |x: f32| x * x * x * (10.0 + x * (6.0 * x - 15.0));
            let x = u / self.span;
            return if x <= 0.5 {
                self.length * s(x)
            } else {
                self.length * (1.0 - s(1.0 - x))
            };
        }
        // The integral of the smoothstep 3x² - 2x³: x³ - x⁴/2 (1/2 at x = 1).
        let ramp_in = |x: f32| r * x * x * x * (1.0 - 0.5 * x);
        if u < r {
            ramp_in(u / r)
        } else if u <= self.span - r {
            0.5 * r + (u - r)
        } else {
            self.length - ramp_in((self.span - u) / r)
        }
    }

    /// [`at`](Self::at) as a fraction of the length (1 for a move of no length).
    pub(crate) fn fraction(&self, u: f32) -> f32 {
        if self.length > 0.0 {
            self.at(u) / self.length
        } else {
            1.0
        }
    }
}

/// The obstacles near one climber, copied once per plan so that its many checks look at a
/// handful of shapes, not the whole wall.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scene {
    obstacles: Vec<Obstacle>,
}

impl Scene {
    /// The obstacles of `all` whose inflated box comes within `radius` of `center`.
    pub(crate) fn around(all: &[Obstacle], center: Vec2, radius: f32) -> Self {
        let obstacles = all
            .iter()
            .filter(|o| {
                let (lo, hi) = o.bounds();
                let nearest = center.clamp(lo, hi);
                nearest.distance(center) <= radius
            })
            .copied()
            .collect();
        Self { obstacles }
    }

    /// Whether there is nothing to hit.
    pub(crate) fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// Distance from the segment `a`-`b` to the nearest bare shape (infinite when empty).
    pub(crate) fn segment_distance(&self, a: Vec2, b: Vec2) -> f32 {
        self.obstacles
            .iter()
            .map(|o| o.distance_to_segment(a, b))
            .fold(f32::INFINITY, f32::min)
    }

    /// Distance from a polyline to the nearest bare shape.
    pub(crate) fn polyline_distance(&self, points: &[Vec2]) -> f32 {
        if self.obstacles.is_empty() {
            return f32::INFINITY;
        }
        points
            .windows(2)
            .map(|w| self.segment_distance(w[0], w[1]))
            .fold(f32::INFINITY, f32::min)
    }

    /// Distance from a point to the nearest bare shape.
    pub(crate) fn point_distance(&self, p: Vec2) -> f32 {
        self.obstacles
            .iter()
            .map(|o| o.distance_to_point(p))
            .fold(f32::INFINITY, f32::min)
    }
}

/// Joint positions of a chain at `angles`, base first, into `out`.
pub(crate) fn joints(base: Vec2, lengths: &[f32], angles: &[f32], out: &mut Vec<Vec2>) {
    out.clear();
    out.push(base);
    let mut p = base;
    let mut phi = 0.0_f32;
    for (&l, &a) in lengths.iter().zip(angles) {
        phi += a;
        p += l * Vec2::from_angle(phi);
        out.push(p);
    }
}

/// The signed change of one joint from `a` to `b`: the shorter way for a free joint, inside
/// the interval for a limited one (as [`Chain::step_towards`] moves it).
#[inline]
pub(crate) fn joint_delta(limit: Option<ik::JointLimit>, a: f32, b: f32) -> f32 {
    match limit {
        Some(l) => l.clamp(b) - l.clamp(a),
        None => wrap_angle(b - a),
    }
}

/// For each joint, the length of the chain from it to the free end: the most a point can
/// move per radian of that joint.
pub(crate) fn lever_arms(lengths: &[f32]) -> Vec<f32> {
    let mut arms = vec![0.0; lengths.len()];
    let mut sum = 0.0;
    for i in (0..lengths.len()).rev() {
        sum += lengths[i];
        arms[i] = sum;
    }
    arms
}

/// The farthest any point of the chain moves going from pose `a` to pose `b` (a bound).
pub(crate) fn sweep_length(chain: &Chain, levers: &[f32], a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .zip(chain.limits())
        .zip(levers)
        .map(|(((&x, &y), &l), &r)| joint_delta(l, x, y).abs() * r)
        .sum()
}

/// The largest single joint change from `a` to `b`: what [`Chain::step_towards`] spends its
/// speed on.
pub(crate) fn joint_span(chain: &Chain, a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .zip(chain.limits())
        .map(|((&x, &y), &l)| joint_delta(l, x, y).abs())
        .fold(0.0, f32::max)
}

/// A chain's pose checked against a scene.
pub(crate) struct Checker<'a> {
    pub(crate) scene: &'a Scene,
    chain: &'a Chain,
    levers: Vec<f32>,
    points: Vec<Vec2>,
    /// The joint ranges goal poses should lie in where they can (the chain's own limits
    /// unless told otherwise: see [`Checker::preferring`]).
    prefer: Vec<Option<ik::JointLimit>>,
    /// The rest of the body (the other limbs' links and the torso), which no pose or path
    /// may cross (see [`Checker::avoiding`]); empty: anything goes.
    others: Vec<(Vec2, Vec2)>,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(scene: &'a Scene, chain: &'a Chain) -> Self {
        Self {
            scene,
            chain,
            levers: lever_arms(chain.lengths()),
            points: Vec::with_capacity(chain.len() + 1),
            prefer: chain.limits().to_vec(),
            others: Vec::new(),
        }
    }

    /// The checker, with poses and paths that cross any of `others` (the rest of the
    /// body's links) refused as if they touched the rock.
    pub(crate) fn avoiding(mut self, others: Vec<(Vec2, Vec2)>) -> Self {
        self.others = others;
        self
    }

    /// Whether the chain at `angles` crosses the rest of the body.
    fn crosses_body(&mut self, angles: &[f32]) -> bool {
        if self.others.is_empty() {
            return false;
        }
        joints(
            self.chain.base(),
            self.chain.lengths(),
            angles,
            &mut self.points,
        );
        let others = &self.others;
        self.points.windows(2).any(|w| {
            others
                .iter()
                .any(|&(p, q)| crate::pose::cross(w[0], w[1], p, q))
        })
    }

    /// Whether the straight joint-space path from `a` to `b` stays clear of the rest of
    /// the body, looked at every [`BODY_STEP`] of the farthest point's travel.
    fn body_path_clear(&mut self, a: &[f32], b: &[f32]) -> bool {
        if self.others.is_empty() {
            return true;
        }
        let total = sweep_length(self.chain, &self.levers, a, b);
        let steps = ((total / BODY_STEP).ceil() as usize).clamp(1, 400);
        let mut pose = a.to_vec();
        for k in 1..=steps {
            interpolate_into(self.chain, a, b, k as f32 / steps as f32, &mut pose);
            if self.crosses_body(&pose) {
                return false;
            }
        }
        true
    }

    /// The checker, with goal poses inside `ranges` (a limb's anatomy) put first, for a
    /// chain that moves beyond them for a while.
    pub(crate) fn preferring(mut self, ranges: &[Option<ik::JointLimit>]) -> Self {
        if ranges.len() == self.prefer.len() {
            self.prefer = ranges.to_vec();
        }
        self
    }

    /// How far `angles` lie outside the preferred ranges, in radians summed over joints.
    fn outside(&self, angles: &[f32]) -> f32 {
        angles
            .iter()
            .zip(&self.prefer)
            .map(|(&a, l)| l.map_or(0.0, |l| wrap_angle(l.clamp(a) - a).abs()))
            .sum()
    }

    /// The pose's distance to the nearest obstacle.
    pub(crate) fn distance(&mut self, angles: &[f32]) -> f32 {
        if self.scene.is_empty() {
            return f32::INFINITY;
        }
        joints(
            self.chain.base(),
            self.chain.lengths(),
            angles,
            &mut self.points,
        );
        self.scene.polyline_distance(&self.points)
    }

    /// Whether the pose keeps [`POSE_CLEARANCE`] (and crosses no other limb, where told).
    pub(crate) fn pose_clear(&mut self, angles: &[f32]) -> bool {
        self.distance(angles) > POSE_CLEARANCE && !self.crosses_body(angles)
    }

    /// Whether every pose on the straight joint-space path from `a` to `b` keeps
    /// [`SWEEP_CLEARANCE`], and `b` keeps [`POSE_CLEARANCE`] (see the module docs).
    pub(crate) fn path_clear(&mut self, a: &[f32], b: &[f32]) -> bool {
        if !self.body_path_clear(a, b) {
            return false;
        }
        if self.scene.is_empty() {
            return true;
        }
        let total = sweep_length(self.chain, &self.levers, a, b);
        let mut pose = a.to_vec();
        let mut t = 0.0_f32;
        loop {
            let d = self.distance(&pose);
            if d <= SWEEP_CLEARANCE || (t >= 1.0 && d <= POSE_CLEARANCE) {
                return false;
            }
            if t >= 1.0 {
                return true;
            }
            // Every pose within `d - SWEEP_CLEARANCE` of this one is clear.
            let step = ((d - SWEEP_CLEARANCE) / total.max(1e-6)).max(1e-4);
            t = (t + step).min(1.0);
            interpolate_into(self.chain, a, b, t, &mut pose);
        }
    }

    /// Whether a whole waypoint path is clear.
    pub(crate) fn waypoints_clear(&mut self, from: &[f32], path: &[Vec<f32>]) -> bool {
        let mut at = from;
        for p in path {
            if !self.path_clear(at, p) {
                return false;
            }
            at = p;
        }
        true
    }
}

/// The pose a fraction `t` of the way from `a` to `b`, as [`Chain::interpolate`].
pub(crate) fn interpolate_into(chain: &Chain, a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
    for (((o, &x), &y), &l) in out.iter_mut().zip(a).zip(b).zip(chain.limits()) {
        let d = joint_delta(l, x, y);
        *o = match l {
            Some(limit) => limit.clamp(limit.clamp(x) + d * t),
            None => wrap_angle(x + d * t),
        };
    }
}

/// Why a limb move could not be planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SwingRefusal {
    /// The target is farther than the limb reaches, or nearer than it can fold.
    OutOfReach,
    /// Every pose that reaches the target touches an obstacle.
    NoClearPose,
    /// The limb reaches the target but no clear way there was found.
    NoClearPath,
}

/// A planned limb move: joint-space waypoints after the start pose, the goal last.
pub(crate) type Waypoints = Vec<Vec<f32>>;

/// Solve parameters for planning (the solvers' defaults).
fn plan_params() -> SolveParams {
    SolveParams::default()
}

/// How far apart (the joints' largest turn, radians) two poses must be to count as two.
const DISTINCT_POSE: f32 = 0.02;

/// Below this bend (radians) a two-link limb is nearly straight: its two bends reach nearly
/// the same points, and a solve's tolerance leaves poses more than [`DISTINCT_POSE`] apart.
const NEARLY_STRAIGHT: f32 = 0.1;

/// Distinct clear poses of `chain` (at its base) whose free end reaches `target`, nearest
/// the current pose first.
pub(crate) fn goal_poses(
    chain: &Chain,
    target: Vec2,
    solver: Solver,
    checker: &mut Checker<'_>,
    rng: &mut Pcg64,
) -> Result<Vec<Vec<f32>>, SwingRefusal> {
    let distance = chain.base().distance(target);
    if distance > chain.reach() * (1.0 + 1e-4)
        || distance + 1e-4 * chain.reach() < chain.inner_reach()
    {
        return Err(SwingRefusal::OutOfReach);
    }
    let params = plan_params();
    let mut found: Vec<Vec<f32>> = Vec::new();
    let mut reached_any = false;
    let consider = |trial: &Chain, found: &mut Vec<Vec<f32>>, checker: &mut Checker<'_>| {
        let angles = trial.angles();
        if found
            .iter()
            .any(|f| joint_span(chain, f, angles) < DISTINCT_POSE)
        {
            return;
        }
        if checker.pose_clear(angles) {
            found.push(angles.to_vec());
        }
    };
    if solver == Solver::ClosedForm {
        // Both elbows: the current bend first.
        let current = if chain.angles().get(1).copied().unwrap_or(0.0) < 0.0 {
            Elbow::Negative
        } else {
            Elbow::Positive
        };
        for elbow in [current, current.flipped()] {
            let mut trial = chain.clone();
            let p = SolveParams { elbow, ..params };
            if solver
                .solve(&mut trial, target, &p)
                .is_ok_and(|r| r.reached)
            {
                reached_any = true;
                consider(&trial, &mut found, checker);
            }
        }
    } else {
        let phi = (target - chain.base()).to_angle();
        let mirrored: Vec<f32> = chain
            .angles()
            .iter()
            .enumerate()
            .map(|(i, &a)| if i == 0 { 2.0 * phi - a } else { -a })
            .collect();
        let mut starts = vec![chain.angles().to_vec(), mirrored];
        for _ in 0..3 {
            starts.push(
                (0..chain.len())
                    .map(|_| rng.random_range(-std::f32::consts::PI..std::f32::consts::PI))
                    .collect(),
            );
        }
        // A two-link limb reaches a point in one pose per bend (two, or one where its elbow
        // or knee bends one way only), so once a bent pose has reached for each, no further
        // start finds another. Nearly straight, the two bends meet and poses a little apart
        // reach the same point: those do not count.
        let bends = match chain.limits() {
            [_, Some(knee)] if knee.min >= 0.0 || knee.max <= 0.0 => 1,
            _ => 2,
        };
        let mut bent: Vec<Vec<f32>> = Vec::new();
        for start in starts {
            if checker.scene.is_empty() && !found.is_empty() {
                // Nothing to avoid: the solution nearest the current pose is enough.
                break;
            }
            if chain.len() == 2 && bent.len() >= bends {
                break;
            }
            let mut trial = chain.clone();
            if trial.set_angles(&start).is_err() {
                continue;
            }
            if solver
                .solve(&mut trial, target, &params)
                .is_ok_and(|r| r.reached)
            {
                reached_any = true;
                let angles = trial.angles();
                if chain.len() == 2
                    && angles[1].abs() >= NEARLY_STRAIGHT
                    && bent
                        .iter()
                        .all(|r| joint_span(chain, r, angles) >= DISTINCT_POSE)
                {
                    bent.push(angles.to_vec());
                }
                consider(&trial, &mut found, checker);
            }
        }
    }
    if found.is_empty() {
        return Err(if reached_any {
            SwingRefusal::NoClearPose
        } else {
            SwingRefusal::OutOfReach
        });
    }
    let levers = lever_arms(chain.lengths());
    // Inside the preferred ranges first (any pose is, for a chain inside its limits), then
    // the nearest.
    let key = |p: &Vec<f32>| {
        (
            checker.outside(p) > 1e-3,
            sweep_length(chain, &levers, chain.angles(), p),
        )
    };
    found.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    Ok(found)
}

/// A clear joint-space path for `chain` from its pose to one whose free end reaches
/// `target` (see the module docs for the alternatives tried).
pub(crate) fn plan_swing(
    chain: &Chain,
    target: Vec2,
    solver: Solver,
    checker: &mut Checker<'_>,
    rng: &mut Pcg64,
) -> Result<Waypoints, SwingRefusal> {
    let start = chain.angles().to_vec();
    let goals = goal_poses(chain, target, solver, checker, rng)?;
    if !checker.pose_clear(&start) && checker.distance(&start) <= SWEEP_CLEARANCE {
        // Already touching: no certified way out.
        return Err(SwingRefusal::NoClearPath);
    }
    for goal in goals.iter().take(4) {
        if checker.path_clear(&start, goal) {
            return Ok(vec![goal.clone()]);
        }
        if let Some(path) = other_way_round(chain, &start, goal)
            && checker.waypoints_clear(&start, &path)
        {
            return Ok(path);
        }
    }
    if let Some(path) = via_points(chain, target, solver, &goals, checker) {
        return Ok(path);
    }
    rrt_connect(chain, &start, &goals, checker, rng).ok_or(SwingRefusal::NoClearPath)
}

/// A clear joint-space path for `chain` from its pose to the pose `goal` (a hand taking
/// its hold again with the other bend, say): straight, the other way round, or found by
/// RRT-Connect.
pub(crate) fn plan_swing_to(
    chain: &Chain,
    goal: &[f32],
    checker: &mut Checker<'_>,
    rng: &mut Pcg64,
) -> Result<Waypoints, SwingRefusal> {
    let start = chain.angles().to_vec();
    if checker.path_clear(&start, goal) {
        return Ok(vec![goal.to_vec()]);
    }
    if let Some(path) = other_way_round(chain, &start, goal)
        && checker.waypoints_clear(&start, &path)
    {
        return Ok(path);
    }
    rrt_connect(chain, &start, &[goal.to_vec()], checker, rng).ok_or(SwingRefusal::NoClearPath)
}

/// The path to `goal` with the first joint turning the long way round, cut into pieces
/// short enough that each is taken the intended way; `None` for a limited first joint.
fn other_way_round(chain: &Chain, start: &[f32], goal: &[f32]) -> Option<Waypoints> {
    if chain.limits().first().copied().flatten().is_some() {
        return None;
    }
    let short = wrap_angle(goal[0] - start[0]);
    if short.abs() < 1e-3 {
        return None;
    }
    let long = short - short.signum() * std::f32::consts::TAU;
    let pieces = 3;
    let mut path = Vec::with_capacity(pieces);
    for k in 1..=pieces {
        let t = k as f32 / pieces as f32;
        let mut pose: Vec<f32> = start
            .iter()
            .zip(goal)
            .zip(chain.limits())
            .map(|((&a, &b), &l)| match l {
                Some(limit) => limit.clamp(limit.clamp(a) + (limit.clamp(b) - limit.clamp(a)) * t),
                None => wrap_angle(a + wrap_angle(b - a) * t),
            })
            .collect();
        pose[0] = wrap_angle(start[0] + long * t);
        path.push(pose);
    }
    Some(path)
}

/// The free end first to a via-point off to one side of the straight way (at half the
/// reach, turned 60 or 120 degrees either way), then on to the target.
fn via_points(
    chain: &Chain,
    target: Vec2,
    solver: Solver,
    goals: &[Vec<f32>],
    checker: &mut Checker<'_>,
) -> Option<Waypoints> {
    let base = chain.base();
    let dir = (target - base).normalize_or(Vec2::Y);
    let start = chain.angles().to_vec();
    let params = plan_params();
    for turn in [60.0_f32, -60.0, 120.0, -120.0] {
        let v = base + Vec2::from_angle(turn.to_radians()).rotate(dir) * (0.5 * chain.reach());
        let mut via = chain.clone();
        let reached = if solver == Solver::ClosedForm {
            solver.solve(&mut via, v, &params).is_ok_and(|r| r.reached)
        } else {
            Solver::Fabrik
                .solve(&mut via, v, &params)
                .is_ok_and(|r| r.reached)
        };
        if !reached {
            continue;
        }
        let via = via.angles().to_vec();
        if !checker.path_clear(&start, &via) {
            continue;
        }
        for goal in goals.iter().take(4) {
            if checker.path_clear(&via, goal) {
                return Some(vec![via, goal.clone()]);
            }
        }
    }
    None
}

/// Tries of the RRT-Connect search before it gives up.
const RRT_ITERATIONS: usize = 400;

/// RRT-Connect (Kuffner and LaValle, 2000) in joint space: one tree from the start, one from
/// every goal, each extending towards seeded random poses and then trying to reach the
/// other. The path found is shortened by skipping waypoints where a straight path is clear.
fn rrt_connect(
    chain: &Chain,
    start: &[f32],
    goals: &[Vec<f32>],
    checker: &mut Checker<'_>,
    rng: &mut Pcg64,
) -> Option<Waypoints> {
    #[derive(Clone)]
    struct Node {
        pose: Vec<f32>,
        parent: Option<usize>,
    }
    let levers = lever_arms(chain.lengths());
    // A step moves no point more than a fifth of the reach.
    let step = 0.2 * chain.reach();
    let mut trees: [Vec<Node>; 2] = [
        vec![Node {
            pose: start.to_vec(),
            parent: None,
        }],
        goals
            .iter()
            .map(|g| Node {
                pose: g.clone(),
                parent: None,
            })
            .collect(),
    ];
    let nearest = |tree: &[Node], q: &[f32]| -> usize {
        let mut best = (f32::INFINITY, 0);
        for (i, n) in tree.iter().enumerate() {
            let d = sweep_length(chain, &levers, &n.pose, q);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    };
    let towards = |from: &[f32], to: &[f32]| -> Vec<f32> {
        let d = sweep_length(chain, &levers, from, to);
        if d <= step {
            return to.to_vec();
        }
        let mut out = from.to_vec();
        interpolate_into(chain, from, to, step / d, &mut out);
        out
    };
    let random_pose = |rng: &mut Pcg64| -> Vec<f32> {
        chain
            .limits()
            .iter()
            .map(|l| match l {
                Some(limit) => rng.random_range(limit.min..=limit.max),
                None => rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
            })
            .collect()
    };
    let mut a = 0;
    for _ in 0..RRT_ITERATIONS {
        let q = random_pose(rng);
        // Extend tree `a` one step towards q.
        let near = nearest(&trees[a], &q);
        let new = towards(&trees[a][near].pose, &q);
        if !checker.path_clear(&trees[a][near].pose.clone(), &new) {
            a = 1 - a;
            continue;
        }
        trees[a].push(Node {
            pose: new.clone(),
            parent: Some(near),
        });
        let new_a = trees[a].len() - 1;
        // Connect tree `b` towards it as far as it goes.
        let b = 1 - a;
        let mut at = nearest(&trees[b], &new);
        loop {
            let from = trees[b][at].pose.clone();
            let next = towards(&from, &new);
            if !checker.path_clear(&from, &next) {
                break;
            }
            trees[b].push(Node {
                pose: next.clone(),
                parent: Some(at),
            });
            at = trees[b].len() - 1;
            if sweep_length(chain, &levers, &next, &new) <= 1e-5 {
                // Joined: walk both trees back to their roots.
                let walk = |tree: &[Node], mut i: usize| {
                    let mut out = vec![tree[i].pose.clone()];
                    while let Some(p) = tree[i].parent {
                        out.push(tree[p].pose.clone());
                        i = p;
                    }
                    out
                };
                let (from_start, to_goal) = if a == 0 {
                    (walk(&trees[0], new_a), walk(&trees[1], at))
                } else {
                    (walk(&trees[0], at), walk(&trees[1], new_a))
                };
                let mut path: Vec<Vec<f32>> = from_start.into_iter().rev().collect();
                path.extend(to_goal.into_iter().skip(1));
                return Some(shortcut(checker, &path));
            }
        }
        a = 1 - a;
    }
    None
}

/// Drops waypoints that a clear straight path can skip, greedily from the start.
/// `path` begins with the start pose; the result leaves it out.
fn shortcut(checker: &mut Checker<'_>, path: &[Vec<f32>]) -> Waypoints {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !checker.path_clear(&path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_eased_move_starts_and_ends_at_rest_and_never_outruns_its_clock() {
        for (length, ramp) in [(10.0, 1.0), (1.0, 1.0), (0.4, 1.0), (3.0, 0.0), (0.0, 1.0)] {
            let ease = Ease::new(length, ramp);
            let n = 4000;
            let du = ease.span() / n as f32;
            let mut last = 0.0_f32;
            let mut speeds = Vec::new();
            for k in 1..=n {
                let p = ease.at(k as f32 * du);
                assert!(
                    p >= last - 1e-6,
                    "{length}/{ramp}: progress goes back at {k}"
                );
                speeds.push((p - last) / du.max(f32::MIN_POSITIVE));
                last = p;
            }
            assert!(
                (last - length).abs() < 1e-5,
                "{length}/{ramp} ends at {last}"
            );
            if length > 0.0 {
                let top = speeds.iter().fold(0.0_f32, |a, &b| a.max(b));
                assert!(top <= 1.0 + 1e-2, "{length}/{ramp}: top speed {top}");
                assert!(top >= 0.98, "{length}/{ramp}: reaches full speed ({top})");
                assert!(
                    speeds[0] < 0.02 && speeds[n - 1] < 0.02,
                    "{length}/{ramp}: {speeds:?}"
                );
                // The speed changes smoothly: no step between two readings.
                let steps = speeds.windows(2).map(|w| (w[1] - w[0]).abs());
                assert!(steps.fold(0.0, f32::max) < 0.01, "{length}/{ramp}");
            }
        }
        // A long move takes one ramp longer than at constant speed; a short one 1.875 times.
        assert!((Ease::new(10.0, 1.0).span() - 11.0).abs() < 1e-6);
        assert!((Ease::new(0.4, 1.0).span() - 0.75).abs() < 1e-6);
    }
    use rand::SeedableRng;

    fn walk(chain: &Chain, path: &[Vec<f32>], scene: &Scene) -> f32 {
        // The least distance to the obstacles along the path, sampled finely.
        let mut probe = chain.clone();
        let mut at = chain.angles().to_vec();
        let mut least = f32::INFINITY;
        let mut pts = Vec::new();
        for p in path {
            for k in 0..=200 {
                let mut pose = at.clone();
                interpolate_into(chain, &at, p, k as f32 / 200.0, &mut pose);
                probe.set_angles(&pose).unwrap();
                joints(probe.base(), probe.lengths(), probe.angles(), &mut pts);
                least = least.min(scene.polyline_distance(&pts));
            }
            at.clone_from(p);
        }
        least
    }

    fn end_of(chain: &Chain, path: &[Vec<f32>]) -> Vec2 {
        let mut c = chain.clone();
        c.set_angles(path.last().unwrap()).unwrap();
        c.end_effector()
    }

    #[test]
    fn the_closed_form_takes_the_other_elbow_when_one_is_blocked() {
        // A two-link arm from the origin to (10, 0): elbows at about (5, ±5). A disc over
        // the upper elbow leaves the lower one.
        let chain = Chain::new(Vec2::ZERO, &[7.0, 7.0], &[0.5, -1.0]).unwrap();
        let scene = Scene {
            obstacles: vec![Obstacle::circle(Vec2::new(5.0, 5.0), 1.0, 0.0).unwrap()],
        };
        let mut rng = Pcg64::seed_from_u64(1);
        let mut checker = Checker::new(&scene, &chain);
        let goals = goal_poses(
            &chain,
            Vec2::new(10.0, 0.0),
            Solver::ClosedForm,
            &mut checker,
            &mut rng,
        )
        .unwrap();
        assert_eq!(goals.len(), 1);
        assert!(goals[0][1] > 0.0, "the elbow below: {:?}", goals[0]);
        // With the disc below instead, the current (negative) bend is kept.
        let scene = Scene {
            obstacles: vec![Obstacle::circle(Vec2::new(5.0, -5.0), 1.0, 0.0).unwrap()],
        };
        let mut checker = Checker::new(&scene, &chain);
        let goals = goal_poses(
            &chain,
            Vec2::new(10.0, 0.0),
            Solver::ClosedForm,
            &mut checker,
            &mut rng,
        )
        .unwrap();
        assert!(goals[0][1] < 0.0);
    }

    #[test]
    fn a_blocked_swing_turns_the_other_way_round() {
        // One link from the origin pointing right, to point left; a wall straight up blocks
        // the short way (through +Y) and the long way (through -Y) is open.
        let chain = Chain::new(Vec2::ZERO, &[5.0], &[0.1]).unwrap();
        let scene = Scene {
            obstacles: vec![
                Obstacle::segment(Vec2::new(0.0, 2.0), Vec2::new(0.0, 8.0), 0.0).unwrap(),
            ],
        };
        let mut rng = Pcg64::seed_from_u64(2);
        let mut checker = Checker::new(&scene, &chain);
        let target = Vec2::new(-5.0, 0.0);
        assert!(!checker.path_clear(chain.angles(), &[std::f32::consts::PI]));
        let path = plan_swing(
            &chain,
            target,
            Solver::JacobianTranspose,
            &mut checker,
            &mut rng,
        )
        .unwrap();
        assert!(end_of(&chain, &path).distance(target) < 1e-2);
        assert!(walk(&chain, &path, &scene) > 0.0);
        // It went through the bottom: some waypoint points down.
        assert!(path.iter().any(|p| p[0] < -0.5), "{path:?}");
    }

    #[test]
    fn a_swing_walled_in_both_ways_folds_around_the_obstacles() {
        // Three links reaching 9 from the origin, lying to the right; the target to the
        // left. Two walls above and below, 4 units out, block any straight sweep of the
        // stretched chain, so it must fold to pass between them.
        let chain = Chain::new(Vec2::ZERO, &[3.0, 3.0, 3.0], &[0.0, 0.0, 0.0]).unwrap();
        let scene = Scene {
            obstacles: vec![
                Obstacle::segment(Vec2::new(-6.0, 4.0), Vec2::new(6.0, 4.0), 0.0).unwrap(),
                Obstacle::segment(Vec2::new(-6.0, -4.0), Vec2::new(6.0, -4.0), 0.0).unwrap(),
            ],
        };
        let mut rng = Pcg64::seed_from_u64(3);
        let mut checker = Checker::new(&scene, &chain);
        let target = Vec2::new(-8.0, 0.0);
        let straight = Chain::new(
            Vec2::ZERO,
            &[3.0, 3.0, 3.0],
            &[std::f32::consts::PI - 0.2, 0.1, 0.1],
        )
        .unwrap();
        assert!(!checker.path_clear(chain.angles(), straight.angles()));
        let path = plan_swing(&chain, target, Solver::Fabrik, &mut checker, &mut rng).unwrap();
        assert!(end_of(&chain, &path).distance(target) < 1e-2);
        assert!(walk(&chain, &path, &scene) > 0.0, "{path:?}");
    }

    #[test]
    fn certified_paths_keep_their_clearance_between_checks() {
        let mut rng = Pcg64::seed_from_u64(4);
        let mut tried = 0;
        for _ in 0..200 {
            let lengths: Vec<f32> = (0..rng.random_range(1..4))
                .map(|_| rng.random_range(1.0..5.0))
                .collect();
            let angles: Vec<f32> = lengths
                .iter()
                .map(|_| rng.random_range(-3.0..3.0))
                .collect();
            let chain = Chain::new(Vec2::ZERO, &lengths, &angles).unwrap();
            let c = Vec2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0));
            let scene = Scene {
                obstacles: vec![Obstacle::circle(c, rng.random_range(0.3..2.0), 0.0).unwrap()],
            };
            let goal: Vec<f32> = lengths
                .iter()
                .map(|_| rng.random_range(-3.0..3.0))
                .collect();
            let mut checker = Checker::new(&scene, &chain);
            if checker.path_clear(&angles, &goal) {
                tried += 1;
                assert!(walk(&chain, &[goal], &scene) >= SWEEP_CLEARANCE * 0.999);
            }
        }
        assert!(tried > 50);
    }

    #[test]
    fn unreachable_targets_are_refused_as_such() {
        let chain = Chain::new(Vec2::ZERO, &[2.0, 2.0], &[0.3, 0.3]).unwrap();
        let scene = Scene::default();
        let mut rng = Pcg64::seed_from_u64(5);
        let mut checker = Checker::new(&scene, &chain);
        for solver in Solver::ALL {
            assert_eq!(
                plan_swing(&chain, Vec2::new(10.0, 0.0), solver, &mut checker, &mut rng),
                Err(SwingRefusal::OutOfReach)
            );
        }
        let folded = Chain::new(Vec2::ZERO, &[5.0, 1.0], &[0.0, 0.0]).unwrap();
        let mut checker = Checker::new(&scene, &folded);
        assert_eq!(
            plan_swing(
                &folded,
                Vec2::new(1.0, 0.0),
                Solver::Fabrik,
                &mut checker,
                &mut rng
            ),
            Err(SwingRefusal::OutOfReach)
        );
    }

    #[test]
    fn a_two_link_limb_bending_one_way_reaches_a_target_in_one_pose_from_any_start() {
        // `goal_poses` stops at the first bent pose that reaches for such a limb: any other
        // start would only find it again. Every iterative solver, from many starts, agrees.
        use crate::gait::{LimbRole, Side};
        let mut rng = Pcg64::seed_from_u64(7);
        for role in [
            LimbRole::Arm(Side::Left),
            LimbRole::Arm(Side::Right),
            LimbRole::Leg(Side::Left),
            LimbRole::Leg(Side::Right),
        ] {
            let limits = crate::body::anatomical_limits(role, 2);
            let inside = |rng: &mut Pcg64| -> Vec<f32> {
                limits
                    .iter()
                    .map(|l| {
                        l.map_or(rng.random_range(-3.1..3.1_f32), |l| {
                            rng.random_range(l.min..=l.max)
                        })
                    })
                    .collect()
            };
            for solver in [
                Solver::JacobianTranspose,
                Solver::PseudoInverse,
                Solver::DampedLeastSquares,
                Solver::Ccd,
                Solver::Fabrik,
            ] {
                let (mut targets, mut checked) = (0, 0);
                for _ in 0..12 {
                    // A target the limb reaches inside its ranges: the end of a pose in them.
                    let target = Chain::new(Vec2::ZERO, &[8.0, 8.0], &inside(&mut rng))
                        .unwrap()
                        .end_effector();
                    let mut reached: Vec<Vec<f32>> = Vec::new();
                    for _ in 0..16 {
                        let mut chain = Chain::new(Vec2::ZERO, &[8.0, 8.0], &inside(&mut rng))
                            .and_then(|c| c.with_limits(&limits))
                            .unwrap();
                        if solver
                            .solve(&mut chain, target, &plan_params())
                            .is_ok_and(|r| r.reached)
                        {
                            reached.push(chain.angles().to_vec());
                        }
                    }
                    targets += usize::from(!reached.is_empty());
                    let chain = Chain::new(Vec2::ZERO, &[8.0, 8.0], &[0.0, 0.0])
                        .and_then(|c| c.with_limits(&limits))
                        .unwrap();
                    let Some(bent) = reached.iter().find(|p| p[1].abs() >= NEARLY_STRAIGHT) else {
                        continue;
                    };
                    checked += 1;
                    for pose in &reached {
                        let span = joint_span(&chain, bent, pose);
                        assert!(
                            span < DISTINCT_POSE,
                            "{role:?} {solver:?} to {target}: {bent:?} and {pose:?} ({span})"
                        );
                    }
                }
                assert!(targets >= 9, "{role:?} {solver:?} reached {targets} of 12");
                assert!(checked >= 6, "{role:?} {solver:?}: {checked} bent of 12");
            }
        }
    }
}
