//! Seeded wall generation: walls nobody drew, for users and for the climbing suite.
//!
//! A wall is laid out along its climbing axis, from the start hold to the finish (up, down,
//! left, right or diagonally): first the obstacles its kind calls for, then a route of holds
//! at most `reach` apart whose every hop clears every obstacle's margin, found through the
//! free rock, then a jittered grid of holds over the rest of the wall. The claim that the
//! wall is solvable for `reach` is checked apart from the planner: a breadth-first search
//! over all pairs of holds at most `reach` apart whose segment clears every margin must join
//! the start to the finish ([`solvable`]).
//!
//! ```
//! use agents::generate::{Direction, WallKind, WallParams, generate, solvable};
//! let wall = generate(&WallParams { kind: WallKind::Maze, direction: Direction::Left, seed: 7, reach: 14.0 })?;
//! assert!(solvable(&wall, 14.0));
//! assert!(wall.validate().is_ok());
//! # Ok::<(), agents::AgentError>(())
//! ```

use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::AgentError;
use crate::error::{Invalid, Item, invalid};
use crate::scenario::FORMAT_VERSION;
use crate::scenario::{
    AgentSpec, BodySpec, Bounds, HoldKind, HoldSpec, ObstacleSpec, RoadmapSpec, Scenario, Tuning,
    WindSpec, v,
};

/// What a generated wall is like.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WallKind {
    /// Holds everywhere, no obstacles.
    Open,
    /// Many circles and segments scattered over the wall.
    Cluttered,
    /// A third of the grid's holds, a few obstacles.
    Sparse,
    /// Holds on a 4.5-unit grid instead of 7, a few obstacles.
    Dense,
    /// A few obstacles and one hold in seven slippery (never on the guaranteed route).
    Slippery,
    /// A corridor between two long walls along the climb.
    Chimney,
    /// Barriers across the climb, each with one gap, the gaps on alternating sides.
    Maze,
    /// A long overhang across the climb to go round.
    Roof,
    /// A route twice as long, with obstacles scattered along it.
    Traverse,
}

impl WallKind {
    /// Every kind, in a stable order.
    pub const ALL: [Self; 9] = [
        Self::Open,
        Self::Cluttered,
        Self::Sparse,
        Self::Dense,
        Self::Slippery,
        Self::Chimney,
        Self::Maze,
        Self::Roof,
        Self::Traverse,
    ];

    /// Its name on the command line: `open`, `cluttered`, ...
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            Self::Open => "open",
            Self::Cluttered => "cluttered",
            Self::Sparse => "sparse",
            Self::Dense => "dense",
            Self::Slippery => "slippery",
            Self::Chimney => "chimney",
            Self::Maze => "maze",
            Self::Roof => "roof",
            Self::Traverse => "traverse",
        }
    }
}

/// The one of `all` whose `id` is `s`, or a message naming `what` and the ids there are.
fn parse_id<T: Copy>(
    all: &[T],
    id: fn(T) -> &'static str,
    what: &str,
    s: &str,
) -> Result<T, String> {
    all.iter().copied().find(|&k| id(k) == s).ok_or_else(|| {
        let ids: Vec<&str> = all.iter().map(|&k| id(k)).collect();
        format!("unknown {what} `{s}`; expected one of {}", ids.join(", "))
    })
}

impl std::str::FromStr for WallKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_id(&Self::ALL, Self::id, "wall kind", s)
    }
}

/// Which way a generated wall climbs, from the start to the finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Bottom to top.
    Up,
    /// Top to bottom.
    Down,
    /// Right to left.
    Left,
    /// Left to right.
    Right,
    /// Corner to corner (which diagonal is drawn with the seed).
    Diagonal,
}

impl Direction {
    /// Every direction, in a stable order.
    pub const ALL: [Self; 5] = [
        Self::Up,
        Self::Down,
        Self::Left,
        Self::Right,
        Self::Diagonal,
    ];

    /// Its name on the command line: `up`, `down`, `left`, `right`, `diagonal`.
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            Self::Up => "up",
            Self::Down => "down",
            Self::Left => "left",
            Self::Right => "right",
            Self::Diagonal => "diagonal",
        }
    }
}

impl std::str::FromStr for Direction {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_id(&Self::ALL, Self::id, "direction", s)
    }
}

/// What to generate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallParams {
    /// The kind of wall.
    pub kind: WallKind,
    /// Which way it climbs.
    pub direction: Direction,
    /// The seed: the same parameters give the same wall everywhere.
    pub seed: u64,
    /// The longest hop the guaranteed route needs (and the roadmap's `max_edge`).
    pub reach: f32,
}

/// Every obstacle's margin on a generated wall.
pub const MARGIN: f32 = 2.0;
/// The spacing of the hold grid.
pub const GRID: f32 = 7.0;

/// The wall's frame: the climb runs from `start` to `finish`; `across` is perpendicular.
struct Frame {
    start: Vec2,
    finish: Vec2,
    lo: Vec2,
    hi: Vec2,
    /// Half the width across the climb.
    half_width: f32,
}

impl Frame {
    fn along(&self) -> Vec2 {
        (self.finish - self.start).normalize_or(Vec2::Y)
    }

    fn across(&self) -> Vec2 {
        self.along().perp()
    }

    /// The point a fraction `t` of the way along the climb, `side` units across.
    fn at(&self, t: f32, side: f32) -> Vec2 {
        self.start + (self.finish - self.start) * t + self.across() * side
    }

    fn inside(&self, p: Vec2, inset: f32) -> bool {
        p.x >= self.lo.x + inset
            && p.y >= self.lo.y + inset
            && p.x <= self.hi.x - inset
            && p.y <= self.hi.y - inset
    }
}

fn frame(kind: WallKind, direction: Direction, rng: &mut Pcg64) -> Frame {
    let (length, width) = if kind == WallKind::Traverse {
        (230.0_f32, 70.0_f32)
    } else {
        (110.0, 110.0)
    };
    let (hl, hw) = (length * 0.5, width * 0.5);
    let jitter = |rng: &mut Pcg64| rng.random_range(-0.2..0.2) * hw;
    match direction {
        Direction::Up | Direction::Down => {
            let a = Vec2::new(jitter(rng), -hl + 6.0);
            let b = Vec2::new(jitter(rng), hl - 6.0);
            let (start, finish) = if direction == Direction::Up {
                (a, b)
            } else {
                (b, a)
            };
            Frame {
                start,
                finish,
                lo: Vec2::new(-hw, -hl),
                hi: Vec2::new(hw, hl),
                half_width: hw,
            }
        }
        Direction::Left | Direction::Right => {
            let a = Vec2::new(-hl + 6.0, jitter(rng));
            let b = Vec2::new(hl - 6.0, jitter(rng));
            let (start, finish) = if direction == Direction::Right {
                (a, b)
            } else {
                (b, a)
            };
            Frame {
                start,
                finish,
                lo: Vec2::new(-hl, -hw),
                hi: Vec2::new(hl, hw),
                half_width: hw,
            }
        }
        Direction::Diagonal => {
            let side = (length * std::f32::consts::FRAC_1_SQRT_2 + width * 0.35).max(width);
            let h = side * 0.5;
            let corner = Vec2::new(
                if rng.random_bool(0.5) { 1.0 } else { -1.0 },
                if rng.random_bool(0.5) { 1.0 } else { -1.0 },
            );
            let start = -corner * (h - 6.0);
            let finish = corner * (h - 6.0);
            Frame {
                start,
                finish,
                lo: Vec2::splat(-h),
                hi: Vec2::splat(h),
                half_width: h,
            }
        }
    }
}

fn circle(center: Vec2, radius: f32) -> ObstacleSpec {
    ObstacleSpec::Circle {
        center: (center.x, center.y),
        radius,
        margin: MARGIN,
    }
}

fn segment(a: Vec2, b: Vec2) -> ObstacleSpec {
    ObstacleSpec::Segment {
        a: (a.x, a.y),
        b: (b.x, b.y),
        margin: MARGIN,
    }
}

/// Random circles and segments anywhere on the wall, none over the start or the finish.
fn scatter(f: &Frame, count: usize, rng: &mut Pcg64, out: &mut Vec<ObstacleSpec>) {
    let mut placed = 0;
    let mut tries = 0;
    while placed < count && tries < count * 50 {
        tries += 1;
        let c = Vec2::new(
            rng.random_range(f.lo.x..f.hi.x),
            rng.random_range(f.lo.y..f.hi.y),
        );
        let o = if rng.random_bool(0.5) {
            circle(c, rng.random_range(2.0..6.0))
        } else {
            let d = Vec2::from_angle(rng.random_range(0.0..std::f32::consts::PI))
                * rng.random_range(3.0..8.0);
            segment(c - d, c + d)
        };
        let keep_off = |p: Vec2| planner_obstacle(&o).distance_to_point(p) > MARGIN + 6.0;
        if keep_off(f.start) && keep_off(f.finish) {
            out.push(o);
            placed += 1;
        }
    }
}

fn planner_obstacle(o: &ObstacleSpec) -> planner::Obstacle {
    let bare = match *o {
        ObstacleSpec::Segment { a, b, .. } => planner::Obstacle::segment(v(a), v(b), 0.0),
        ObstacleSpec::Circle { center, radius, .. } => {
            planner::Obstacle::circle(v(center), radius, 0.0)
        }
    };
    bare.expect("generated obstacles are finite")
}

fn obstacles_of(kind: WallKind, f: &Frame, rng: &mut Pcg64) -> Vec<ObstacleSpec> {
    let mut out = Vec::new();
    let w = f.half_width;
    match kind {
        WallKind::Open => {}
        WallKind::Cluttered => scatter(f, 16, rng, &mut out),
        WallKind::Sparse | WallKind::Dense | WallKind::Slippery => scatter(f, 5, rng, &mut out),
        WallKind::Traverse => scatter(f, 12, rng, &mut out),
        WallKind::Chimney => {
            let gap = rng.random_range(8.0..12.0);
            let (t0, t1) = (rng.random_range(0.1..0.2), rng.random_range(0.8..0.9));
            let shift = rng.random_range(-4.0..4.0);
            for side in [-1.0, 1.0] {
                out.push(segment(
                    f.at(t0, shift + side * gap),
                    f.at(t1, shift + side * gap),
                ));
            }
            let mut extra = Vec::new();
            scatter(f, 4, rng, &mut extra);
            // Only outside the corridor.
            out.extend(extra.into_iter().filter(|o| {
                (0..=20).all(|k| {
                    let t = t0 + (t1 - t0) * k as f32 / 20.0;
                    planner_obstacle(o)
                        .distance_to_segment(f.at(t, shift - gap), f.at(t, shift + gap))
                        > MARGIN
                })
            }));
        }
        WallKind::Maze => {
            let rows = rng.random_range(4..=5);
            let mut left = rng.random_bool(0.5);
            for r in 0..rows {
                let t = (r as f32 + 1.0) / (rows as f32 + 1.0);
                let gap = rng.random_range(14.0..18.0);
                let centre = if left {
                    rng.random_range(-0.7..-0.3) * w
                } else {
                    rng.random_range(0.3..0.7) * w
                };
                out.push(segment(f.at(t, -w * 1.2), f.at(t, centre - gap * 0.5)));
                out.push(segment(f.at(t, centre + gap * 0.5), f.at(t, w * 1.2)));
                left = !left;
            }
        }
        WallKind::Roof => {
            let t = rng.random_range(0.4..0.6);
            let open_right = rng.random_bool(0.5);
            let s = if open_right { 1.0 } else { -1.0 };
            // The overhang reaches from one side to 20-30 units short of the other.
            let end = s * (w - rng.random_range(20.0..30.0));
            out.push(segment(f.at(t, -s * w * 1.2), f.at(t, end)));
            // A lip hanging down from its end.
            out.push(segment(f.at(t, end), f.at(t - 0.06, end)));
            let mut extra = Vec::new();
            scatter(f, 3, rng, &mut extra);
            out.extend(extra);
        }
    }
    out
}

/// Distance from `p` to the nearest obstacle's bare shape.
fn clearance(obstacles: &[planner::Obstacle], p: Vec2) -> f32 {
    obstacles
        .iter()
        .map(|o| o.distance_to_point(p))
        .fold(f32::INFINITY, f32::min)
}

/// Whether the segment `a`-`b` clears every obstacle's margin by `slack`.
fn hop_clear(obstacles: &[planner::Obstacle], a: Vec2, b: Vec2, slack: f32) -> bool {
    obstacles
        .iter()
        .all(|o| o.distance_to_segment(a, b) > MARGIN + slack)
}

/// A path through the free rock from the start to the finish (cells of 1.5 units at least
/// `MARGIN + 1.5` from every obstacle), pulled tight where the segments stay clear.
fn free_path(f: &Frame, obstacles: &[planner::Obstacle]) -> Option<Vec<Vec2>> {
    let cell = 1.5_f32;
    let size = f.hi - f.lo;
    let cols = (size.x / cell).ceil() as usize + 1;
    let rows = (size.y / cell).ceil() as usize + 1;
    let centre = |c: usize, r: usize| f.lo + Vec2::new(c as f32, r as f32) * cell;
    let index = |p: Vec2| {
        let q = ((p - f.lo) / cell).round();
        (
            (q.x.max(0.0) as usize).min(cols - 1),
            (q.y.max(0.0) as usize).min(rows - 1),
        )
    };
    let free: Vec<bool> = (0..rows * cols)
        .map(|i| {
            let p = centre(i % cols, i / cols);
            f.inside(p, 2.0) && clearance(obstacles, p) > MARGIN + 1.5
        })
        .collect();
    let (sc, sr) = index(f.start);
    let (gc, gr) = index(f.finish);
    let (s, g) = (sr * cols + sc, gr * cols + gc);
    // Breadth-first search on the 8-neighbour grid (the start and goal cells are free by
    // construction: no obstacle comes near them).
    let mut parent = vec![usize::MAX; rows * cols];
    let mut queue = std::collections::VecDeque::from([s]);
    parent[s] = s;
    while let Some(u) = queue.pop_front() {
        if u == g {
            break;
        }
        let (c, r) = ((u % cols) as i64, (u / cols) as i64);
        for (dc, dr) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (nc, nr) = (c + dc, r + dr);
            if nc < 0 || nr < 0 || nc >= cols as i64 || nr >= rows as i64 {
                continue;
            }
            let n = nr as usize * cols + nc as usize;
            if free[n] && parent[n] == usize::MAX {
                parent[n] = u;
                queue.push_back(n);
            }
        }
    }
    if parent[g] == usize::MAX {
        return None;
    }
    let mut cells = vec![g];
    let mut at = g;
    while at != s {
        at = parent[at];
        cells.push(at);
    }
    cells.reverse();
    let mut points: Vec<Vec2> = cells.iter().map(|&i| centre(i % cols, i / cols)).collect();
    points[0] = f.start;
    let last = points.len() - 1;
    points[last] = f.finish;
    // Pull tight: from each kept point, jump to the farthest point in clear sight.
    let mut tight = vec![points[0]];
    let mut i = 0;
    while i < last {
        let mut j = last;
        while j > i + 1 && !hop_clear(obstacles, points[i], points[j], 1.0) {
            j -= 1;
        }
        tight.push(points[j]);
        i = j;
    }
    Some(tight)
}

/// Holds along the path, each hop at most `0.95 * reach` and clear of every margin.
fn route_holds(
    path: &[Vec2],
    obstacles: &[planner::Obstacle],
    reach: f32,
    rng: &mut Pcg64,
) -> Vec<Vec2> {
    // Densify the path so that any hold can be placed on it.
    let mut dense = vec![path[0]];
    for w in path.windows(2) {
        let n = (w[0].distance(w[1]) / 0.5).ceil().max(1.0) as usize;
        for k in 1..=n {
            dense.push(w[0].lerp(w[1], k as f32 / n as f32));
        }
    }
    let mut holds = vec![dense[0]];
    let mut i = 0;
    let last = dense.len() - 1;
    while i < last {
        let want = rng.random_range(0.55..0.95) * reach;
        // The farthest point along the path within `want` and in clear sight.
        let mut best = i + 1;
        for j in i + 1..=last {
            let d = dense[i].distance(dense[j]);
            if d > want {
                break;
            }
            if hop_clear(obstacles, dense[i], dense[j], 0.05) {
                best = j;
            }
        }
        holds.push(dense[best]);
        i = best;
    }
    holds
}

/// Whether the holds of `wall` join its first climber's start to the finish by hops at most
/// `reach` long whose segments clear every obstacle's margin: a breadth-first search over
/// all pairs of holds, independent of the roadmap.
#[must_use]
pub fn solvable(wall: &Scenario, reach: f32) -> bool {
    let Ok(obstacles) = wall.planner_obstacles() else {
        return false;
    };
    let holds: Vec<Vec2> = wall.holds.iter().map(|h| v(h.pos)).collect();
    let Some(agent) = wall.agents.first() else {
        return false;
    };
    let Some(start) = holds
        .iter()
        .position(|h| h.distance(v(agent.start)) <= 1e-3)
    else {
        return false;
    };
    let Some(finish) = wall.holds.iter().position(|h| h.kind == HoldKind::Finish) else {
        return false;
    };
    let usable = |i: usize| wall.holds[i].kind != HoldKind::Slippery;
    let mut seen = vec![false; holds.len()];
    let mut queue = std::collections::VecDeque::from([start]);
    seen[start] = true;
    while let Some(u) = queue.pop_front() {
        if u == finish {
            return true;
        }
        for (w, &p) in holds.iter().enumerate() {
            if !seen[w]
                && usable(w)
                && p.distance(holds[u]) <= reach
                && obstacles.iter().all(|o| !o.blocks(holds[u], p))
            {
                seen[w] = true;
                queue.push_back(w);
            }
        }
    }
    false
}

/// A body for the wall's first climber, sized for `reach`: a four-limb climber whose
/// stride (7/8 of its arm's reach) is `reach`.
#[must_use]
pub fn default_climber(reach: f32, start: (f32, f32)) -> AgentSpec {
    let link = reach * 4.0 / 7.0;
    AgentSpec {
        name: "climber".into(),
        body: BodySpec::FourLimb {
            arm: vec![link, link],
            leg: vec![link, link],
            body: reach * 5.0 / 7.0,
            neck_offset: reach * 3.0 / 7.0,
            leg_offset: (reach * 3.0 / 14.0, reach * 6.0 / 14.0),
            limits: crate::JointRanges::default(),
        },
        solver: ik::Solver::JacobianTranspose,
        start,
        energy: 100.0,
        color: None,
        tuning: Tuning::default(),
    }
}

/// Generates a wall (see the module docs).
///
/// # Errors
/// [`AgentError::Invalid`] for a reach that is not finite and between 4 and 100, or (not
/// seen, but checked) a layout whose route could not be laid.
pub fn generate(params: &WallParams) -> Result<Scenario, AgentError> {
    if !(params.reach.is_finite() && (4.0..=100.0).contains(&params.reach)) {
        return Err(
            Invalid::new(Item::Generator, "must be a number from 4 to 100")
                .field("reach")
                .value(params.reach)
                .into(),
        );
    }
    // A layout whose obstacles shut the way is drawn again (with the next stream).
    for attempt in 0..32_u64 {
        let mut rng = Pcg64::seed_from_u64(
            params.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (attempt << 56)
                ^ (params.kind as u64) << 8
                ^ params.direction as u64,
        );
        if let Some(wall) = attempt_layout(params, &mut rng) {
            return Ok(wall);
        }
    }
    Err(invalid(
        Item::Generator,
        format!(
            "no solvable layout of a {} wall climbing {} for reach {}",
            params.kind.id(),
            params.direction.id(),
            params.reach
        ),
    ))
}

fn attempt_layout(params: &WallParams, rng: &mut Pcg64) -> Option<Scenario> {
    let reach = params.reach;
    let f = frame(params.kind, params.direction, rng);
    let specs = obstacles_of(params.kind, &f, rng);
    let obstacles: Vec<planner::Obstacle> = specs.iter().map(planner_obstacle).collect();
    let path = free_path(&f, &obstacles)?;
    let route = route_holds(&path, &obstacles, reach, rng);
    if route
        .windows(2)
        .any(|w| w[0].distance(w[1]) > reach || !hop_clear(&obstacles, w[0], w[1], 0.0))
    {
        return None;
    }
    let (spacing, keep) = match params.kind {
        WallKind::Dense => (4.5, 1.0),
        WallKind::Sparse => (GRID, 0.35),
        _ => (GRID, 1.0),
    };
    let mut holds: Vec<HoldSpec> = route
        .iter()
        .map(|p| HoldSpec {
            pos: (p.x, p.y),
            kind: HoldKind::Normal,
        })
        .collect();
    let last = holds.len() - 1;
    holds[last].kind = HoldKind::Finish;
    let mut y = f.lo.y + spacing * 0.5;
    while y < f.hi.y {
        let mut x = f.lo.x + spacing * 0.5;
        while x < f.hi.x {
            let p = Vec2::new(x, y)
                + Vec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)) * spacing;
            let kept = rng.random::<f32>() < keep;
            x += spacing;
            if !kept
                || !f.inside(p, 1.0)
                || clearance(&obstacles, p) <= MARGIN + 0.5
                || route.iter().any(|r| r.distance(p) < 2.5)
            {
                continue;
            }
            let kind = if params.kind == WallKind::Slippery && rng.random::<f32>() < 1.0 / 7.0 {
                HoldKind::Slippery
            } else {
                HoldKind::Normal
            };
            holds.push(HoldSpec {
                pos: (p.x, p.y),
                kind,
            });
        }
        y += spacing;
    }
    let start = (f.start.x, f.start.y);
    let wall = Scenario {
        version: FORMAT_VERSION,
        name: format!(
            "{}-{}-{}",
            params.kind.id(),
            params.direction.id(),
            params.seed
        ),
        description: format!(
            "Generated: a {} wall climbing {}, seed {}, solvable for hops up to {}.",
            params.kind.id(),
            params.direction.id(),
            params.seed,
            reach
        ),
        bounds: Bounds {
            min: (f.lo.x, f.lo.y),
            max: (f.hi.x, f.hi.y),
        },
        holds,
        obstacles: specs,
        roadmap: RoadmapSpec {
            samples: 0,
            min_spacing: 0.0,
            min_edge: 0.5,
            max_edge: reach,
            extra_edges: true,
            seed: params.seed,
        },
        slip_probability: 0.0,
        wind: WindSpec::default(),
        agents: vec![default_climber(reach, start)],
        exclusive_holds: true,
    };
    (wall.validate().is_ok() && solvable(&wall, reach)).then_some(wall)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_and_direction_gives_a_solvable_valid_wall() {
        for kind in WallKind::ALL {
            for direction in Direction::ALL {
                for seed in 1..=2 {
                    let p = WallParams {
                        kind,
                        direction,
                        seed,
                        reach: 14.0,
                    };
                    let wall = generate(&p).unwrap_or_else(|e| panic!("{p:?}: {e}"));
                    assert!(solvable(&wall, 14.0), "{p:?}");
                    assert!(wall.validate().is_ok(), "{p:?}");
                    if kind != WallKind::Open {
                        assert!(!wall.obstacles.is_empty(), "{p:?}");
                    }
                    // The same parameters, the same wall.
                    assert_eq!(generate(&p).ok(), Some(wall));
                }
            }
        }
    }

    #[test]
    fn the_solvability_check_sees_a_cut_wall() {
        let p = WallParams {
            kind: WallKind::Open,
            direction: Direction::Up,
            seed: 3,
            reach: 14.0,
        };
        let mut wall = generate(&p).unwrap();
        assert!(solvable(&wall, 14.0));
        assert!(!solvable(&wall, 1.0), "holds are more than a unit apart");
        // A barrier right across the wall, below the finish.
        let (lo, hi) = (wall.bounds.min, wall.bounds.max);
        wall.obstacles.push(ObstacleSpec::Segment {
            a: (lo.0 - 10.0, 20.0),
            b: (hi.0 + 10.0, 20.0),
            margin: MARGIN,
        });
        assert!(!solvable(&wall, 14.0));
    }

    #[test]
    fn directions_put_the_finish_where_they_say() {
        for (direction, check) in [
            (
                Direction::Up,
                (|s: Vec2, f: Vec2| f.y > s.y + 50.0) as fn(Vec2, Vec2) -> bool,
            ),
            (Direction::Down, |s, f| f.y < s.y - 50.0),
            (Direction::Left, |s, f| f.x < s.x - 50.0),
            (Direction::Right, |s, f| f.x > s.x + 50.0),
            (Direction::Diagonal, |s, f| {
                (f.x - s.x).abs() > 40.0 && (f.y - s.y).abs() > 40.0
            }),
        ] {
            let wall = generate(&WallParams {
                kind: WallKind::Cluttered,
                direction,
                seed: 5,
                reach: 14.0,
            })
            .unwrap();
            let start = v(wall.agents[0].start);
            let finish = wall
                .holds
                .iter()
                .find(|h| h.kind == HoldKind::Finish)
                .map(|h| v(h.pos))
                .unwrap();
            assert!(check(start, finish), "{direction:?}: {start} -> {finish}");
        }
    }

    #[test]
    fn bad_reaches_are_refused() {
        for reach in [f32::NAN, 0.0, 2.0, 1e9] {
            assert!(
                generate(&WallParams {
                    kind: WallKind::Open,
                    direction: Direction::Up,
                    seed: 1,
                    reach
                })
                .is_err()
            );
        }
    }
}
