//! Pose quality: how human a two-arm or four-limb climber looks, tick by tick.
//!
//! A [`PoseMeter`] watches a [`World`] after each tick and counts, for every climber with
//! arms (two-arm and four-limb bodies), the ticks in which its pose breaks one of the rules
//! a climber's eye checks:
//!
//! - **crossing**: a link of one limb crosses a link of another, or the torso (limbs that
//!   share a base, the arms on the neck and the legs on the hips, may touch there). A
//!   tick of a deliberate cross-through ([`crate::AgentStats::cross_throughs`]: the
//!   moving hand reaching past the staying one, in front of the body, where no hop
//!   uncrossed could be made) in which only the arms cross each other or the torso is
//!   counted apart, as **cross-through**;
//! - **bent inwards**: an elbow or knee lies on the midline side of the line from its
//!   shoulder or hip to its hand or foot, by more than [`STRAIGHT`] of the limb's reach (a
//!   nearly straight limb bends neither way), and either past the midline or nearer it than
//!   that line is at the joint's own height: an elbow dropped below an arm held out
//!   sideways, or a knee raised above a foot stepped out high, points down or up, not across
//!   the body;
//! - **hands together**: both hands on one hold, or within [`TOGETHER`] of each other,
//!   the start and finish holds aside (climbers match there);
//! - **foot above the hips**: a foot higher than the hips along the body's axis;
//!
//! and measures how the joints move: the largest distance any joint (neck, hips, every
//! joint and free end) moves in one tick, and the RMS jerk (the third difference of each
//! joint's position over three ticks, per second cubed). Ticks after a climber finished or
//! stopped are not counted. The midline is the line through the neck and hips (straight up
//! through the neck for a two-arm body); the left is towards -X when the body is upright.
//!
//! ```
//! use agents::{Scenario, World, pose::PoseMeter};
//! let text = std::fs::read_to_string(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../assets/walls/two-arm.ron"
//! ))?;
//! let mut world = World::new(Scenario::from_ron(&text, "two-arm.ron")?, 1)?;
//! let mut meter = PoseMeter::new(&world);
//! for _ in 0..120 {
//!     world.tick();
//!     meter.observe(&world);
//! }
//! let stats = meter.stats(0).expect("a two-arm climber is measured");
//! assert_eq!(stats.ticks, 120);
//! assert!(stats.max_joint_step < 3.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use glam::Vec2;

use crate::body::Body;
use crate::gait::LimbRole;
use crate::{Grip, TICK, World};

/// How far off the line from its base to its free end a middle joint may lie, as a
/// fraction of the limb's reach, and count as straight rather than bent either way.
pub const STRAIGHT: f32 = 0.05;

/// Hands nearer than this count as on one spot.
pub const TOGETHER: f32 = 0.5;

/// The pose figures of one climber over the ticks a [`PoseMeter`] watched.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseStats {
    /// Ticks counted (while the climber climbed).
    pub ticks: u32,
    /// Ticks with two limbs' links crossing, or a limb crossing the torso (deliberate
    /// cross-throughs aside).
    pub crossing: u32,
    /// Ticks in a deliberate cross-through ([`crate::AgentStats::cross_throughs`]): the
    /// moving arm across the staying arm or the torso and nothing else crossing, counted
    /// here and not in [`crossing`](Self::crossing).
    pub cross_through: u32,
    /// Ticks with an elbow or knee bent towards the midline.
    pub inward: u32,
    /// Ticks with both hands on one spot, the start and finish holds aside.
    pub hands_together: u32,
    /// Ticks with a foot above the hips.
    pub foot_above_hips: u32,
    /// The largest distance a joint moved in one tick.
    pub max_joint_step: f32,
    /// Ticks in which some joint moved more than 3 units.
    pub jumps: u32,
    /// Root mean square of every joint's jerk (units per second cubed).
    pub rms_jerk: f32,
    /// Ticks in which some limb moved beyond its human joint ranges, on a hop the rock
    /// left no other way to make ([`crate::AgentStats::relaxed_hops`]); counted in the
    /// figures above too.
    pub relaxed: u32,
}

impl PoseStats {
    /// `count` as a fraction of the ticks counted (0 before any).
    #[must_use]
    pub fn fraction(&self, count: u32) -> f32 {
        if self.ticks == 0 {
            0.0
        } else {
            count as f32 / self.ticks as f32
        }
    }
}

/// What a [`PoseMeter`] keeps per climber.
#[derive(Debug, Clone, Default)]
struct Track {
    stats: PoseStats,
    /// The joints of the last three ticks, newest last.
    history: Vec<Vec<Vec2>>,
    jerk_sum: f64,
    jerk_count: u64,
}

/// Watches the climbers of a world tick by tick (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct PoseMeter {
    /// One per climber; `None` for serial bodies (no arms, no midline).
    tracks: Vec<Option<Track>>,
    /// Each climber's start hold, where matching hands do not count.
    starts: Vec<Vec2>,
}

impl PoseMeter {
    /// A meter for the climbers of `world`.
    #[must_use]
    pub fn new(world: &World) -> Self {
        let tracks = world
            .agents()
            .iter()
            .map(|a| (a.body().limbs.len() >= 2).then(Track::default))
            .collect();
        let starts = world
            .agents()
            .iter()
            .map(|a| Vec2::new(a.spec().start.0, a.spec().start.1))
            .collect();
        Self { tracks, starts }
    }

    /// Counts this tick's poses.
    pub fn observe(&mut self, world: &World) {
        let finish = world.roadmap().position(world.finish());
        for (i, agent) in world.agents().iter().enumerate() {
            let Some(track) = self.tracks.get_mut(i).and_then(Option::as_mut) else {
                continue;
            };
            if agent.is_over() {
                continue;
            }
            let body = agent.body();
            let roles = agent.spec().body.roles();
            let s = &mut track.stats;
            s.ticks += 1;
            let crossings = body_crossings(body);
            if crossings != 0 {
                if crossings & !agent.cross_through == 0 {
                    s.cross_through += 1;
                } else {
                    s.crossing += 1;
                }
            }
            s.relaxed += u32::from(body.is_relaxed());
            s.inward += u32::from(bent_inwards(body, roles));
            let hand = |k: usize| match body.limbs[k].grip {
                Some(Grip::Hold(h)) => world.roadmap().position(h),
                _ => None,
            };
            if let (Some(a), Some(b)) = (hand(0), hand(1)) {
                let at_end = |p: Vec2| {
                    p.distance(self.starts[i]) < 1e-3
                        || finish.is_some_and(|f| p.distance(f) < 1e-3)
                };
                if a.distance(b) < TOGETHER && !at_end(a) && !at_end(b) {
                    s.hands_together += 1;
                }
            }
            let up = axis(body);
            let feet_high = roles
                .iter()
                .zip(&body.limbs)
                .any(|(r, l)| r.is_leg() && (l.chain.end_effector() - body.tail).dot(up) > 0.0);
            s.foot_above_hips += u32::from(feet_high);
            let joints = joints(body);
            if let Some(last) = track.history.last()
                && last.len() == joints.len()
            {
                let step = last
                    .iter()
                    .zip(&joints)
                    .map(|(a, b)| a.distance(*b))
                    .fold(0.0, f32::max);
                s.max_joint_step = s.max_joint_step.max(step);
                s.jumps += u32::from(step > 3.0);
            }
            track.history.push(joints);
            if track.history.len() > 4 {
                track.history.remove(0);
            }
            if let [a, b, c, d] = track.history.as_slice()
                && [a, b, c].iter().all(|h| h.len() == d.len())
            {
                let per_s3 = f64::from(TICK).powi(-3);
                for k in 0..d.len() {
                    let j = d[k] - 3.0 * c[k] + 3.0 * b[k] - a[k];
                    track.jerk_sum += f64::from(j.length_squared()) * per_s3 * per_s3;
                    track.jerk_count += 1;
                }
                s.rms_jerk = (track.jerk_sum / track.jerk_count as f64).sqrt() as f32;
            }
        }
    }

    /// The figures of climber `index`; `None` for a serial body or no such climber.
    #[must_use]
    pub fn stats(&self, index: usize) -> Option<PoseStats> {
        self.tracks.get(index)?.as_ref().map(|t| t.stats)
    }
}

/// The body's axis, from the hips up through the neck (straight up without hips).
fn axis(body: &Body) -> Vec2 {
    (body.neck - body.tail).try_normalize().unwrap_or(Vec2::Y)
}

/// Every point of the body that moves: neck, hips, and every joint and free end.
fn joints(body: &Body) -> Vec<Vec2> {
    let mut out = vec![body.neck, body.tail];
    for l in &body.limbs {
        out.extend(l.chain.joint_positions().into_iter().skip(1));
    }
    out
}

/// Whether two segments cross at a point inside both (touching at an end, or lying on one
/// line, does not count).
pub(crate) fn cross(p1: Vec2, q1: Vec2, p2: Vec2, q2: Vec2) -> bool {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let denom = d1.perp_dot(d2);
    let scale = d1.length() * d2.length();
    if denom.abs() <= 1e-6 * scale {
        return false;
    }
    let t = (p2 - p1).perp_dot(d2) / denom;
    let u = (p2 - p1).perp_dot(d1) / denom;
    let eps = 1e-3;
    t > eps && t < 1.0 - eps && u > eps && u < 1.0 - eps
}

/// The pairs of the body's parts that cross, as bits (see [`crossing_pairs`]).
pub(crate) fn body_crossings(body: &Body) -> u64 {
    let limbs: Vec<Vec<Vec2>> = body
        .limbs
        .iter()
        .map(|l| l.chain.joint_positions())
        .collect();
    let torso = (body.tail.distance(body.neck) > 0.0).then_some((body.neck, body.tail));
    crossing_pairs(&limbs, torso)
}

/// The bit [`crossing_pairs`] sets when limb `a` crosses limb `b`.
pub(crate) fn pair_bit(a: usize, b: usize) -> u64 {
    let (a, b) = (a.min(b), a.max(b));
    1 << (a.min(7) * 8 + b.min(6))
}

/// The bit [`crossing_pairs`] sets when limb `a` crosses the torso.
pub(crate) fn torso_bit(a: usize) -> u64 {
    1 << (a.min(7) * 8 + 7)
}

/// Which limbs (each a polyline from its base) cross each other or the torso (`None` for a
/// body without one): [`pair_bit`] for each two limbs that cross, [`torso_bit`] for each
/// limb that crosses the torso. Bodies have at most four limbs; any beyond the seventh
/// share the seventh's bits.
pub(crate) fn crossing_pairs(limbs: &[Vec<Vec2>], torso: Option<(Vec2, Vec2)>) -> u64 {
    let mut bits = 0;
    for (a, la) in limbs.iter().enumerate() {
        for w in la.windows(2) {
            if torso.is_some_and(|(n, t)| cross(w[0], w[1], n, t)) {
                bits |= torso_bit(a);
            }
            for (b, lb) in limbs.iter().enumerate().skip(a + 1) {
                if lb.windows(2).any(|v| cross(w[0], w[1], v[0], v[1])) {
                    bits |= pair_bit(a, b);
                }
            }
        }
    }
    bits
}

/// Whether two limbs (each a polyline from its base) cross each other, or one crosses the
/// torso (`None` for a body without one).
pub(crate) fn limbs_cross(limbs: &[Vec<Vec2>], torso: Option<(Vec2, Vec2)>) -> bool {
    for (a, la) in limbs.iter().enumerate() {
        for w in la.windows(2) {
            if torso.is_some_and(|(n, t)| cross(w[0], w[1], n, t)) {
                return true;
            }
            for lb in &limbs[a + 1..] {
                if lb.windows(2).any(|v| cross(w[0], w[1], v[0], v[1])) {
                    return true;
                }
            }
        }
    }
    false
}

/// Whether an elbow or knee lies on the midline side of its limb's base-to-end line: off
/// the line towards the midline (square to it) by more than the tolerance, and either past
/// the midline through the limb's base or nearer the midline than the line is at the
/// joint's height. A joint above or below the whole line, on its own side, bends the limb
/// up or down, not across the body.
fn bent_inwards(body: &Body, roles: &[LimbRole]) -> bool {
    let up = axis(body);
    let right = Vec2::new(up.y, -up.x);
    body.limbs.iter().zip(roles).any(|(l, role)| {
        let side = match role {
            LimbRole::Arm(s) | LimbRole::Leg(s) => s.sign(),
            LimbRole::Chain => return false,
        };
        let p = l.chain.joint_positions();
        let (base, end) = (p[0], p[p.len() - 1]);
        let chord = end - base;
        let len_sq = chord.length_squared();
        let tolerance = STRAIGHT * l.chain.reach();
        p[1..p.len() - 1].iter().any(|&j| {
            let t = if len_sq > 0.0 {
                ((j - base).dot(chord) / len_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let off = j - (base + chord * t);
            if off.dot(right) * side >= -tolerance {
                return false;
            }
            // Past the midline through its own base: across the body, at any height.
            if (j - base).dot(right) * side < -tolerance {
                return true;
            }
            let (hb, he, hj) = (base.dot(up), end.dot(up), j.dot(up));
            if (hj - hb) * (hj - he) >= 0.0 {
                return false;
            }
            let level = base + chord * ((hj - hb) / (he - hb));
            (j - level).dot(right) * side < -tolerance
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Limb;
    use ik::Chain;

    fn limb(base: Vec2, points: &[Vec2]) -> Limb {
        // A two-link chain through the given elbow and end.
        let (e, h) = (points[0], points[1]);
        let a0 = (e - base).to_angle();
        let a1 = ik::wrap_angle((h - e).to_angle() - a0);
        let chain = Chain::new(base, &[base.distance(e), e.distance(h)], &[a0, a1]).unwrap();
        Limb {
            chain,
            grip: None,
            anatomy: vec![None; 2],
        }
    }

    fn frog() -> Body {
        let neck = Vec2::new(0.0, 0.0);
        let tail = Vec2::new(0.0, -10.0);
        Body {
            limbs: vec![
                limb(neck, &[Vec2::new(-6.0, 4.0), Vec2::new(-4.0, 12.0)]),
                limb(neck, &[Vec2::new(6.0, 4.0), Vec2::new(4.0, 12.0)]),
                limb(tail, &[Vec2::new(-7.0, -14.0), Vec2::new(-4.0, -20.0)]),
                limb(tail, &[Vec2::new(7.0, -14.0), Vec2::new(4.0, -20.0)]),
            ],
            neck,
            tail,
        }
    }

    const ROLES: [LimbRole; 4] = [
        LimbRole::Arm(crate::Side::Left),
        LimbRole::Arm(crate::Side::Right),
        LimbRole::Leg(crate::Side::Left),
        LimbRole::Leg(crate::Side::Right),
    ];

    #[test]
    fn a_frog_stance_neither_crosses_nor_bends_inwards() {
        let body = frog();
        assert_eq!(body_crossings(&body), 0);
        assert!(!bent_inwards(&body, &ROLES));
    }

    #[test]
    fn knees_pointing_across_the_body_cross_and_bend_inwards() {
        let mut body = frog();
        let tail = body.tail;
        body.limbs[2] = limb(tail, &[Vec2::new(4.0, -17.0), Vec2::new(-5.0, -13.0)]);
        assert!(bent_inwards(&body, &ROLES));
        body.limbs[3] = limb(tail, &[Vec2::new(-4.0, -17.0), Vec2::new(5.0, -13.0)]);
        // The two legs cross each other, and nothing else crosses.
        assert_eq!(body_crossings(&body), pair_bit(2, 3));
        assert_eq!(pair_bit(3, 2), pair_bit(2, 3));
    }

    #[test]
    fn an_elbow_dropped_below_an_arm_held_out_sideways_is_not_bent_inwards() {
        // The left hand out at shoulder height on a side-pull, the elbow hanging below the
        // arm on the left: the arm bends down, not across the body. Square to the slightly
        // falling arm the elbow lies a little towards the midline, which alone would count.
        let mut body = frog();
        let neck = body.neck;
        body.limbs[0] = limb(neck, &[Vec2::new(-5.4, -6.1), Vec2::new(-10.3, -1.6)]);
        assert!(!bent_inwards(&body, &ROLES));
        // The same arm with its elbow past the neck, or beside the hand's line at its own
        // height on the midline side, bends inwards.
        body.limbs[0] = limb(neck, &[Vec2::new(2.0, -6.0), Vec2::new(-10.3, -1.6)]);
        assert!(bent_inwards(&body, &ROLES));
        body.limbs[0] = limb(neck, &[Vec2::new(-1.0, 6.0), Vec2::new(-8.0, 12.0)]);
        assert!(bent_inwards(&body, &ROLES));
    }

    #[test]
    fn an_arm_across_the_torso_crosses_it() {
        let mut body = frog();
        let neck = body.neck;
        body.limbs[0] = limb(neck, &[Vec2::new(-3.0, -5.0), Vec2::new(4.0, -8.0)]);
        let bits = body_crossings(&body);
        assert_ne!(bits & torso_bit(0), 0, "{bits:#x}");
        // Every bit a distinct pair: no two pairs of four limbs and a torso share one.
        let mut all: Vec<u64> = (0..4)
            .flat_map(|a| (a + 1..4).map(move |b| pair_bit(a, b)))
            .chain((0..4).map(torso_bit))
            .collect();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 10);
    }

    #[test]
    fn a_deliberate_cross_through_is_flagged_counted_apart_and_crosses_only_the_arms() {
        use crate::suite::{bodies, wall_params, with_body};
        // A generated sparse down-climb on which the four-limb climber reaches past its
        // staying hand three times.
        let wall = crate::generate::generate(&wall_params(11, 14.0)).unwrap();
        let four = bodies(14.0)
            .into_iter()
            .find(|b| b.name == "four-limb")
            .unwrap();
        let mut world = World::new(with_body(&wall, &four), 1).unwrap();
        let mut meter = PoseMeter::new(&world);
        let arms = pair_bit(0, 1) | torso_bit(0) | torso_bit(1);
        let (mut through, mut crossing) = (0, 0);
        while !world.is_over() && world.time() < 600.0 {
            world.tick();
            meter.observe(&world);
            let a = &world.agents()[0];
            if a.is_over() {
                continue;
            }
            // A cross-through lets the arms cross each other and the torso, never a leg.
            assert_eq!(a.cross_through & !arms, 0, "{:#x}", a.cross_through);
            let bits = body_crossings(a.body());
            if bits != 0 && bits & !a.cross_through == 0 {
                through += 1;
            } else if bits != 0 {
                crossing += 1;
            }
        }
        let a = &world.agents()[0];
        assert!(a.finished());
        assert!(a.stats().cross_throughs > 0, "{:?}", a.stats());
        let p = meter.stats(0).unwrap();
        assert!(through > 0);
        assert_eq!((p.cross_through, p.crossing), (through, crossing));
    }

    #[test]
    fn segments_sharing_an_end_do_not_cross() {
        let o = Vec2::ZERO;
        assert!(!cross(o, Vec2::X, o, Vec2::Y));
        assert!(cross(-Vec2::X, Vec2::X, -Vec2::Y, Vec2::Y));
        assert!(!cross(o, Vec2::X, Vec2::new(2.0, 0.0), Vec2::new(3.0, 0.0)));
    }
}
