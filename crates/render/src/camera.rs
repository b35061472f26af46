//! The 2D camera: frames the wall, pans, zooms about a point and follows an agent.

use glam::{Mat4, Vec2, Vec4};

/// A camera looking at the wall (world units, y up).
///
/// ```
/// use glam::Vec2;
/// use render::Camera;
/// let mut cam = Camera::framing(Vec2::new(-100.0, -100.0), Vec2::new(100.0, 100.0), 1.6);
/// let size = [1280.0, 800.0];
/// // The wall's centre is in the middle of the picture.
/// assert!(cam.world_to_screen(Vec2::ZERO, size).distance(Vec2::new(640.0, 400.0)) < 1e-3);
/// // Zooming about a point keeps that point under the cursor.
/// let cursor = Vec2::new(900.0, 200.0);
/// let under = cam.screen_to_world(cursor, size);
/// cam.zoom_at(2.0, cursor, size);
/// assert!(cam.screen_to_world(cursor, size).distance(under) < 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The world point at the centre of the picture.
    pub center: Vec2,
    /// World units from the centre to the top edge of the picture.
    pub half_height: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            center: Vec2::ZERO,
            half_height: 100.0,
        }
    }
}

/// The smallest and largest `half_height` a camera takes, in world units.
const ZOOM_RANGE: (f32, f32) = (0.5, 1.0e5);

impl Camera {
    /// A camera that shows the box from `min` to `max` whole, with a small border, in a
    /// picture `aspect` (width over height) wide.
    #[must_use]
    pub fn framing(min: Vec2, max: Vec2, aspect: f32) -> Self {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let size = (max - min).abs();
        let half = (size.y * 0.5).max(size.x * 0.5 / aspect) * 1.06;
        Self {
            center: (min + max) * 0.5,
            half_height: half.clamp(ZOOM_RANGE.0, ZOOM_RANGE.1),
        }
    }

    /// Pixels per world unit for a picture `size` (width, height) in pixels.
    #[must_use]
    pub fn pixels_per_unit(&self, size: [f32; 2]) -> f32 {
        size[1] / (2.0 * self.half_height)
    }

    /// The world-to-clip matrix for a picture `size` pixels.
    #[must_use]
    pub fn view_proj(&self, size: [f32; 2]) -> Mat4 {
        let aspect = size[0] / size[1].max(1.0);
        let hw = self.half_height * aspect;
        let (sx, sy) = (1.0 / hw, 1.0 / self.half_height);
        Mat4::from_cols(
            Vec4::new(sx, 0.0, 0.0, 0.0),
            Vec4::new(0.0, sy, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 1.0, 0.0),
            Vec4::new(-self.center.x * sx, -self.center.y * sy, 0.0, 1.0),
        )
    }

    /// Where a world point lands in the picture, in pixels from the top left.
    #[must_use]
    pub fn world_to_screen(&self, p: Vec2, size: [f32; 2]) -> Vec2 {
        let k = self.pixels_per_unit(size);
        let d = (p - self.center) * k;
        Vec2::new(size[0] * 0.5 + d.x, size[1] * 0.5 - d.y)
    }

    /// The world point under a pixel (from the top left).
    #[must_use]
    pub fn screen_to_world(&self, p: Vec2, size: [f32; 2]) -> Vec2 {
        let k = self.pixels_per_unit(size);
        self.center + Vec2::new(p.x - size[0] * 0.5, size[1] * 0.5 - p.y) / k
    }

    /// Moves the view by a drag of `delta` pixels (the wall follows the mouse).
    pub fn pan_pixels(&mut self, delta: Vec2, size: [f32; 2]) {
        if !delta.is_finite() {
            return;
        }
        let k = self.pixels_per_unit(size);
        self.center += Vec2::new(-delta.x, delta.y) / k;
    }

    /// Zooms in by `factor` (above 1 magnifies) keeping the world point under `cursor`
    /// (pixels) in place. Non-finite or non-positive factors are ignored.
    pub fn zoom_at(&mut self, factor: f32, cursor: Vec2, size: [f32; 2]) {
        if !(factor.is_finite() && factor > 0.0 && cursor.is_finite()) {
            return;
        }
        let before = self.screen_to_world(cursor, size);
        self.half_height = (self.half_height / factor).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
        let after = self.screen_to_world(cursor, size);
        self.center += before - after;
    }

    /// Moves the centre towards `target` smoothly over `dt` seconds (a time constant of a
    /// quarter second), so following an agent does not jitter with its limbs.
    pub fn follow(&mut self, target: Vec2, dt: f32) {
        if !target.is_finite() || !dt.is_finite() || dt <= 0.0 {
            return;
        }
        let k = 1.0 - (-dt / 0.25).exp();
        self.center += (target - self.center) * k;
    }
}
