//! Obstacles (segments and circles) inflated by a margin, with a uniform-grid broad phase.
//!
//! A margin stands for the agent's extent: a milestone is rejected when it lies within the
//! margin of an obstacle, and an edge when any point of it does. The exact tests are
//! segment-to-segment and segment-to-point distances (Ericson, *Real-Time Collision
//! Detection*, 2005, §5.1.9), so an edge lying wholly inside a circle is caught, which the
//! original's ray test missed, and margins apply to edges as well as points.
//!
//! The broad phase buckets each obstacle's inflated bounding box into a uniform grid;
//! a query tests only the obstacles in the cells its own bounding box touches.

use glam::Vec2;

use crate::PlannerError;
use crate::grid::Grid;

/// An obstacle's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Shape {
    /// A line segment from `a` to `b`.
    Segment {
        /// One end.
        a: Vec2,
        /// The other end.
        b: Vec2,
    },
    /// A solid disc.
    Circle {
        /// Its centre.
        center: Vec2,
        /// Its radius (> 0).
        radius: f32,
    },
}

/// A shape inflated by a margin (the agent's extent).
///
/// ```
/// use planner::Obstacle;
/// use glam::Vec2;
/// let wall = Obstacle::segment(Vec2::new(0.0, -10.0), Vec2::new(0.0, 10.0), 2.0).unwrap();
/// assert!(wall.contains(Vec2::new(1.5, 0.0)));
/// assert!(!wall.contains(Vec2::new(2.5, 0.0)));
/// // An edge crossing the wall is blocked; one passing 3 units away is not.
/// assert!(wall.blocks(Vec2::new(-5.0, 0.0), Vec2::new(5.0, 0.0)));
/// assert!(!wall.blocks(Vec2::new(3.0, -5.0), Vec2::new(3.0, 5.0)));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Obstacle {
    /// The bare shape.
    pub shape: Shape,
    /// How far around the shape is also forbidden (>= 0).
    pub margin: f32,
}

fn check_margin(margin: f32) -> Result<(), PlannerError> {
    if margin.is_finite() && margin >= 0.0 {
        Ok(())
    } else {
        Err(PlannerError::NegativeMargin { margin })
    }
}

impl Obstacle {
    /// A segment from `a` to `b` (a point when they coincide) inflated by `margin`.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`] or [`PlannerError::NegativeMargin`].
    pub fn segment(a: Vec2, b: Vec2, margin: f32) -> Result<Self, PlannerError> {
        let o = Self {
            shape: Shape::Segment { a, b },
            margin,
        };
        o.validate()?;
        Ok(o)
    }

    /// A disc of `radius` around `center`, inflated by `margin`.
    ///
    /// # Errors
    /// [`PlannerError::NonFinite`], [`PlannerError::InvalidRadius`] or
    /// [`PlannerError::NegativeMargin`].
    pub fn circle(center: Vec2, radius: f32, margin: f32) -> Result<Self, PlannerError> {
        let o = Self {
            shape: Shape::Circle { center, radius },
            margin,
        };
        o.validate()?;
        Ok(o)
    }

    /// Checks the fields (for obstacles built with a struct literal or loaded from a file).
    ///
    /// # Errors
    /// As the constructors.
    pub fn validate(&self) -> Result<(), PlannerError> {
        match self.shape {
            Shape::Segment { a, b } => {
                crate::error::check_point("segment end", a)?;
                crate::error::check_point("segment end", b)?;
            }
            Shape::Circle { center, radius } => {
                crate::error::check_point("circle centre", center)?;
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(PlannerError::InvalidRadius { radius });
                }
            }
        }
        check_margin(self.margin)
    }

    /// Distance from `p` to the bare shape (0 inside a circle).
    #[must_use]
    pub fn distance_to_point(&self, p: Vec2) -> f32 {
        match self.shape {
            Shape::Segment { a, b } => point_segment_distance(p, a, b),
            Shape::Circle { center, radius } => (p.distance(center) - radius).max(0.0),
        }
    }

    /// Distance from the segment `p`-`q` to the bare shape (0 when they touch or overlap).
    #[must_use]
    pub fn distance_to_segment(&self, p: Vec2, q: Vec2) -> f32 {
        match self.shape {
            Shape::Segment { a, b } => segment_segment_distance(p, q, a, b),
            Shape::Circle { center, radius } => {
                (point_segment_distance(center, p, q) - radius).max(0.0)
            }
        }
    }

    /// Whether `p` lies within the margin of the shape (or inside it).
    #[inline]
    #[must_use]
    pub fn contains(&self, p: Vec2) -> bool {
        self.distance_to_point(p) <= self.margin
    }

    /// Whether any point of the segment `p`-`q` lies within the margin of the shape.
    #[inline]
    #[must_use]
    pub fn blocks(&self, p: Vec2, q: Vec2) -> bool {
        self.distance_to_segment(p, q) <= self.margin
    }

    /// The inflated shape's axis-aligned bounding box, `(min, max)`.
    #[must_use]
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let (lo, hi) = match self.shape {
            Shape::Segment { a, b } => (a.min(b), a.max(b)),
            Shape::Circle { center, radius } => {
                (center - Vec2::splat(radius), center + Vec2::splat(radius))
            }
        };
        (lo - Vec2::splat(self.margin), hi + Vec2::splat(self.margin))
    }
}

/// Distance from `p` to the segment `a`-`b`.
#[must_use]
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let len_sq = ab.length_squared();
    let t = if len_sq > 0.0 {
        ((p - a).dot(ab) / len_sq).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Whether the segments `p1`-`q1` and `p2`-`q2` cross or touch.
fn segments_intersect(p1: Vec2, q1: Vec2, p2: Vec2, q2: Vec2) -> bool {
    let d1 = (q1 - p1).perp_dot(p2 - p1);
    let d2 = (q1 - p1).perp_dot(q2 - p1);
    let d3 = (q2 - p2).perp_dot(p1 - p2);
    let d4 = (q2 - p2).perp_dot(q1 - p2);
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

/// Distance between the segments `p1`-`q1` and `p2`-`q2` (0 when they cross).
#[must_use]
pub fn segment_segment_distance(p1: Vec2, q1: Vec2, p2: Vec2, q2: Vec2) -> f32 {
    if segments_intersect(p1, q1, p2, q2) {
        return 0.0;
    }
    // Without a proper crossing, the closest pair includes an endpoint of one segment.
    point_segment_distance(p1, p2, q2)
        .min(point_segment_distance(q1, p2, q2))
        .min(point_segment_distance(p2, p1, q1))
        .min(point_segment_distance(q2, p1, q1))
}

/// A set of obstacles with a uniform-grid broad phase.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    list: Vec<Obstacle>,
    /// Each obstacle's inflated box, `(min, max)`.
    boxes: Vec<(Vec2, Vec2)>,
    /// The broad phase: each obstacle in the cells its box touches.
    grid: Grid<u32>,
    /// Obstacles whose boxes are too large for the grid: tested by every query.
    everywhere: Vec<u32>,
}

impl PartialEq for Obstacles {
    fn eq(&self, other: &Self) -> bool {
        self.list == other.list
    }
}

impl Obstacles {
    /// A set of obstacles, each validated.
    ///
    /// # Errors
    /// The first invalid obstacle's error.
    pub fn new(list: Vec<Obstacle>) -> Result<Self, PlannerError> {
        for o in &list {
            o.validate()?;
        }
        let mut set = Self {
            list,
            boxes: Vec::new(),
            grid: Grid::default(),
            everywhere: Vec::new(),
        };
        set.rebuild_grid();
        Ok(set)
    }

    /// The obstacles, in order.
    #[must_use]
    pub fn as_slice(&self) -> &[Obstacle] {
        &self.list
    }

    /// Number of obstacles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    pub(crate) fn push(&mut self, o: Obstacle) -> Result<usize, PlannerError> {
        o.validate()?;
        self.list.push(o);
        self.rebuild_grid();
        Ok(self.list.len() - 1)
    }

    pub(crate) fn remove(&mut self, index: usize) -> Result<Obstacle, PlannerError> {
        if index >= self.list.len() {
            return Err(PlannerError::UnknownObstacle {
                index,
                count: self.list.len(),
            });
        }
        let o = self.list.remove(index);
        self.rebuild_grid();
        Ok(o)
    }

    pub(crate) fn replace(&mut self, index: usize, o: Obstacle) -> Result<Obstacle, PlannerError> {
        o.validate()?;
        let count = self.list.len();
        let slot = self
            .list
            .get_mut(index)
            .ok_or(PlannerError::UnknownObstacle { index, count })?;
        let old = std::mem::replace(slot, o);
        self.rebuild_grid();
        Ok(old)
    }

    fn rebuild_grid(&mut self) {
        self.boxes = self.list.iter().map(Obstacle::bounds).collect();
        self.everywhere.clear();
        if self.list.is_empty() {
            self.grid = Grid::default();
            return;
        }
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let mut mean_extent = 0.0;
        for &(a, b) in &self.boxes {
            lo = lo.min(a);
            hi = hi.max(b);
            mean_extent += (b - a).max_element();
        }
        mean_extent /= self.list.len() as f32;
        let span = (hi - lo).max(Vec2::splat(1e-3));
        // Cells about the size of a typical obstacle, at most ~64k of them (and at most 64k
        // along either side): the area in f64, so far-flung obstacles cannot overflow it.
        let (sx, sy) = (f64::from(span.x), f64::from(span.y));
        let min_cell = (sx * sy / 65_536.0).sqrt().max(sx.max(sy) / 65_536.0) as f32;
        let cell = mean_extent.max(min_cell).max(1e-3);
        let mut grid = Grid::new(lo, span, cell);
        for (i, &(a, b)) in self.boxes.iter().enumerate() {
            if grid.cells_touched(a, b) > 256 {
                self.everywhere.push(i as u32);
            } else {
                grid.insert_box(i as u32, a, b);
            }
        }
        self.grid = grid;
    }

    /// Calls `f` with the index of every obstacle whose inflated box touches the box
    /// `lo`..`hi`, each at most once, until `f` returns `true`; returns whether it did.
    fn any_near(&self, lo: Vec2, hi: Vec2, mut f: impl FnMut(usize) -> bool) -> bool {
        if self.list.is_empty() {
            return false;
        }
        let overlaps = |i: usize| {
            let (a, b) = self.boxes[i];
            a.x <= hi.x && a.y <= hi.y && b.x >= lo.x && b.y >= lo.y
        };
        for &i in &self.everywhere {
            if overlaps(i as usize) && f(i as usize) {
                return true;
            }
        }
        let g = &self.grid;
        let (c0, r0) = g.cell_of(lo);
        let end = g.cell_of(hi);
        let single = (c0, r0) == end;
        g.any_cell_between((c0, r0), end, |(c, r), items| {
            for &i in items {
                let i = i as usize;
                if !overlaps(i) {
                    continue;
                }
                // Visit an obstacle only from the first cell of the query it occupies.
                if !single {
                    let (oc, or) = g.cell_of(self.boxes[i].0);
                    if (oc.max(c0), or.max(r0)) != (c, r) {
                        continue;
                    }
                }
                if f(i) {
                    return true;
                }
            }
            false
        })
    }

    /// The first obstacle (by index) whose inflated shape contains `p`.
    #[must_use]
    pub fn containing(&self, p: Vec2) -> Option<usize> {
        let mut found = None;
        self.any_near(p, p, |i| {
            if self.list[i].contains(p) && found.is_none_or(|f| i < f) {
                found = Some(i);
            }
            false
        });
        found
    }

    /// How far `p` is from the nearest inflated obstacle, up to `cap` (or the broad
    /// phase's cell size, whichever is less, so that the query stays within a few cells):
    /// the cap when none is nearer, zero or less inside one. Distances are 1-Lipschitz, so
    /// a segment `p`-`q` with `clearance(p) + clearance(q) > |p - q|` is clear of every
    /// obstacle: the roadmap build uses this to skip most exact edge tests.
    #[must_use]
    pub(crate) fn clearance(&self, p: Vec2, cap: f32) -> f32 {
        let cap = if self.list.is_empty() {
            cap
        } else {
            cap.min(self.grid.cell_size())
        };
        let mut best = cap;
        let reach = Vec2::splat(cap);
        self.any_near(p - reach, p + reach, |i| {
            let o = &self.list[i];
            best = best.min(o.distance_to_point(p) - o.margin);
            false
        });
        best
    }

    /// Whether the segment `p`-`q` comes within the margin of any obstacle.
    #[must_use]
    pub fn blocks(&self, p: Vec2, q: Vec2) -> bool {
        self.any_near(p.min(q), p.max(q), |i| self.list[i].blocks(p, q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_flung_obstacles_keep_the_grid_small() {
        // One wrong exponent in a wall file once asked for 51.5 GB of grid cells.
        for far in [1e13_f32, 1e30, 3e38] {
            let obs = Obstacles::new(vec![
                Obstacle::circle(Vec2::new(50.0, 0.0), 1.0, 0.0).unwrap(),
                Obstacle::circle(Vec2::new(0.0, far), 1.0, 0.0).unwrap(),
            ])
            .unwrap();
            assert!(
                obs.grid.cell_count() <= 4 * 65_536,
                "{far}: {}",
                obs.grid.cell_count()
            );
            assert_eq!(obs.containing(Vec2::new(50.0, 0.5)), Some(0));
            assert_eq!(obs.containing(Vec2::new(0.0, 0.0)), None);
            assert!(obs.blocks(Vec2::new(40.0, 0.0), Vec2::new(60.0, 0.0)));
        }
    }

    #[test]
    fn segment_inside_circle_is_blocked() {
        // The original's circle test missed this: both ends inside, no boundary crossing.
        let c = Obstacle::circle(Vec2::ZERO, 5.0, 0.0).unwrap();
        assert!(c.blocks(Vec2::new(-1.0, 0.0), Vec2::new(1.0, 0.0)));
    }

    #[test]
    fn margin_applies_to_edges_not_only_points() {
        let s = Obstacle::segment(Vec2::new(0.0, 0.0), Vec2::new(0.0, 10.0), 1.0).unwrap();
        // Both ends are 1.5 from the wall's ends' line, but the edge passes 0.5 from its top.
        assert!(!s.contains(Vec2::new(-3.0, 10.5)) && !s.contains(Vec2::new(3.0, 10.5)));
        assert!(s.blocks(Vec2::new(-3.0, 10.5), Vec2::new(3.0, 10.5)));
        assert!(!s.blocks(Vec2::new(-3.0, 11.5), Vec2::new(3.0, 11.5)));
    }

    #[test]
    fn broad_phase_agrees_with_brute_force() {
        let mut list = Vec::new();
        for i in 0..40 {
            let x = (i * 37 % 100) as f32 - 50.0;
            let y = (i * 53 % 100) as f32 - 50.0;
            list.push(if i % 2 == 0 {
                Obstacle::segment(Vec2::new(x, y), Vec2::new(x + 7.0, y - 3.0), 1.0).unwrap()
            } else {
                Obstacle::circle(Vec2::new(x, y), 2.0, 0.5).unwrap()
            });
        }
        // One huge obstacle, to exercise the "everywhere" list.
        list.push(Obstacle::segment(Vec2::new(-60.0, -60.0), Vec2::new(60.0, 60.0), 0.1).unwrap());
        let set = Obstacles::new(list.clone()).unwrap();
        for i in 0..2000 {
            let p = Vec2::new(
                (i * 7919 % 1200) as f32 / 10.0 - 60.0,
                (i * 104_729 % 1200) as f32 / 10.0 - 60.0,
            );
            let q = p + Vec2::new(((i % 11) as f32) - 5.0, ((i % 7) as f32) - 3.0);
            let brute = list.iter().any(|o| o.blocks(p, q));
            assert_eq!(set.blocks(p, q), brute, "{p} {q}");
            let brute_point = list.iter().position(|o| o.contains(p));
            assert_eq!(set.containing(p), brute_point);
        }
    }
}
