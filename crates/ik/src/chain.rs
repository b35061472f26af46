//! Planar serial chains, their joint limits and forward kinematics.

use glam::Vec2;
use std::f32::consts::{PI, TAU};

use crate::{IkError, Posture};

/// Wraps an angle into `(-π, π]`.
///
/// ```
/// use std::f32::consts::PI;
/// assert!((ik::wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-6);
/// assert_eq!(ik::wrap_angle(0.25), 0.25);
/// ```
#[inline]
#[must_use]
pub fn wrap_angle(angle: f32) -> f32 {
    let shifted = angle + PI;
    // Within one turn the remainder is the value itself (IEEE `fmod` is exact), so the
    // common case skips the call: the same result, bit for bit.
    let turn = if (0.0..TAU).contains(&shifted) {
        shifted
    } else {
        shifted.rem_euclid(TAU)
    };
    let a = turn - PI;
    if a <= -PI { a + TAU } else { a }
}

/// The allowed range of one joint's relative angle, in radians.
///
/// The interval `[min, max]` is read on the circle: an angle is inside when some turn
/// `angle + 2πk` is. It must be narrower than a full turn.
///
/// ```
/// use ik::JointLimit;
/// let limit = JointLimit::new(-1.0, 1.0).unwrap();
/// assert!(limit.contains(0.5));
/// assert_eq!(limit.clamp(2.0), 1.0);
/// assert!(JointLimit::new(1.0, -1.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct JointLimit {
    /// Lower bound, in radians.
    pub min: f32,
    /// Upper bound, in radians.
    pub max: f32,
}

impl JointLimit {
    /// A limit `[min, max]`.
    ///
    /// # Errors
    /// [`IkError::InvalidLimit`] (with index 0) when a bound is not finite, `min > max`,
    /// or the interval spans a full turn or more.
    pub fn new(min: f32, max: f32) -> Result<Self, IkError> {
        let limit = Self { min, max };
        limit.validate(0)?;
        Ok(limit)
    }

    pub(crate) fn validate(self, index: usize) -> Result<(), IkError> {
        if self.min.is_finite()
            && self.max.is_finite()
            && self.min <= self.max
            && self.max - self.min < TAU
        {
            Ok(())
        } else {
            Err(IkError::InvalidLimit {
                index,
                min: self.min,
                max: self.max,
            })
        }
    }

    /// The angle moved into `[min, max]`: the turn of `angle` nearest the interval, clamped
    /// to its closer end when it lies outside.
    #[inline]
    #[must_use]
    pub fn clamp(self, angle: f32) -> f32 {
        // Inside, exactly as it is: the turn about the middle below rounds (0 in
        // [-1.2, 1.4] came back as 6e-8), and a straight chain would no longer be straight.
        if (self.min..=self.max).contains(&angle) {
            return angle;
        }
        let mid = 0.5 * (self.min + self.max);
        (mid + wrap_angle(angle - mid)).clamp(self.min, self.max)
    }

    /// Whether some turn of `angle` lies in `[min, max]` (within `1e-5` rad).
    #[inline]
    #[must_use]
    pub fn contains(self, angle: f32) -> bool {
        let mid = 0.5 * (self.min + self.max);
        let a = mid + wrap_angle(angle - mid);
        a >= self.min - 1e-5 && a <= self.max + 1e-5
    }
}

/// Moves `angle` into the joint's range: clamped for a limited joint, wrapped into
/// `(-π, π]` for a free one.
#[inline]
pub(crate) fn constrain(limit: Option<JointLimit>, angle: f32) -> f32 {
    match limit {
        Some(l) => l.clamp(angle),
        None => wrap_angle(angle),
    }
}

/// The signed change that takes joint angle `from` to `to`: the shorter way round for a free
/// joint, the way inside the interval for a limited one (a limited joint never crosses the
/// excluded arc).
#[inline]
pub(crate) fn joint_delta(limit: Option<JointLimit>, from: f32, to: f32) -> f32 {
    match limit {
        Some(l) => l.clamp(to) - l.clamp(from),
        None => wrap_angle(to - from),
    }
}

/// A planar serial chain of rigid links joined by revolute joints.
///
/// Joint `i` sits at the start of link `i`. Its angle is relative to link `i - 1`; joint 0's
/// angle is measured from the +X axis. Positive angles turn counter-clockwise (Y up).
///
/// Every constructor and setter validates its input, so a `Chain` always has at least one
/// link, finite positive lengths, finite angles inside their limits, and a finite base.
///
/// ```
/// use ik::Chain;
/// use glam::Vec2;
/// use std::f32::consts::FRAC_PI_2;
///
/// let chain = Chain::new(Vec2::ZERO, &[2.0, 1.0], &[0.0, FRAC_PI_2]).unwrap();
/// let end = chain.end_effector();
/// assert!((end - Vec2::new(2.0, 1.0)).length() < 1e-6);
/// assert_eq!(chain.joint_positions().len(), 3);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    base: Vec2,
    lengths: Vec<f32>,
    angles: Vec<f32>,
    limits: Vec<Option<JointLimit>>,
    posture: Option<Box<Posture>>,
}

pub(crate) fn validate_lengths(lengths: &[f32]) -> Result<(), IkError> {
    if lengths.is_empty() {
        return Err(IkError::EmptyChain);
    }
    for (index, &length) in lengths.iter().enumerate() {
        if !length.is_finite() {
            return Err(IkError::NonFiniteLength { index, length });
        }
        if length <= 0.0 {
            return Err(IkError::NonPositiveLength { index, length });
        }
    }
    Ok(())
}

pub(crate) fn validate_point(p: Vec2, base: bool) -> Result<(), IkError> {
    if p.is_finite() {
        Ok(())
    } else if base {
        Err(IkError::NonFiniteBase { x: p.x, y: p.y })
    } else {
        Err(IkError::NonFiniteTarget { x: p.x, y: p.y })
    }
}

fn validate_angles(angles: &[f32], links: usize) -> Result<(), IkError> {
    if angles.len() != links {
        return Err(IkError::CountMismatch {
            what: "angles",
            expected: links,
            found: angles.len(),
        });
    }
    for (index, &angle) in angles.iter().enumerate() {
        if !angle.is_finite() {
            return Err(IkError::NonFiniteAngle { index, angle });
        }
    }
    Ok(())
}

impl Chain {
    /// A chain from its base point, link lengths and relative joint angles (radians).
    ///
    /// Free joints' angles are wrapped into `(-π, π]`.
    ///
    /// # Errors
    /// [`IkError::EmptyChain`], [`IkError::NonFiniteLength`],
    /// [`IkError::NonPositiveLength`], [`IkError::NonFiniteAngle`],
    /// [`IkError::NonFiniteBase`] or [`IkError::CountMismatch`].
    pub fn new(base: Vec2, lengths: &[f32], angles: &[f32]) -> Result<Self, IkError> {
        validate_point(base, true)?;
        validate_lengths(lengths)?;
        validate_angles(angles, lengths.len())?;
        Ok(Self {
            base,
            lengths: lengths.to_vec(),
            angles: angles.iter().map(|&a| wrap_angle(a)).collect(),
            limits: vec![None; lengths.len()],
            posture: None,
        })
    }

    /// A straight chain along +X.
    ///
    /// # Errors
    /// As [`Chain::new`].
    pub fn straight(base: Vec2, lengths: &[f32]) -> Result<Self, IkError> {
        Self::new(base, lengths, &vec![0.0; lengths.len()])
    }

    /// The same chain with these joint limits (`None` for a free joint); current angles are
    /// moved into their limits.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] or [`IkError::InvalidLimit`].
    ///
    /// ```
    /// use ik::{Chain, JointLimit};
    /// use glam::Vec2;
    /// let chain = Chain::new(Vec2::ZERO, &[1.0, 1.0], &[0.0, 2.0]).unwrap()
    ///     .with_limits(&[None, Some(JointLimit::new(-1.0, 1.0).unwrap())]).unwrap();
    /// assert_eq!(chain.angles(), &[0.0, 1.0]);
    /// ```
    pub fn with_limits(mut self, limits: &[Option<JointLimit>]) -> Result<Self, IkError> {
        self.set_limits(limits)?;
        Ok(self)
    }

    /// Frees every joint (no limits); the angles stay as they are, wrapped into
    /// `(-π, π]`.
    ///
    /// ```
    /// use ik::{Chain, JointLimit};
    /// use glam::Vec2;
    /// let mut chain = Chain::new(Vec2::ZERO, &[1.0, 1.0], &[0.0, 0.5]).unwrap()
    ///     .with_limits(&[None, Some(JointLimit::new(0.0, 1.0).unwrap())]).unwrap();
    /// chain.clear_limits();
    /// assert!(chain.limits().iter().all(Option::is_none));
    /// assert_eq!(chain.angles(), &[0.0, 0.5]);
    /// ```
    pub fn clear_limits(&mut self) {
        for (a, l) in self.angles.iter_mut().zip(&mut self.limits) {
            *l = None;
            *a = constrain(None, *a);
        }
    }

    /// Replaces the joint limits; current angles are moved into them.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] or [`IkError::InvalidLimit`].
    pub fn set_limits(&mut self, limits: &[Option<JointLimit>]) -> Result<(), IkError> {
        if limits.len() != self.lengths.len() {
            return Err(IkError::CountMismatch {
                what: "limits",
                expected: self.lengths.len(),
                found: limits.len(),
            });
        }
        for (index, limit) in limits.iter().enumerate() {
            if let Some(l) = limit {
                l.validate(index)?;
            }
        }
        self.limits = limits.to_vec();
        for (a, &l) in self.angles.iter_mut().zip(&self.limits) {
            *a = constrain(l, *a);
        }
        Ok(())
    }

    /// The same chain with a preferred pose that the solvers settle towards (see
    /// [`Posture`]).
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] when the posture has another joint count.
    ///
    /// ```
    /// use ik::{Chain, Posture};
    /// use glam::Vec2;
    /// let chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0])?
    ///     .with_posture(Posture::new(&[0.3, 0.6])?)?;
    /// assert_eq!(chain.posture().unwrap().rest(), &[0.3, 0.6]);
    /// assert!(Chain::straight(Vec2::ZERO, &[1.0])?.with_posture(Posture::new(&[0.0, 0.0])?).is_err());
    /// # Ok::<(), ik::IkError>(())
    /// ```
    pub fn with_posture(mut self, posture: Posture) -> Result<Self, IkError> {
        self.set_posture(Some(posture))?;
        Ok(self)
    }

    /// Replaces the preferred pose (`None`: no preference, the solvers' plain behaviour).
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] when the posture has another joint count.
    pub fn set_posture(&mut self, posture: Option<Posture>) -> Result<(), IkError> {
        if let Some(p) = &posture
            && p.len() != self.len()
        {
            return Err(IkError::CountMismatch {
                what: "posture angles",
                expected: self.len(),
                found: p.len(),
            });
        }
        self.posture = posture.map(Box::new);
        Ok(())
    }

    /// The preferred pose, if the chain has one.
    #[inline]
    #[must_use]
    pub fn posture(&self) -> Option<&Posture> {
        self.posture.as_deref()
    }

    /// Number of links (and of joints).
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.lengths.len()
    }

    /// Always `false`: a chain has at least one link.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The base point, where joint 0 sits.
    #[inline]
    #[must_use]
    pub fn base(&self) -> Vec2 {
        self.base
    }

    /// Moves the base point.
    ///
    /// # Errors
    /// [`IkError::NonFiniteBase`].
    pub fn set_base(&mut self, base: Vec2) -> Result<(), IkError> {
        validate_point(base, true)?;
        self.base = base;
        Ok(())
    }

    /// Link lengths.
    #[inline]
    #[must_use]
    pub fn lengths(&self) -> &[f32] {
        &self.lengths
    }

    /// Relative joint angles, in radians.
    #[inline]
    #[must_use]
    pub fn angles(&self) -> &[f32] {
        &self.angles
    }

    /// Joint limits, `None` for a free joint.
    #[inline]
    #[must_use]
    pub fn limits(&self) -> &[Option<JointLimit>] {
        &self.limits
    }

    /// Sets every joint angle; each is moved into its limits.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`] or [`IkError::NonFiniteAngle`].
    pub fn set_angles(&mut self, angles: &[f32]) -> Result<(), IkError> {
        validate_angles(angles, self.len())?;
        for ((a, &new), &l) in self.angles.iter_mut().zip(angles).zip(&self.limits) {
            *a = constrain(l, new);
        }
        Ok(())
    }

    /// The sum of the link lengths: the farthest the free end can be from the base.
    #[inline]
    #[must_use]
    pub fn reach(&self) -> f32 {
        self.lengths.iter().sum()
    }

    /// The nearest the free end can come to the base, ignoring joint limits:
    /// `max(0, 2 * longest - reach)`.
    #[inline]
    #[must_use]
    pub fn inner_reach(&self) -> f32 {
        inner_reach(&self.lengths)
    }

    /// Absolute angle of each link, from +X.
    #[must_use]
    pub fn absolute_angles(&self) -> Vec<f32> {
        let mut phi = 0.0;
        self.angles
            .iter()
            .map(|&a| {
                phi += a;
                phi
            })
            .collect()
    }

    /// Forward kinematics: the base, every joint, and the free end (`len() + 1` points).
    #[must_use]
    pub fn joint_positions(&self) -> Vec<Vec2> {
        let mut out = Vec::with_capacity(self.len() + 1);
        fk_local(&self.lengths, &self.angles, &mut out);
        for p in &mut out {
            *p += self.base;
        }
        out
    }

    /// Forward kinematics of the free end only.
    #[must_use]
    pub fn end_effector(&self) -> Vec2 {
        self.base + end_local(&self.lengths, &self.angles)
    }

    /// The fixed parts and the angles at once, for solvers (which keep the angles valid).
    pub(crate) fn split_mut(&mut self) -> (crate::solvers::Links<'_>, &mut [f32]) {
        (
            crate::solvers::Links {
                lengths: &self.lengths,
                limits: &self.limits,
                posture: self.posture.as_deref(),
            },
            &mut self.angles,
        )
    }

    /// Moves the chain towards the pose `goal` by at most `max_speed * dt` radians on the
    /// joint that has the farthest to go; the other joints move in proportion so that all
    /// arrive together (a straight line in joint space). Because the path does not depend
    /// on the step size, `n` calls with `dt` land where one call with `n * dt` does:
    /// motion is frame-rate independent. Returns `true` once the pose is reached.
    ///
    /// Free joints turn the shorter way round; limited joints stay inside their limits.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`], [`IkError::NonFiniteAngle`] for the goal, or
    /// [`IkError::InvalidParameter`] for a negative or non-finite speed or `dt`.
    ///
    /// ```
    /// use ik::Chain;
    /// use glam::Vec2;
    /// let mut chain = Chain::straight(Vec2::ZERO, &[1.0, 1.0]).unwrap();
    /// let arrived = chain.step_towards(&[1.0, 0.5], 2.0, 0.25).unwrap();
    /// assert!(!arrived);
    /// assert!((chain.angles()[0] - 0.5).abs() < 1e-6);  // 2 rad/s for 0.25 s
    /// assert!((chain.angles()[1] - 0.25).abs() < 1e-6); // in proportion
    /// assert!(chain.step_towards(&[1.0, 0.5], 2.0, 1.0).unwrap());
    /// ```
    pub fn step_towards(&mut self, goal: &[f32], max_speed: f32, dt: f32) -> Result<bool, IkError> {
        validate_angles(goal, self.len())?;
        check_non_negative("max_speed", max_speed)?;
        check_non_negative("dt", dt)?;
        let budget = max_speed * dt;
        let mut largest = 0.0_f32;
        for ((&a, &g), &l) in self.angles.iter().zip(goal).zip(&self.limits) {
            largest = largest.max(joint_delta(l, a, g).abs());
        }
        if largest <= budget {
            for ((a, &g), &l) in self.angles.iter_mut().zip(goal).zip(&self.limits) {
                *a = constrain(l, g);
            }
            return Ok(true);
        }
        let scale = budget / largest;
        for ((a, &g), &l) in self.angles.iter_mut().zip(goal).zip(&self.limits) {
            let d = joint_delta(l, *a, g);
            *a = constrain(l, *a + d * scale);
        }
        Ok(false)
    }

    /// The pose a fraction `t` of the way from pose `from` to pose `to` (`t` is clamped
    /// to `[0, 1]`), turning free joints the shorter way and keeping limited joints inside
    /// their limits. This is the report's linear interpolation of angles.
    ///
    /// # Errors
    /// [`IkError::CountMismatch`], [`IkError::NonFiniteAngle`], or
    /// [`IkError::InvalidParameter`] for a non-finite `t`.
    ///
    /// ```
    /// use ik::Chain;
    /// use glam::Vec2;
    /// let chain = Chain::straight(Vec2::ZERO, &[1.0]).unwrap();
    /// // Across ±π, the short way.
    /// let mid = chain.interpolate(&[3.0], &[-3.0], 0.5).unwrap();
    /// assert!((mid[0].abs() - std::f32::consts::PI).abs() < 1e-5);
    /// ```
    pub fn interpolate(&self, from: &[f32], to: &[f32], t: f32) -> Result<Vec<f32>, IkError> {
        validate_angles(from, self.len())?;
        validate_angles(to, self.len())?;
        if !t.is_finite() {
            return Err(IkError::InvalidParameter {
                name: "t",
                value: t,
                expected: "finite",
            });
        }
        let t = t.clamp(0.0, 1.0);
        Ok(from
            .iter()
            .zip(to)
            .zip(&self.limits)
            .map(|((&a, &b), &l)| constrain(l, constrain(l, a) + joint_delta(l, a, b) * t))
            .collect())
    }
}

fn check_non_negative(name: &'static str, value: f32) -> Result<(), IkError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(IkError::InvalidParameter {
            name,
            value,
            expected: "finite and >= 0",
        })
    }
}

pub(crate) fn inner_reach(lengths: &[f32]) -> f32 {
    let sum: f32 = lengths.iter().sum();
    let longest = lengths.iter().copied().fold(0.0, f32::max);
    (2.0 * longest - sum).max(0.0)
}

/// Forward kinematics relative to the base: `out` gets `n + 1` points starting at zero.
pub(crate) fn fk_local(lengths: &[f32], angles: &[f32], out: &mut Vec<Vec2>) {
    out.clear();
    out.push(Vec2::ZERO);
    out.extend(link_ends(lengths, angles));
}

/// The free end relative to the base.
pub(crate) fn end_local(lengths: &[f32], angles: &[f32]) -> Vec2 {
    link_ends(lengths, angles).fold(Vec2::ZERO, |_, end| end)
}

/// The end of each link relative to the base. A scalar chain holds angles, so each link's
/// direction comes from one `sin_cos` of its absolute angle (the batch holds rotations and
/// composes them with [`crate::maths::rotate`]).
fn link_ends<'a>(lengths: &'a [f32], angles: &'a [f32]) -> impl Iterator<Item = Vec2> + 'a {
    let mut p = Vec2::ZERO;
    let mut phi = 0.0_f32;
    lengths.iter().zip(angles).map(move |(&l, &a)| {
        phi += a;
        let (s, c) = phi.sin_cos();
        p += l * Vec2::new(c, s);
        p
    })
}
