//! Bodies: the limbs of a climber, and what each body kind's parts are.

use std::f32::consts::{FRAC_PI_2, PI};

use glam::Vec2;
use ik::{Chain, IkError, JointLimit};

use crate::gait::{LimbRole, Side};
use crate::scenario::{BodySpec, JointRanges};

/// How far an elbow or knee folds from straight, in radians (about 150 degrees).
pub const MAX_FOLD: f32 = 2.6;

/// The joint ranges of a human limb in the plane of the wall, for a limb of `links`
/// links in `role`: the shoulder or hip (the first joint) free, and every later joint (the
/// elbow or knee) bending one way only, from straight to [`MAX_FOLD`], so that the elbow or
/// knee points away from the body's midline: out to the left for the left arm and leg, out
/// to the right for the right ones. A serial chain's joints are all free.
///
/// A joint angle is the turn from the link before, counter-clockwise positive: a left
/// arm reaching up bends its elbow out to the left by turning its forearm clockwise
/// (negative), a left leg hanging down by turning its shin counter-clockwise (positive).
///
/// ```
/// use agents::{LimbRole, Side, anatomical_limits};
/// let left_arm = anatomical_limits(LimbRole::Arm(Side::Left), 2);
/// assert!(left_arm[0].unwrap().contains(std::f32::consts::PI)); // out to the left
/// let elbow = left_arm[1].unwrap();
/// assert_eq!((elbow.min, elbow.max), (-agents::MAX_FOLD, 0.0));
/// let right_knee = anatomical_limits(LimbRole::Leg(Side::Right), 2)[1].unwrap();
/// assert_eq!((right_knee.min, right_knee.max), (-agents::MAX_FOLD, 0.0));
/// assert!(anatomical_limits(LimbRole::Chain, 3).iter().all(Option::is_none));
/// ```
#[must_use]
pub fn anatomical_limits(role: LimbRole, links: usize) -> Vec<Option<JointLimit>> {
    JointRanges::default().limits(role, links)
}

/// The human shoulder's range for the right arm of an upright body, in radians (from a
/// little across the body below, round the outside, to above the head).
const SHOULDER: (f32, f32) = (-FRAC_PI_2 - 0.5, FRAC_PI_2 + 0.9);
/// The human hip's range for the right leg (from a little across below, round the
/// outside, to a knee lifted above the hip).
const HIP: (f32, f32) = (-FRAC_PI_2 - 0.4, 0.9);

impl JointRanges {
    /// The joint limits of a limb of `links` links in `role`: these ranges where given,
    /// the human ones ([`anatomical_limits`]) where not; a serial chain's joints are all
    /// free. See the [type docs](JointRanges) for the convention.
    #[must_use]
    pub fn limits(&self, role: LimbRole, links: usize) -> Vec<Option<JointLimit>> {
        let radians = |r: Option<(f32, f32)>, human: (f32, f32)| {
            r.map_or(human, |(a, b)| (a.to_radians(), b.to_radians()))
        };
        let (side, first, fold) = match role {
            LimbRole::Chain => return vec![None; links],
            LimbRole::Arm(side) => (
                side,
                radians(self.shoulder, SHOULDER),
                radians(self.elbow, (0.0, MAX_FOLD)),
            ),
            LimbRole::Leg(side) => (
                side,
                radians(self.hip, HIP),
                radians(self.knee, (0.0, MAX_FOLD)),
            ),
        };
        // Folding out turns an arm's forearm clockwise on the left (negative) and
        // counter-clockwise on the right; a leg hangs down, so its side is the other way.
        let out = match role {
            LimbRole::Arm(side) => side.sign(),
            _ => -side.sign(),
        };
        let bend = if out > 0.0 {
            JointLimit {
                min: fold.0,
                max: fold.1,
            }
        } else {
            JointLimit {
                min: -fold.1,
                max: -fold.0,
            }
        };
        let first = match side {
            Side::Right => JointLimit {
                min: first.0,
                max: first.1,
            },
            Side::Left => JointLimit {
                min: PI - first.1,
                max: PI - first.0,
            },
        };
        (0..links)
            .map(|j| Some(if j == 0 { first } else { bend }))
            .collect()
    }
}

/// How far above the neck the head is drawn (and kept clear of the rock).
pub(crate) const HEAD: f32 = 3.0;

/// Where a limb's free end is held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Grip {
    /// On a hold (a roadmap milestone).
    Hold(planner::MilestoneId),
    /// Pressed on the wall at a point (a foot, a worm's tail).
    Point(Vec2),
}

/// One limb: a chain whose base sits on the body (or on the pivot hold) and whose free
/// end may grip the wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Limb {
    /// The chain; its base is the shoulder, hip or pivot.
    pub chain: Chain,
    /// What the free end holds, if anything.
    pub grip: Option<Grip>,
    /// The limb's joint ranges: human ([`anatomical_limits`]) unless the body's file sets
    /// its own ([`JointRanges`]); free joints for a serial body. The chain carries them as its limits, except while the climber makes a move
    /// no pose inside them can make (see [`Body::relaxed`]): then the chain is free until
    /// its pose is back inside.
    pub anatomy: Vec<Option<JointLimit>>,
}

/// The parts of a climber at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The limbs. Cartwheel and worm: one chain. Two-arm: left and right arm. Four-limb:
    /// left arm, right arm, left leg, right leg.
    pub limbs: Vec<Limb>,
    /// The neck (arms' common base), for two-arm and four-limb bodies.
    pub neck: Vec2,
    /// The tail (legs' common base), for four-limb bodies; equal to the neck otherwise.
    pub tail: Vec2,
}

impl Body {
    /// A body of the given kind whose first grip is on `hold` at `at`, hanging straight.
    ///
    /// # Errors
    /// [`IkError`] for bad link lengths.
    pub fn new(spec: &BodySpec, hold: planner::MilestoneId, at: Vec2) -> Result<Self, IkError> {
        let down = -std::f32::consts::FRAC_PI_2;
        let hanging = |base: Vec2, links: &[f32], first: f32| -> Result<Chain, IkError> {
            let mut angles = vec![0.0; links.len()];
            angles[0] = first;
            Chain::new(base, links, &angles)
        };
        Ok(match spec {
            BodySpec::Cartwheel { links } | BodySpec::Worm { links } => Self {
                limbs: vec![Limb {
                    chain: hanging(at, links, std::f32::consts::FRAC_PI_2)?,
                    grip: None,
                    anatomy: vec![None; links.len()],
                }],
                neck: at,
                tail: at,
            },
            BodySpec::TwoArm {
                arm,
                neck_offset,
                limits,
            } => {
                let neck = at - Vec2::new(0.0, *neck_offset);
                let limbs = arms(neck, arm, limits, hold, at)?;
                Self {
                    limbs,
                    neck,
                    tail: neck,
                }
            }
            BodySpec::FourLimb {
                arm,
                leg,
                body,
                neck_offset,
                leg_offset,
                limits,
            } => {
                let neck = at - Vec2::new(0.0, *neck_offset);
                let tail = neck - Vec2::new(0.0, *body);
                let mut limbs = arms(neck, arm, limits, hold, at)?;
                for (side, role) in [
                    (-1.0, LimbRole::Leg(Side::Left)),
                    (1.0, LimbRole::Leg(Side::Right)),
                ] {
                    let foot = tail + Vec2::new(side * leg_offset.0, -leg_offset.1);
                    let mut chain = hanging(tail, leg, down + 0.3 * side)?;
                    let mut bent = chain.angles().to_vec();
                    for a in bent.iter_mut().skip(1) {
                        *a = 0.3 * side;
                    }
                    chain.set_angles(&bent)?;
                    let anatomy = limits.limits(role, leg.len());
                    chain.set_limits(&anatomy)?;
                    // Where the foot is out of reach the leg stays stretched towards it,
                    // which is the pose wanted; only an error counts.
                    let _reach =
                        ik::Solver::Fabrik.solve(&mut chain, foot, &ik::SolveParams::default())?;
                    let end = chain.end_effector();
                    limbs.push(Limb {
                        chain,
                        grip: Some(Grip::Point(end)),
                        anatomy,
                    });
                }
                Self { limbs, neck, tail }
            }
        })
    }

    /// Every link of every limb as a segment.
    pub fn segments(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        self.limbs.iter().flat_map(|l| {
            let p = l.chain.joint_positions();
            (0..p.len() - 1).map(move |i| (p[i], p[i + 1]))
        })
    }

    /// The torso as segments, for collision checks and drawing: neck to hips (four-limb
    /// bodies) and neck to head (two-arm and four-limb bodies); none for serial bodies.
    pub fn torso_segments(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        let hips = (self.limbs.len() >= 2 && self.tail.distance(self.neck) > 0.0)
            .then_some((self.neck, self.tail));
        let head = self.head().map(|h| (self.neck, h));
        hips.into_iter().chain(head)
    }

    /// Where the head is drawn: above the neck, away from the tail (for two-arm and
    /// four-limb bodies); `None` for serial bodies.
    #[must_use]
    pub fn head(&self) -> Option<Vec2> {
        if self.limbs.len() < 2 {
            return None;
        }
        let up = (self.neck - self.tail).try_normalize().unwrap_or(Vec2::Y);
        Some(self.neck + up * HEAD)
    }

    /// Where a camera following the climber looks: the neck of a two-arm or four-limb
    /// body, the pivot (the first limb's base) of a serial one.
    #[must_use]
    pub fn focus(&self) -> Vec2 {
        match self.limbs.as_slice() {
            [serial] => serial.chain.base(),
            _ => self.neck,
        }
    }

    /// A copy whose limbs all move freely, beyond their [`Limb::anatomy`]: for a move
    /// that no human pose can make (the rock leaves no other way).
    #[must_use]
    pub fn relaxed(&self) -> Self {
        let mut out = self.clone();
        for l in &mut out.limbs {
            l.chain.clear_limits();
        }
        out
    }

    /// Whether some limb moves beyond its [`Limb::anatomy`] (see [`relaxed`](Self::relaxed)).
    #[must_use]
    pub fn is_relaxed(&self) -> bool {
        self.limbs
            .iter()
            .any(|l| l.chain.limits() != l.anatomy.as_slice())
    }

    /// Gives every limb whose pose lies inside its [`Limb::anatomy`] its limits back; a
    /// limb still outside them stays free (taking the limits now would move it).
    pub fn restore_anatomy(&mut self) {
        for l in &mut self.limbs {
            let inside = l
                .chain
                .angles()
                .iter()
                .zip(&l.anatomy)
                .all(|(&a, limit)| limit.is_none_or(|lim| lim.contains(a)));
            if inside && l.chain.limits() != l.anatomy.as_slice() {
                // Inside, the limits move no joint (beyond their 1e-5 tolerance). An
                // anatomy that did not fit its chain (none is built so) would be refused,
                // leaving the limb free as it was.
                let restored = l.chain.set_limits(&l.anatomy).is_ok();
                debug_assert!(restored, "a limb's anatomy fits its chain");
            }
        }
    }

    /// Moves the whole body rigidly.
    ///
    /// # Errors
    /// [`IkError::NonFiniteBase`] for a non-finite offset.
    pub fn translate(&mut self, d: Vec2) -> Result<(), IkError> {
        for l in &mut self.limbs {
            let b = l.chain.base();
            l.chain.set_base(b + d)?;
        }
        self.neck += d;
        self.tail += d;
        Ok(())
    }
}

/// Two arms from `neck` with the joint ranges `limits`, both hands on `hold` at `at`,
/// bent out to either side.
fn arms(
    neck: Vec2,
    arm: &[f32],
    limits: &JointRanges,
    hold: planner::MilestoneId,
    at: Vec2,
) -> Result<Vec<Limb>, IkError> {
    let mut limbs = Vec::new();
    for (side, role) in [
        (-1.0, LimbRole::Arm(Side::Left)),
        (1.0, LimbRole::Arm(Side::Right)),
    ] {
        let mut angles = vec![0.0; arm.len()];
        angles[0] = std::f32::consts::FRAC_PI_2 - 0.3 * side;
        // Bent out a little, so that the solver starts on the elbow's side.
        for a in angles.iter_mut().skip(1) {
            *a = -0.3 * side;
        }
        let anatomy = limits.limits(role, arm.len());
        let mut chain = Chain::new(neck, arm, &angles)?.with_limits(&anatomy)?;
        // Out of reach, the arm stays stretched towards the hold; only an error counts.
        let _reach = ik::Solver::Fabrik.solve(&mut chain, at, &ik::SolveParams::default())?;
        limbs.push(Limb {
            chain,
            grip: Some(Grip::Hold(hold)),
            anatomy,
        });
    }
    Ok(limbs)
}

/// The same chain seen from its free end: the end becomes the base, links in reverse
/// order, same shape in the world.
///
/// # Errors
/// Never for a valid chain (kept for the `?` at call sites).
pub fn reversed(chain: &Chain) -> Result<Chain, IkError> {
    let n = chain.len();
    let phi = chain.absolute_angles();
    let lengths: Vec<f32> = chain.lengths().iter().rev().copied().collect();
    let mut angles = vec![0.0; n];
    angles[0] = phi[n - 1] + std::f32::consts::PI;
    for (j, a) in angles.iter_mut().enumerate().skip(1) {
        *a = -chain.angles()[n - j];
    }
    Chain::new(chain.end_effector(), &lengths, &angles)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn four_limb() -> Body {
        let spec = BodySpec::example("four_limb").unwrap();
        Body::new(&spec, planner::MilestoneId(0), Vec2::new(0.0, 10.0)).unwrap()
    }

    #[test]
    fn a_new_climber_has_its_elbows_and_knees_out() {
        let body = four_limb();
        let sides = [-1.0, 1.0, -1.0, 1.0];
        for (k, (limb, side)) in body.limbs.iter().zip(sides).enumerate() {
            let p = limb.chain.joint_positions();
            // The elbow or knee lies out on its own side of the line to the hand or foot.
            let chord = p[2] - p[0];
            let off = p[1] - p[0] - chord * ((p[1] - p[0]).dot(chord) / chord.length_squared());
            assert!(off.x * side > 0.0, "limb {k}: {p:?}");
            assert_eq!(limb.chain.limits(), limb.anatomy.as_slice());
        }
        assert!(!body.is_relaxed());
    }

    #[test]
    fn a_relaxed_body_takes_its_limits_back_once_inside_them() {
        let body = four_limb();
        let mut loose = body.relaxed();
        assert!(loose.is_relaxed());
        assert!(
            loose
                .limbs
                .iter()
                .all(|l| l.chain.limits().iter().all(Option::is_none))
        );
        // The left knee bent the wrong way stays free; everything else is limited again.
        let knee = loose.limbs[2].chain.angles().to_vec();
        loose.limbs[2].chain.set_angles(&[knee[0], -1.0]).unwrap();
        loose.restore_anatomy();
        assert!(loose.is_relaxed());
        assert!(loose.limbs[2].chain.limits().iter().all(Option::is_none));
        assert_eq!(
            loose.limbs[0].chain.limits(),
            loose.limbs[0].anatomy.as_slice()
        );
        assert!(
            (loose.limbs[2].chain.angles()[1] + 1.0).abs() < 1e-6,
            "taking limits moved no joint"
        );
        loose.limbs[2].chain.set_angles(&knee).unwrap();
        loose.restore_anatomy();
        assert!(!loose.is_relaxed());
    }

    #[test]
    fn reversing_keeps_the_shape() {
        let chain = Chain::new(Vec2::new(1.0, 2.0), &[1.0, 2.0, 0.5], &[0.3, -0.7, 1.1]).unwrap();
        let r = reversed(&chain).unwrap();
        let mut a = chain.joint_positions();
        a.reverse();
        for (p, q) in a.iter().zip(r.joint_positions()) {
            assert!(p.distance(q) < 1e-5, "{p} vs {q}");
        }
        let back = reversed(&r).unwrap();
        assert!(back.end_effector().distance(chain.end_effector()) < 1e-5);
    }
}
