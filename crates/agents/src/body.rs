//! Bodies: the limbs of a climber, and what each body kind's parts are.

use glam::Vec2;
use ik::{Chain, IkError};

use crate::scenario::BodySpec;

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
                }],
                neck: at,
                tail: at,
            },
            BodySpec::TwoArm { arm, neck_offset } => {
                let neck = at - Vec2::new(0.0, *neck_offset);
                let limbs = arms(neck, arm, hold, at)?;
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
            } => {
                let neck = at - Vec2::new(0.0, *neck_offset);
                let tail = neck - Vec2::new(0.0, *body);
                let mut limbs = arms(neck, arm, hold, at)?;
                for side in [-1.0, 1.0] {
                    let foot = tail + Vec2::new(side * leg_offset.0, -leg_offset.1);
                    let mut chain = hanging(tail, leg, down + 0.3 * side)?;
                    let _ =
                        ik::Solver::Fabrik.solve(&mut chain, foot, &ik::SolveParams::default())?;
                    let end = chain.end_effector();
                    limbs.push(Limb {
                        chain,
                        grip: Some(Grip::Point(end)),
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

/// Two arms from `neck`, both hands on `hold` at `at`, bent out to either side.
fn arms(
    neck: Vec2,
    arm: &[f32],
    hold: planner::MilestoneId,
    at: Vec2,
) -> Result<Vec<Limb>, IkError> {
    let mut limbs = Vec::new();
    for side in [-1.0, 1.0] {
        let mut angles = vec![0.0; arm.len()];
        angles[0] = std::f32::consts::FRAC_PI_2 - 0.3 * side;
        let mut chain = Chain::new(neck, arm, &angles)?;
        let _ = ik::Solver::Fabrik.solve(&mut chain, at, &ik::SolveParams::default())?;
        limbs.push(Limb {
            chain,
            grip: Some(Grip::Hold(hold)),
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
