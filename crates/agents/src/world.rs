//! The simulated world: a wall, its roadmap, and climbers stepping at a fixed rate.

use glam::Vec2;
use ik::batch::ChainBatch;
use ik::{Chain, SolveParams, SolveReport, Solver};
use planner::{DStarLite, MilestoneId, Obstacle, Roadmap, RoadmapParams, Sampling, Wall};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::body::{Body, Grip, chain_collides, collides, reversed};
use crate::scenario::{AgentSpec, BodySpec, HoldKind, Scenario, v};
use crate::{AgentError, Event, EventKind};

mod edit;

/// The simulation's fixed time step, in seconds (60 Hz).
pub const TICK: f32 = 1.0 / 60.0;

/// Seconds a hand waits for a hold another climber is using before it looks elsewhere.
const WAIT_LIMIT: f32 = 1.5;
/// Seconds a limb may be held up by an obstacle before its move is abandoned.
const BLOCKED_LIMIT: f32 = 0.5;

/// What a climber is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum Phase {
    /// Choosing its next move.
    Idle,
    /// Moving one limb towards a pose whose free end reaches `target`.
    Limb {
        /// Which limb.
        limb: usize,
        /// The goal pose.
        goal: Vec<f32>,
        /// What the free end will grip.
        grip: Grip,
        /// Where that is.
        target: Vec2,
        /// How long the move has been held up by an obstacle.
        blocked: f32,
    },
    /// Moving the neck (and tail) while the hands hold.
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
    Stuck,
}

/// What a climber did, for summaries and races.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentStats {
    /// Limb moves completed.
    pub moves: u32,
    /// Slips.
    pub slips: u32,
    /// Times the route was repaired (after a slip, a blocked move or a busy hold).
    pub replans: u32,
    /// Rests taken.
    pub rests: u32,
    /// Stalled IK solves detected (and recovered from, or replanned around).
    pub stalls: u32,
    /// The lowest energy reached.
    pub min_energy: f32,
    /// Distance climbed along the route, hold to hold.
    pub path_length: f32,
    /// When the finish was reached, in simulated seconds.
    pub finish_seconds: Option<f32>,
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
    next_arm: usize,
    /// Four-limb cycle: 0 arm, 1 shift, 2 leg. Worm: 1 when the tail is to follow.
    cycle: u8,
    rng: Pcg64,
    wait: f32,
    residual: f32,
    snapshot: Body,
    color: [f32; 3],
    known_slippery: Vec<MilestoneId>,
    /// The planned route as it was just before the latest slip (report figure 13).
    route_before_slip: Vec<Vec2>,
    /// Holds given up on for other reasons than a slip (a stalled or blocked move, a busy
    /// hold): forgiven when no route is left.
    avoided: Vec<MilestoneId>,
    retries: u32,
}

impl Agent {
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

/// The next step of a climber's cycle, read off its body without copying it.
enum Step {
    /// A limb to the next milestone.
    Limb(usize),
    /// A worm's tail follows, given the worm's reach.
    WormTail(f32),
    /// The neck (and tail) to below the latest hand, given the neck offset.
    Shift(f32),
    /// A foot to the tail plus this offset.
    Leg((f32, f32)),
}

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
    accumulator: f32,
    events: Vec<Event>,
    occupancy: Vec<Option<usize>>,
    gusts: Vec<f32>,
    tracking: Tracking,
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

/// A shifting body's neck and tail after this tick, and whether it arrives at `goal`.
fn shift_pose(a: &Agent, goal: Vec2) -> (Vec2, Vec2, bool) {
    let speed = a.spec.tuning.body_speed * a.agility();
    let to_go = goal - a.body.neck;
    let step = to_go.clamp_length_max(speed * TICK);
    let arrived = step.length() >= to_go.length() - 1e-6;
    let neck = a.body.neck + step;
    let tail = if let BodySpec::FourLimb { body, .. } = a.spec.body {
        neck - Vec2::new(0.0, body)
    } else {
        neck
    };
    (neck, tail, arrived)
}

fn solve_params() -> SolveParams {
    SolveParams::default()
}

fn tracking_params() -> SolveParams {
    SolveParams {
        max_iterations: 40,
        max_restarts: 1,
        ..SolveParams::default()
    }
}

impl World {
    /// Builds the world of a scenario with a seed (slippery milestones, first arms, gusts).
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for an invalid scenario or a climber with no route to the
    /// finish; [`AgentError::Planner`] if the roadmap cannot be built.
    pub fn new(scenario: Scenario, seed: u64) -> Result<Self, AgentError> {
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
        let roadmap = Roadmap::build(&wall, params).map_err(|e| match e {
            planner::PlannerError::HoldInsideObstacle { hold, obstacle, .. } => {
                AgentError::Invalid(format!(
                    "hold {hold} lies inside obstacle {obstacle} (margin included)"
                ))
            }
            planner::PlannerError::DuplicateHold { hold, existing, .. } => AgentError::Invalid(
                format!("hold {hold} is at the same place as hold {}", existing.0),
            ),
            other => AgentError::Planner(other),
        })?;
        let finish = MilestoneId(
            scenario
                .holds
                .iter()
                .position(|h| h.kind == HoldKind::Finish)
                .ok_or_else(|| AgentError::Invalid("no finish hold".into()))? as u32,
        );
        let mut rng = Pcg64::seed_from_u64(seed ^ 0x5111_9933_A5A5_0F0F);
        let starts: Vec<usize> = scenario
            .agents
            .iter()
            .filter_map(|a| {
                scenario
                    .holds
                    .iter()
                    .position(|h| v(h.pos).distance(v(a.start)) <= 1e-3)
            })
            .collect();
        let mut slippery = vec![false; roadmap.id_bound()];
        for (i, s) in slippery.iter_mut().enumerate() {
            let drawn = rng.random::<f32>() < scenario.slip_probability;
            let marked = scenario
                .holds
                .get(i)
                .is_some_and(|h| h.kind == HoldKind::Slippery);
            let fixed = i == finish.index()
                || starts.contains(&i)
                || scenario
                    .holds
                    .get(i)
                    .is_some_and(|h| h.kind != HoldKind::Normal);
            *s = marked || (drawn && !fixed);
        }
        let gusts: Vec<f32> = (0..64).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut agents = Vec::new();
        for (index, spec) in scenario.agents.iter().enumerate() {
            let start = MilestoneId(starts[index] as u32);
            if !roadmap.connected(start, finish) {
                return Err(AgentError::Invalid(format!(
                    "agent '{}': no route from its start hold {:?} to the finish hold; check max_edge and the obstacles",
                    spec.name, spec.start
                )));
            }
            let solver: Solver = spec
                .solver
                .parse()
                .map_err(|e: ik::UnknownSolver| AgentError::Invalid(e.to_string()))?;
            let position = roadmap
                .position(start)
                .ok_or(AgentError::UnknownAgent(index))?;
            let body = Body::new(&spec.body, start, position)?;
            let planner = DStarLite::new(&roadmap, start, finish)?;
            let mut agent_rng =
                Pcg64::seed_from_u64(seed.wrapping_mul(1_000_003).wrapping_add(index as u64));
            let next_arm = usize::from(agent_rng.random_bool(0.5));
            agents.push(Agent {
                spec: spec.clone(),
                solver,
                snapshot: body.clone(),
                body,
                phase: Phase::Idle,
                planner,
                at: start,
                energy: spec.energy,
                stats: AgentStats {
                    min_energy: spec.energy,
                    ..AgentStats::default()
                },
                next_arm,
                cycle: 0,
                rng: agent_rng,
                wait: 0.0,
                residual: 0.0,
                color: spec.color.unwrap_or(PALETTE[index % PALETTE.len()]),
                known_slippery: Vec::new(),
                route_before_slip: Vec::new(),
                avoided: Vec::new(),
                retries: 0,
            });
        }
        let mut world = Self {
            occupancy: vec![None; roadmap.id_bound()],
            tracking: Tracking::default(),
            hold_ids: (0..scenario.holds.len() as u32).map(MilestoneId).collect(),
            scenario,
            seed,
            roadmap,
            finish,
            slippery,
            agents,
            ticks: 0,
            accumulator: 0.0,
            events: Vec::new(),
            gusts,
        };
        for i in 0..world.agents.len() {
            for limb in 0..world.agents[i].body.limbs.len() {
                if let Some(Grip::Hold(h)) = world.agents[i].body.limbs[limb].grip {
                    world.occupancy[h.index()] = Some(i);
                }
            }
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
        self.agents
            .iter()
            .all(|a| matches!(a.phase, Phase::Done | Phase::Stuck))
    }

    /// Sets a climber's energy (clamped to `0..=full`).
    ///
    /// # Errors
    /// [`AgentError::UnknownAgent`] or [`AgentError::Invalid`] for a non-finite value.
    pub fn set_energy(&mut self, agent: usize, energy: f32) -> Result<(), AgentError> {
        if !energy.is_finite() {
            return Err(AgentError::Invalid(format!(
                "energy {energy} is not finite"
            )));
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
            return Err(AgentError::Invalid(format!(
                "wind strength {strength} and direction {direction} must be finite, strength >= 0"
            )));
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
    /// all of them before the climbers move gives what solving each in turn would.
    fn track_shifts(&mut self) {
        let tracking = &mut self.tracking;
        for (_, batch, solved) in &mut tracking.batches {
            batch.clear();
            *solved = false;
        }
        tracking.slots.clear();
        tracking.slots.resize(self.agents.len(), [None; 4]);
        for (i, a) in self.agents.iter().enumerate() {
            let Phase::Shift { neck: goal } = a.phase else {
                continue;
            };
            let (neck, tail, _) = shift_pose(a, goal);
            for (k, limb) in a.body.limbs.iter().enumerate().take(4) {
                let Some(target) = grip_position(&self.roadmap, limb.grip) else {
                    continue;
                };
                let base = if k >= 2 { tail } else { neck };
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
        let goal = self.roadmap.position(self.finish).unwrap_or(Vec2::ZERO);
        let mut order: Vec<usize> = (0..self.agents.len()).collect();
        let key = |i: &usize| {
            let a = &self.agents[*i];
            let reach = a
                .body
                .limbs
                .iter()
                .map(|l| l.chain.end_effector().distance(goal))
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
        use std::fmt::Write;
        for (i, a) in self.agents.iter().enumerate() {
            for (l, limb) in a.body.limbs.iter().enumerate() {
                let _ = write!(out, "{} {i} {l}", self.ticks);
                for p in limb.chain.joint_positions() {
                    let _ = write!(out, " {},{}", p.x, p.y);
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

    fn position(&self, id: MilestoneId) -> Vec2 {
        self.roadmap.position(id).unwrap_or(Vec2::ZERO)
    }

    fn tick_agent(&mut self, i: usize, wind: Vec2) {
        match self.agents[i].phase {
            Phase::Done | Phase::Stuck => {}
            Phase::Idle => self.decide(i, wind),
            Phase::Rest => {
                let a = &mut self.agents[i];
                a.energy = (a.energy + a.spec.tuning.recovery * TICK).min(a.spec.energy);
                if a.energy >= a.spec.energy {
                    a.phase = Phase::Idle;
                    self.emit(i, EventKind::RestEnd);
                }
            }
            Phase::Limb {
                limb,
                grip,
                target,
                blocked,
                ..
            } => self.move_limb(i, limb, grip, target, blocked, wind),
            Phase::Shift { neck } => self.shift(i, neck),
            Phase::Fall { remaining, regrip } => self.fall(i, remaining, regrip),
        }
    }

    /// Reads the route and starts the next move of the body's cycle.
    fn decide(&mut self, i: usize, wind: Vec2) {
        let Some(next) = self.agents[i].planner.next_milestone(&self.roadmap) else {
            // No route: forgive the holds given up on for stalls or crowding (never the
            // slippery ones) and try again, a few times.
            let a = &mut self.agents[i];
            if !a.avoided.is_empty() && a.retries < 3 {
                a.retries += 1;
                for h in std::mem::take(&mut a.avoided) {
                    let _ = a.planner.unblock(&self.roadmap, h);
                }
                a.stats.replans += 1;
                self.emit(i, EventKind::Replan);
                return;
            }
            self.agents[i].phase = Phase::Stuck;
            self.emit(i, EventKind::Stuck);
            return;
        };
        let next = Some(next).filter(|&n| n != self.agents[i].at);
        let a = &self.agents[i];
        let step = match (&a.spec.body, a.cycle) {
            (BodySpec::Worm { links }, 1) => Step::WormTail(links.iter().sum()),
            (BodySpec::Cartwheel { .. } | BodySpec::Worm { .. }, _) => Step::Limb(0),
            (BodySpec::TwoArm { neck_offset, .. } | BodySpec::FourLimb { neck_offset, .. }, 1) => {
                Step::Shift(*neck_offset)
            }
            (BodySpec::FourLimb { leg_offset, .. }, 2) => Step::Leg(*leg_offset),
            _ => Step::Limb(a.next_arm),
        };
        match step {
            Step::Limb(limb) => {
                if let Some(next) = next {
                    self.start_limb_move(i, limb, Grip::Hold(next), self.position(next));
                }
            }
            Step::WormTail(reach) => {
                // The tail follows: to a point behind the head, along the way it came.
                let chain = &a.body.limbs[0].chain;
                let head = chain.base();
                let tail = chain.end_effector();
                let mut spot = head + (tail - head).normalize_or_zero() * (0.35 * reach);
                if self.roadmap.obstacles().iter().any(|o| o.contains(spot)) {
                    spot = head;
                }
                self.start_limb_move(i, 0, Grip::Point(spot), spot);
            }
            Step::Shift(neck_offset) => {
                let hold = self.position(a.at);
                let neck = hold - Vec2::new(0.0, neck_offset) + wind * a.spec.tuning.sway;
                self.agents[i].phase = Phase::Shift { neck };
            }
            Step::Leg(leg_offset) => {
                // The leg opposite the arm that just moved.
                let moved_arm = 1 - a.next_arm;
                let leg = if moved_arm == 0 { 3 } else { 2 };
                let side = if leg == 2 { -1.0 } else { 1.0 };
                let spot = a.body.tail + Vec2::new(side * leg_offset.0, -leg_offset.1);
                let grip = self.foothold(i, spot, leg_offset.0.abs().max(2.0) * 0.5);
                let target = match grip {
                    Grip::Hold(h) => self.position(h),
                    Grip::Point(p) => p,
                };
                self.start_limb_move(i, leg, grip, target);
            }
        }
    }

    /// A hold near `spot` for a foot, if one is free and not known slippery; else the spot.
    fn foothold(&self, i: usize, spot: Vec2, radius: f32) -> Grip {
        let nearest = self.roadmap.nearest(spot).filter(|&h| {
            self.position(h).distance(spot) <= radius
                && h != self.finish
                && !self.agents[i].planner.is_blocked(h)
                && self.occupancy[h.index()].is_none_or(|o| o == i)
        });
        if self.roadmap.obstacles().iter().any(|o| o.contains(spot)) {
            return nearest.map_or(Grip::Point(self.agents[i].body.tail), Grip::Hold);
        }
        nearest.map_or(Grip::Point(spot), Grip::Hold)
    }

    /// Plans a limb move: an IK goal that reaches the target along a path clear of
    /// obstacles; or, failing that, marks the target unusable and replans.
    fn start_limb_move(&mut self, i: usize, limb: usize, grip: Grip, target: Vec2) {
        // A hold another climber's hand is on: wait a little, then look elsewhere.
        if let Grip::Hold(h) = grip {
            // Everyone may touch the finish.
            if self.scenario.exclusive_holds
                && h != self.finish
                && self.occupancy[h.index()].is_some_and(|o| o != i)
            {
                self.agents[i].wait += TICK;
                if self.agents[i].wait > WAIT_LIMIT {
                    self.agents[i].wait = 0.0;
                    self.avoid(i, h);
                }
                return;
            }
        }
        self.agents[i].wait = 0.0;
        let obstacles = self.roadmap.obstacles();
        let a = &mut self.agents[i];
        let current = a.body.limbs[limb].chain.clone();
        let mut found = None;
        for attempt in 0..4u32 {
            let mut trial = current.clone();
            if attempt > 0 {
                // Other starting poses lead the solver to other solutions: the mirrored pose,
                // then seeded random ones.
                let start: Vec<f32> = if attempt == 1 {
                    current.angles().iter().map(|x| -x).collect()
                } else {
                    (0..current.len())
                        .map(|_| a.rng.random_range(-2.5..2.5))
                        .collect()
                };
                if trial.set_angles(&start).is_err() {
                    continue;
                }
            }
            let Ok(report) = a.solver.solve(&mut trial, target, &solve_params()) else {
                continue;
            };
            a.stats.stalls += report.stalls;
            a.residual = report.distance;
            if !report.reached {
                continue;
            }
            if sweep_clear(obstacles, &current, trial.angles()) {
                found = Some(trial.angles().to_vec());
                break;
            }
        }
        if let Some(goal) = found {
            if let Some(Grip::Hold(h)) = a.body.limbs[limb].grip
                && self.occupancy[h.index()] == Some(i)
                && !self.agents[i]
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
            a.phase = Phase::Limb {
                limb,
                goal,
                grip,
                target,
                blocked: 0.0,
            };
            self.emit(i, EventKind::Release { limb });
        } else {
            a.stats.stalls += 1;
            self.emit(i, EventKind::Stall);
            match grip {
                Grip::Hold(h) => self.avoid(i, h),
                // A foot that cannot be placed hangs; the cycle goes on.
                Grip::Point(_) => self.advance_cycle(i),
            }
        }
    }

    /// Marks a milestone unusable for climber `i` and repairs its route.
    fn avoid(&mut self, i: usize, h: MilestoneId) {
        if h == self.finish {
            // The finish is never given up; the climber waits and tries again.
            return;
        }
        let a = &mut self.agents[i];
        if a.planner.block(&self.roadmap, h).is_ok() {
            a.avoided.push(h);
            a.stats.replans += 1;
            self.emit(i, EventKind::Replan);
        }
        self.agents[i].phase = Phase::Idle;
    }

    /// One tick of a limb move; the goal pose is read from the agent's `Phase::Limb`.
    fn move_limb(
        &mut self,
        i: usize,
        limb: usize,
        grip: Grip,
        target: Vec2,
        blocked: f32,
        wind: Vec2,
    ) {
        let a = &mut self.agents[i];
        let Phase::Limb { goal, .. } = &a.phase else {
            return;
        };
        let chain = &a.body.limbs[limb].chain;
        let heading = (target - chain.end_effector()).normalize_or_zero();
        let push = (1.0 + 0.5 * wind.dot(heading)).clamp(0.3, 1.7);
        let speed = a.spec.tuning.limb_speed * a.agility() * push;
        let mut next = chain.clone();
        let arrived = next.step_towards(goal, speed, TICK).unwrap_or(true);
        if chain_collides(self.roadmap.obstacles(), &next) {
            // Never through an obstacle: hold still, and give up after a while.
            let blocked = blocked + TICK;
            if blocked > BLOCKED_LIMIT {
                a.stats.stalls += 1;
                self.emit(i, EventKind::Stall);
                match grip {
                    Grip::Hold(h) => self.avoid(i, h),
                    Grip::Point(_) => self.advance_cycle(i),
                }
            } else if let Phase::Limb { blocked: b, .. } = &mut self.agents[i].phase {
                *b = blocked;
            }
            return;
        }
        a.body.limbs[limb].chain = next;
        if arrived {
            self.grab(i, limb, grip, target);
        }
    }

    /// The free end of `limb` arrives on its grip.
    fn grab(&mut self, i: usize, limb: usize, grip: Grip, target: Vec2) {
        let finish = self.finish;
        let a = &mut self.agents[i];
        a.stats.moves += 1;
        a.body.limbs[limb].grip = Some(grip);
        let hold = match grip {
            Grip::Hold(h) => Some(h),
            Grip::Point(_) => None,
        };
        if let Some(h) = hold {
            self.emit(
                i,
                EventKind::Grab {
                    hold: h,
                    at: target,
                },
            );
            if self.slippery[h.index()]
                && h != finish
                && !matches!(self.agents[i].spec.body, BodySpec::FourLimb { .. } if limb >= 2)
            {
                self.slip(i, h, target);
                return;
            }
            self.occupancy[h.index()] = Some(i);
        }
        let a = &mut self.agents[i];
        let is_arm_move = match a.spec.body {
            BodySpec::Cartwheel { .. } | BodySpec::TwoArm { .. } => true,
            BodySpec::Worm { .. } => a.cycle == 0,
            BodySpec::FourLimb { .. } => limb < 2,
        };
        if let (true, Some(h)) = (is_arm_move, hold) {
            let from = self.roadmap.position(a.at).unwrap_or(target);
            a.stats.path_length += from.distance(target);
            a.at = h;
            let _ = a.planner.move_to(&self.roadmap, h);
            if h == finish {
                a.phase = Phase::Done;
                a.stats.finish_seconds = Some(self.ticks as f32 * TICK);
                self.emit(i, EventKind::Finish);
                return;
            }
        }
        // Re-root a serial body at the end that just gripped.
        if matches!(
            a.spec.body,
            BodySpec::Cartwheel { .. } | BodySpec::Worm { .. }
        ) {
            if let Ok(r) = reversed(&a.body.limbs[0].chain) {
                a.body.limbs[0].chain = r;
            }
            a.body.neck = a.body.limbs[0].chain.base();
            a.body.tail = a.body.neck;
        }
        if matches!(
            a.spec.body,
            BodySpec::TwoArm { .. } | BodySpec::FourLimb { .. }
        ) && limb < 2
        {
            a.next_arm = 1 - limb;
        }
        a.snapshot = a.body.clone();
        self.advance_cycle(i);
    }

    /// Next step of the body's cycle; a tired climber rests first.
    fn advance_cycle(&mut self, i: usize) {
        let a = &mut self.agents[i];
        a.cycle = match a.spec.body {
            BodySpec::Cartwheel { .. } => 0,
            BodySpec::Worm { .. } | BodySpec::TwoArm { .. } => (a.cycle + 1) % 2,
            BodySpec::FourLimb { .. } => (a.cycle + 1) % 3,
        };
        if a.spec.tuning.energy_enabled && a.energy <= a.spec.tuning.rest_threshold {
            a.stats.rests += 1;
            a.phase = Phase::Rest;
            self.emit(i, EventKind::RestStart);
        } else {
            a.phase = Phase::Idle;
        }
    }

    /// Moves the neck (and tail) towards `goal` while the hands keep their holds.
    fn shift(&mut self, i: usize, goal: Vec2) {
        let obstacles = self.roadmap.obstacles();
        let holds: Vec<Option<Vec2>> = self.agents[i]
            .body
            .limbs
            .iter()
            .map(|l| grip_position(&self.roadmap, l.grip))
            .collect();
        let tracking = &self.tracking;
        let a = &mut self.agents[i];
        let (neck, tail, arrived) = shift_pose(a, goal);
        let mut next = a.body.clone();
        next.neck = neck;
        next.tail = tail;
        let mut ok = true;
        for (k, limb) in next.limbs.iter_mut().enumerate() {
            let is_leg = k >= 2;
            let base = if is_leg { next.tail } else { next.neck };
            if limb.chain.set_base(base).is_err() {
                ok = false;
                break;
            }
            if let Some(target) = holds[k] {
                // The batch solved this limb at the start of the tick; the scalar solver is
                // only the fallback for a limb the batch could not take.
                let batched = tracking.get(i, k).and_then(|(batch, ci)| {
                    (batch.write_to(ci, &mut limb.chain) == Ok(true))
                        .then(|| batch.report(ci))
                        .flatten()
                });
                let report: Result<SolveReport, ik::IkError> = match batched {
                    Some(report) => Ok(report),
                    None => a.solver.solve(&mut limb.chain, target, &tracking_params()),
                };
                let reached = report.as_ref().is_ok_and(|r| r.reached);
                if let Ok(r) = report {
                    a.stats.stalls += r.stalls;
                }
                if !reached {
                    if is_leg {
                        // A foot that can no longer reach lets go and hangs.
                        limb.grip = None;
                    } else {
                        ok = false;
                        break;
                    }
                }
            }
            if chain_collides(obstacles, &limb.chain) {
                ok = false;
                break;
            }
        }
        if ok {
            a.body = next;
        }
        if arrived || !ok {
            a.snapshot = a.body.clone();
            self.advance_cycle(i);
        }
    }

    /// A slip: the climber learns the hold is bad, drops, and will regrip lower.
    fn slip(&mut self, i: usize, hold: MilestoneId, at: Vec2) {
        self.emit(i, EventKind::Slip { hold, at });
        let obstacles: Vec<Obstacle> = self.roadmap.obstacles().to_vec();
        let a = &mut self.agents[i];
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
        let _ = a.planner.block(&self.roadmap, hold);
        a.stats.replans += 1;
        // The body's anchor: what sits on the regrip hold afterwards.
        let anchor = match a.spec.body {
            BodySpec::Cartwheel { .. } | BodySpec::Worm { .. } => a.body.limbs[0].chain.base(),
            _ => at,
        };
        let drop_to = at - Vec2::new(0.0, a.spec.tuning.slip_drop);
        let reach = a.spec.body.reach();
        let mut candidates: Vec<(f32, MilestoneId)> = self
            .roadmap
            .milestones()
            .filter(|&m| {
                let p = self.roadmap.position(m).unwrap_or(Vec2::ZERO);
                m != hold
                    && p.y < at.y - 1.0
                    && p.distance(drop_to) <= reach
                    && !a.planner.is_blocked(m)
                    && !self.roadmap.is_covered(m)
                    && self.roadmap.connected(m, self.finish)
                    && self.occupancy[m.index()].is_none_or(|o| o == i)
            })
            .map(|m| {
                (
                    self.roadmap
                        .position(m)
                        .unwrap_or(Vec2::ZERO)
                        .distance(drop_to),
                    m,
                )
            })
            .collect();
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for (_, m) in candidates.into_iter().take(8) {
            let d = self.roadmap.position(m).unwrap_or(anchor) - anchor;
            if fall_clear(&obstacles, &a.body, d) {
                self.release_all(i);
                self.agents[i].phase = Phase::Fall {
                    remaining: d,
                    regrip: m,
                };
                self.emit(i, EventKind::Fall);
                return;
            }
        }
        // Nowhere clear to fall to: back to the last safe pose.
        let a = &mut self.agents[i];
        a.body = a.snapshot.clone();
        a.phase = Phase::Idle;
        a.cycle = 0;
    }

    fn release_all(&mut self, i: usize) {
        for slot in &mut self.occupancy {
            if *slot == Some(i) {
                *slot = None;
            }
        }
        for l in &mut self.agents[i].body.limbs {
            l.grip = None;
        }
    }

    fn fall(&mut self, i: usize, remaining: Vec2, regrip: MilestoneId) {
        let a = &mut self.agents[i];
        let step = remaining.clamp_length_max(a.spec.tuning.fall_speed * TICK);
        let _ = a.body.translate(step);
        let left = remaining - step;
        if left.length() > 1e-4 {
            a.phase = Phase::Fall {
                remaining: left,
                regrip,
            };
            return;
        }
        // Regrip: the hands (or the pivot) on the lower hold.
        let p = self.roadmap.position(regrip).unwrap_or(Vec2::ZERO);
        let obstacles = self.roadmap.obstacles();
        let a = &mut self.agents[i];
        let mut ok = true;
        match a.spec.body {
            BodySpec::Cartwheel { .. } | BodySpec::Worm { .. } => {
                ok &= a.body.limbs[0].chain.set_base(p).is_ok();
                a.cycle = 0;
            }
            BodySpec::TwoArm { .. } | BodySpec::FourLimb { .. } => {
                for k in 0..2 {
                    let mut chain = a.body.limbs[k].chain.clone();
                    let reached = a
                        .solver
                        .solve(&mut chain, p, &solve_params())
                        .is_ok_and(|r| r.reached);
                    if reached && !chain_collides(obstacles, &chain) {
                        a.body.limbs[k].chain = chain;
                        a.body.limbs[k].grip = Some(Grip::Hold(regrip));
                    } else {
                        ok = false;
                    }
                }
                a.cycle = 1;
            }
        }
        if ok {
            a.at = regrip;
            let _ = a.planner.move_to(&self.roadmap, regrip);
            a.snapshot = a.body.clone();
            self.occupancy[regrip.index()] = Some(i);
            self.emit(
                i,
                EventKind::Grab {
                    hold: regrip,
                    at: p,
                },
            );
        } else {
            a.body = a.snapshot.clone();
            a.cycle = 0;
            for l in &a.body.limbs {
                if let Some(Grip::Hold(h)) = l.grip {
                    self.occupancy[h.index()] = Some(i);
                }
            }
        }
        self.agents[i].phase = Phase::Idle;
    }
}

/// Whether moving `chain` from its pose to `goal` (straight in joint space) stays clear.
fn sweep_clear(obstacles: &[Obstacle], chain: &Chain, goal: &[f32]) -> bool {
    if obstacles.is_empty() {
        return true;
    }
    let from = chain.angles().to_vec();
    let mut probe = chain.clone();
    for k in 1..=12 {
        let Ok(pose) = chain.interpolate(&from, goal, k as f32 / 12.0) else {
            return false;
        };
        if probe.set_angles(&pose).is_err() || chain_collides(obstacles, &probe) {
            return false;
        }
    }
    true
}

/// Whether translating the body by `d` keeps every link clear.
fn fall_clear(obstacles: &[Obstacle], body: &Body, d: Vec2) -> bool {
    if obstacles.is_empty() {
        return true;
    }
    for k in 1..=8 {
        let off = d * (k as f32 / 8.0);
        if body
            .segments()
            .any(|(a, b)| collides(obstacles, a + off, b + off))
        {
            return false;
        }
    }
    true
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
                // Every batched limb points at its grip.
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
            let report = batch.report(ci).expect("batched chain");
            assert_eq!(report.reached, scalar.reached);
            assert!(report.end.distance(scalar.end) < 1e-3 * chain.reach());
            return;
        }
        panic!("no shift in 5,000 ticks");
    }
}
