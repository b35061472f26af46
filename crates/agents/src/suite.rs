//! The climbing suite: every body on generated walls of every kind and direction, with
//! several seeds, every tick checked against the rock.
//!
//! The bodies are sized for the walls' reach `R` (the longest hop of each wall's guaranteed
//! route): a 2-link cartwheel and a 3-link one whose chains reach `R`, a 4-link worm
//! reaching `R`, and two-arm and four-limb climbers whose stride, 7/8 of an arm's reach,
//! is `R`. A race puts the 2-link cartwheel and the worm on one wall.
//!
//! With the `rayon` feature the cases run in parallel; the results are the same either way.
//!
//! ```
//! use agents::suite::{SuiteParams, run_suite};
//! let report = run_suite(&SuiteParams { walls: 1, seeds: 1, ..SuiteParams::default() }, |_, _| {});
//! assert_eq!(report.results.len(), 6); // five bodies and a race on one wall
//! assert!(report.results.iter().all(|r| r.touches == 0));
//! ```

use std::time::Instant;

use crate::generate::{Direction, WallKind, WallParams, generate};
use crate::pose::{PoseMeter, PoseStats};
use crate::scenario::{AgentSpec, BodySpec, JointRanges, Scenario, Tuning};
use crate::{Agent, TICK, World};

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuiteParams {
    /// How many generated walls (default: `200`); wall `i` has kind `i mod 9`, direction
    /// `(i / 9) mod 5` and seed `i / 45 + 1`.
    pub walls: usize,
    /// The first wall's index (default: `0`): walls `first..first + walls` are climbed, so
    /// a run from 200 on climbs walls the default suite never saw.
    pub first: usize,
    /// Seeds of each climb, `1..=seeds` (default: `3`).
    pub seeds: u64,
    /// The walls' reach (default: `14`).
    pub reach: f32,
    /// Simulated seconds before a climb counts as not finished (default: `600`).
    pub max_seconds: f32,
}

impl Default for SuiteParams {
    fn default() -> Self {
        Self {
            walls: 200,
            first: 0,
            seeds: 3,
            reach: 14.0,
            max_seconds: 600.0,
        }
    }
}

/// One body of the suite.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteBody {
    /// Its name in the tables.
    pub name: &'static str,
    /// The climbers it puts on a wall (two for the race).
    pub climbers: Vec<(BodySpec, ik::Solver)>,
}

/// The suite's bodies for walls of reach `r`.
#[must_use]
pub fn bodies(r: f32) -> Vec<SuiteBody> {
    let s = r / 14.0;
    let cart2 = (
        BodySpec::Cartwheel {
            links: vec![7.0 * s, 7.0 * s],
        },
        ik::Solver::ClosedForm,
    );
    let worm = (
        BodySpec::Worm {
            links: vec![4.0 * s, 4.0 * s, 3.0 * s, 3.0 * s],
        },
        ik::Solver::JacobianTranspose,
    );
    vec![
        SuiteBody {
            name: "cartwheel-2",
            climbers: vec![cart2.clone()],
        },
        SuiteBody {
            name: "cartwheel-3",
            climbers: vec![(
                BodySpec::Cartwheel {
                    links: vec![5.0 * s, 5.0 * s, 4.0 * s],
                },
                ik::Solver::Fabrik,
            )],
        },
        SuiteBody {
            name: "worm",
            climbers: vec![worm.clone()],
        },
        SuiteBody {
            name: "two-arm",
            climbers: vec![(
                BodySpec::TwoArm {
                    arm: vec![8.0 * s, 8.0 * s],
                    neck_offset: 6.0 * s,
                    limits: JointRanges::default(),
                },
                ik::Solver::JacobianTranspose,
            )],
        },
        SuiteBody {
            name: "four-limb",
            climbers: vec![(
                BodySpec::FourLimb {
                    arm: vec![8.0 * s, 8.0 * s],
                    leg: vec![8.0 * s, 8.0 * s],
                    body: 10.0 * s,
                    neck_offset: 6.0 * s,
                    leg_offset: (3.0 * s, 6.0 * s),
                    limits: JointRanges::default(),
                },
                ik::Solver::JacobianTranspose,
            )],
        },
        SuiteBody {
            name: "race",
            climbers: vec![cart2, worm],
        },
    ]
}

/// The generated wall `i` of the suite.
#[must_use]
pub fn wall_params(i: usize, reach: f32) -> WallParams {
    WallParams {
        kind: WallKind::ALL[i % WallKind::ALL.len()],
        direction: Direction::ALL[(i / WallKind::ALL.len()) % Direction::ALL.len()],
        seed: (i / (WallKind::ALL.len() * Direction::ALL.len())) as u64 + 1,
        reach,
    }
}

/// The wall with the body's climbers on the start hold.
#[must_use]
pub fn with_body(wall: &Scenario, body: &SuiteBody) -> Scenario {
    let mut s = wall.clone();
    let start = wall.agents[0].start;
    s.agents = body
        .climbers
        .iter()
        .enumerate()
        .map(|(k, (spec, solver))| AgentSpec {
            name: format!("{}{k}", spec.kind_name()),
            body: spec.clone(),
            solver: *solver,
            start,
            energy: 100.0,
            color: None,
            tuning: Tuning::default(),
        })
        .collect();
    // Climbers in a race pass each other: one hold at a time each, shared freely.
    s.exclusive_holds = body.climbers.len() == 1;
    s
}

/// The outcome of one climb.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// The wall's name.
    pub wall: String,
    /// Its kind.
    pub kind: WallKind,
    /// Its direction.
    pub direction: Direction,
    /// The body's name.
    pub body: &'static str,
    /// The climb's seed.
    pub seed: u64,
    /// Whether every climber reached the finish.
    pub finished: bool,
    /// Simulated seconds to the end (the finish, stuck, or the limit).
    pub seconds: f32,
    /// Why a climber that did not finish stopped, if it says.
    pub stuck_reason: Option<String>,
    /// An error building the world (the wall refused for the body), if any.
    pub error: Option<String>,
    /// Ticks in which a link or a torso touched an obstacle.
    pub touches: u32,
    /// The longest any climber went without reaching a new hold (rests aside).
    pub longest_without_progress: f32,
    /// Moves the climbers' bodies refused.
    pub refused_hops: u32,
    /// Planned motions stopped short at run time.
    pub aborted_moves: u32,
    /// Times the climbers climbed back to the hold they came from, with no way on left
    /// ([`crate::AgentStats::climbed_back`]).
    pub climbed_back: u32,
    /// The pose figures of the first climber with arms (see [`crate::pose`]); `None` for
    /// the serial bodies.
    pub pose: Option<PoseStats>,
}

/// How a pose figure spreads over a suite's climbs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Spread {
    /// The mean over the climbs.
    pub mean: f32,
    /// The median.
    pub median: f32,
    /// The worst (the largest).
    pub worst: f32,
    /// Climbs with the figure at most the threshold [`PoseSummary`] was asked for.
    pub within: usize,
}

impl Spread {
    fn of(mut values: Vec<f32>, threshold: f32) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        values.sort_by(f32::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            0.5 * (values[n / 2 - 1] + values[n / 2])
        };
        Self {
            mean: values.iter().sum::<f32>() / n as f32,
            median,
            worst: values[n - 1],
            within: values.iter().filter(|&&v| v <= threshold).count(),
        }
    }
}

/// The pose figures of one body over a suite's climbs: each share of ticks (0 to 1) spread
/// over the climbs, with how many climbs keep within the thresholds the posture work
/// aims at ([`POSE_THRESHOLDS`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseSummary {
    /// Climbs measured.
    pub climbs: usize,
    /// Ticks with limbs crossing (deliberate cross-throughs aside).
    pub crossing: Spread,
    /// Ticks in a deliberate cross-through ([`PoseStats::cross_through`]); `within` counts
    /// the climbs with none.
    pub cross_through: Spread,
    /// Ticks with an elbow or knee bent inwards.
    pub inward: Spread,
    /// Ticks with both hands on one spot.
    pub hands_together: Spread,
    /// Ticks with a foot above the hips.
    pub foot_above_hips: Spread,
    /// The largest distance a joint moved in one tick.
    pub max_joint_step: Spread,
}

/// The thresholds a human-looking climb keeps within, as [`PoseSummary`] counts them:
/// limbs crossing in at most 1% of ticks, elbows or knees bent inwards in 5%, both hands
/// on one spot in 5%, a foot above the hips in 1%, and no joint moving more than 3 units
/// in a tick.
pub const POSE_THRESHOLDS: [f32; 5] = [0.01, 0.05, 0.05, 0.01, 3.0];

/// Whether any link, torso or head of `agent` touches an obstacle.
#[must_use]
pub fn touches(world: &World, agent: &Agent) -> bool {
    let obstacles = world.roadmap().obstacles();
    let body = agent.body();
    let torso = body.torso_segments();
    body.segments()
        .chain(torso)
        .any(|(p, q)| obstacles.iter().any(|o| o.distance_to_segment(p, q) <= 0.0))
}

/// Climbs `scenario` with `seed` to the end or `max_seconds`, checking every tick.
#[must_use]
pub fn run_case(
    scenario: Scenario,
    seed: u64,
    max_seconds: f32,
    label: (WallKind, Direction, &'static str),
) -> CaseResult {
    let wall = scenario.name.clone();
    let mut result = CaseResult {
        wall,
        kind: label.0,
        direction: label.1,
        body: label.2,
        seed,
        finished: false,
        seconds: 0.0,
        stuck_reason: None,
        error: None,
        touches: 0,
        longest_without_progress: 0.0,
        refused_hops: 0,
        aborted_moves: 0,
        climbed_back: 0,
        pose: None,
    };
    let mut world = match World::new(scenario, seed) {
        Ok(w) => w,
        Err(e) => {
            result.error = Some(e.to_string());
            return result;
        }
    };
    let limit = (max_seconds / TICK).ceil() as u64;
    let mut meter = PoseMeter::new(&world);
    while !world.is_over() && world.ticks() < limit {
        world.tick();
        meter.observe(&world);
        if world.agents().iter().any(|a| touches(&world, a)) {
            result.touches += 1;
        }
        world.drain_events();
    }
    result.pose = (0..world.agents().len()).find_map(|i| meter.stats(i));
    result.seconds = world.time();
    result.finished = world.agents().iter().all(Agent::finished);
    result.stuck_reason = world
        .agents()
        .iter()
        .find_map(|a| a.stuck_reason().map(|r| format!("{}: {r}", a.name())));
    for a in world.agents() {
        result.longest_without_progress = result
            .longest_without_progress
            .max(a.stats().longest_without_progress);
        result.refused_hops += a.stats().refused_hops;
        result.aborted_moves += a.stats().aborted_moves;
        result.climbed_back += a.stats().climbed_back;
    }
    result
}

/// The whole suite's results.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteReport {
    /// One per wall, body and seed.
    pub results: Vec<CaseResult>,
    /// Wall-clock seconds it took.
    pub wall_seconds: f32,
}

impl SuiteReport {
    /// `(finished, total)` over the results for which `keep` is true.
    pub fn rate(&self, keep: impl Fn(&CaseResult) -> bool) -> (usize, usize) {
        let mut n = (0, 0);
        for r in self.results.iter().filter(|r| keep(r)) {
            n.1 += 1;
            n.0 += usize::from(r.finished);
        }
        n
    }

    /// The pose figures of body `name` over its climbs; `None` for a serial body (or a
    /// name the report does not hold).
    ///
    /// ```
    /// use agents::suite::{SuiteParams, run_suite};
    /// let report = run_suite(&SuiteParams { walls: 1, seeds: 1, ..SuiteParams::default() }, |_, _| {});
    /// let pose = report.pose("two-arm").expect("a body with arms is measured");
    /// assert_eq!(pose.climbs, 1);
    /// assert!(pose.max_joint_step.worst <= 3.0);
    /// assert!(report.pose("worm").is_none());
    /// ```
    #[must_use]
    pub fn pose(&self, name: &str) -> Option<PoseSummary> {
        let poses: Vec<PoseStats> = self
            .results
            .iter()
            .filter(|r| r.body == name)
            .filter_map(|r| r.pose)
            .collect();
        if poses.is_empty() {
            return None;
        }
        let [c, i, h, f, j] = POSE_THRESHOLDS;
        let share = |count: fn(&PoseStats) -> u32, threshold: f32| {
            Spread::of(
                poses.iter().map(|p| p.fraction(count(p))).collect(),
                threshold,
            )
        };
        Some(PoseSummary {
            climbs: poses.len(),
            crossing: share(|p| p.crossing, c),
            cross_through: share(|p| p.cross_through, 0.0),
            inward: share(|p| p.inward, i),
            hands_together: share(|p| p.hands_together, h),
            foot_above_hips: share(|p| p.foot_above_hips, f),
            max_joint_step: Spread::of(poses.iter().map(|p| p.max_joint_step).collect(), j),
        })
    }

    /// A table of finish rates per body and per direction (the report's `Display`).
    #[must_use]
    pub fn table(&self) -> String {
        self.to_string()
    }
}

/// The finish rates per body and per direction, and the suite's totals.
impl std::fmt::Display for SuiteReport {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut names: Vec<&str> = Vec::new();
        for r in &self.results {
            if !names.contains(&r.body) {
                names.push(r.body);
            }
        }
        write!(out, "{:<12}", "body")?;
        for d in Direction::ALL {
            write!(out, " {:>11}", d.id())?;
        }
        writeln!(out, " {:>13}", "all")?;
        let cell = |(a, b): (usize, usize)| {
            if b == 0 {
                "-".to_owned()
            } else {
                format!("{a}/{b}")
            }
        };
        for name in &names {
            write!(out, "{name:<12}")?;
            for d in Direction::ALL {
                write!(
                    out,
                    " {:>11}",
                    cell(self.rate(|r| r.body == *name && r.direction == d))
                )?;
            }
            let (a, b) = self.rate(|r| r.body == *name);
            writeln!(
                out,
                " {:>13}",
                format!(
                    "{} {:.1}%",
                    cell((a, b)),
                    100.0 * a as f32 / b.max(1) as f32
                )
            )?;
        }
        let touches: u32 = self.results.iter().map(|r| r.touches).sum();
        let longest = self
            .results
            .iter()
            .map(|r| r.longest_without_progress)
            .fold(0.0, f32::max);
        let aborted: u32 = self.results.iter().map(|r| r.aborted_moves).sum();
        writeln!(
            out,
            "{} climbs, {touches} ticks touching an obstacle, {aborted} planned motions stopped short, at most {longest:.1} s without progress, {:.1} s wall clock",
            self.results.len(),
            self.wall_seconds
        )?;
        let mut header = false;
        for name in &names {
            let Some(p) = self.pose(name) else { continue };
            if !header {
                writeln!(
                    out,
                    "pose, share of ticks: mean / median / worst (climbs within 1%, 5%, 5%, 1%, 3 units)"
                )?;
                header = true;
            }
            let pct = |s: Spread| {
                format!(
                    "{:.1}/{:.1}/{:.1}% ({})",
                    100.0 * s.mean,
                    100.0 * s.median,
                    100.0 * s.worst,
                    s.within
                )
            };
            writeln!(
                out,
                "{name:<12} crossing {} (cross-throughs {}), bent inwards {}, hands together {}, foot above hips {}, joint step at most {:.2} ({}) of {} climbs",
                pct(p.crossing),
                pct(p.cross_through),
                pct(p.inward),
                pct(p.hands_together),
                pct(p.foot_above_hips),
                p.max_joint_step.worst,
                p.max_joint_step.within,
                p.climbs
            )?;
        }
        Ok(())
    }
}

/// Runs the suite; `progress(done, total)` is called as cases finish.
pub fn run_suite(params: &SuiteParams, progress: impl Fn(usize, usize) + Sync) -> SuiteReport {
    let started = Instant::now();
    let bodies = bodies(params.reach);
    let mut cases = Vec::new();
    for i in params.first..params.first.saturating_add(params.walls) {
        let p = wall_params(i, params.reach);
        for (b, _) in bodies.iter().enumerate() {
            for seed in 1..=params.seeds {
                cases.push((p, b, seed));
            }
        }
    }
    let total = cases.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let run = |&(p, b, seed): &(WallParams, usize, u64)| {
        let body = &bodies[b];
        let result = match generate(&p) {
            Ok(wall) => run_case(
                with_body(&wall, body),
                seed,
                params.max_seconds,
                (p.kind, p.direction, body.name),
            ),
            Err(e) => CaseResult {
                wall: format!("{}-{}-{}", p.kind.id(), p.direction.id(), p.seed),
                kind: p.kind,
                direction: p.direction,
                body: body.name,
                seed,
                finished: false,
                seconds: 0.0,
                stuck_reason: None,
                error: Some(e.to_string()),
                touches: 0,
                longest_without_progress: 0.0,
                refused_hops: 0,
                aborted_moves: 0,
                climbed_back: 0,
                pose: None,
            },
        };
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(n, total);
        result
    };
    #[cfg(feature = "rayon")]
    let results = {
        use rayon::prelude::*;
        cases.par_iter().map(run).collect()
    };
    #[cfg(not(feature = "rayon"))]
    let results = cases.iter().map(run).collect();
    SuiteReport {
        results,
        wall_seconds: started.elapsed().as_secs_f32(),
    }
}
