//! What a frame shows, read off the world: instance lists for the GPU, built on the CPU.
//!
//! [`Frame::build`] only reads the [`World`]; the renderer uploads the lists and draws
//! each kind of thing with one instanced draw call, so the number of draw calls does not
//! grow with the number of agents.

use agents::{BodySpec, Event, EventKind, HoldKind, World};
use bytemuck::{Pod, Zeroable};
use glam::Vec2;
use planner::Shape;

use crate::models::Part;

/// What to draw besides the wall, holds and climbers.
///
/// ```
/// let o = render::DrawOptions::default();
/// assert!(!o.roadmap && o.particles && !o.stick_figures);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::struct_excessive_bools)] // independent toggles, each a checkbox
pub struct DrawOptions {
    /// The roadmap: milestones and edges.
    pub roadmap: bool,
    /// Each climber's planned path.
    pub paths: bool,
    /// The path before (red) and after (green) each climber's latest slip (report
    /// figure 13).
    pub slip_paths: bool,
    /// Obstacles' margins, as translucent bands.
    pub margins: bool,
    /// Plain stick figures instead of the glTF body parts.
    pub stick_figures: bool,
    /// Particles: the waterfall, dust and leaves.
    pub particles: bool,
    /// The waterfall beside the wall (needs `particles`).
    pub waterfall: bool,
    /// Show slippery holds nobody has found yet (climbers only learn by slipping).
    pub reveal_slippery: bool,
    /// The sampled milestones as stones on the rock (off: only the holds placed by hand,
    /// the finish and the slippery holds shown; a software adapter draws far fewer
    /// triangles).
    pub stones: bool,
}

impl Default for DrawOptions {
    fn default() -> Self {
        Self {
            roadmap: false,
            paths: true,
            slip_paths: true,
            margins: false,
            stick_figures: false,
            particles: true,
            waterfall: true,
            reveal_slippery: false,
            stones: true,
        }
    }
}

/// A filled capsule (a disc when both ends meet) or its outline, anti-aliased by its
/// distance field. Radii are world units plus pixels, so thin lines stay visible at any
/// zoom.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct Capsule {
    pub a: [f32; 2],
    pub b: [f32; 2],
    /// Radius in world units.
    pub radius: f32,
    /// Extra radius in pixels.
    pub px: f32,
    /// Outline width in world units (0: filled).
    pub ring: f32,
    pub _pad: f32,
    /// sRGB colour and opacity.
    pub color: [f32; 4],
}

/// A model placed by an affine frame: vertex `p` lands at `origin + x_axis p.x + y_axis p.y`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct PartInstance {
    pub origin: [f32; 2],
    pub x_axis: [f32; 2],
    pub y_axis: [f32; 2],
    pub _pad: [f32; 2],
    pub color: [f32; 4],
}

/// One particle; its motion is a function of time computed in the vertex shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub(crate) struct Particle {
    pub origin: [f32; 2],
    /// Birth time (bursts) or phase offset (loops), seconds.
    pub t0: f32,
    /// A number in [0, 1) that varies the particle.
    pub seed: f32,
    /// 0 waterfall, 1 dust burst, 2 dust trickle, 3 leaf.
    pub kind: u32,
    pub _pad: [u32; 3],
}

/// Particles in the waterfall (the report's figure).
pub const WATERFALL_PARTICLES: usize = 5_000;
/// Dust particles thrown up by one slip.
pub const DUST_PER_SLIP: usize = 500;
/// Seconds a dust burst lasts.
const DUST_LIFE: f32 = 1.6;
/// Dust particles trickling from each slippery hold that is shown.
const TRICKLE_PER_HOLD: usize = 24;
/// Leaves at no wind and at full wind (strength 1 and above).
const LEAVES: (usize, usize) = (50, 400);

/// The particle emitters that events start: dust bursts where climbers slipped.
///
/// Feed it the world's events each frame ([`Particles::observe`]); it keeps what is still
/// in the air. It is separate from the world so the renderer never changes it.
///
/// ```
/// use agents::{Event, EventKind};
/// use glam::Vec2;
/// let mut p = render::Particles::default();
/// let slip = Event { time: 2.0, agent: 0, kind: EventKind::Slip { hold: planner::MilestoneId(3), at: Vec2::ZERO } };
/// p.observe(&[slip]);
/// assert_eq!(p.bursts(2.5), 1);
/// assert_eq!(p.bursts(9.0), 0);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    bursts: Vec<(Vec2, f32)>,
}

impl Particles {
    /// Starts a dust burst for every slip among `events`.
    pub fn observe(&mut self, events: &[Event]) {
        for e in events {
            if let EventKind::Slip { at, .. } = e.kind
                && at.is_finite()
            {
                self.bursts.push((at, e.time));
            }
        }
        // Keep the list bounded: a burst older than its life is gone.
        if let Some(latest) = self.bursts.iter().map(|b| b.1).reduce(f32::max) {
            self.bursts.retain(|b| latest - b.1 <= DUST_LIFE);
        }
    }

    /// Dust bursts still in the air at `time`.
    #[must_use]
    pub fn bursts(&self, time: f32) -> usize {
        self.bursts
            .iter()
            .filter(|b| (0.0..=DUST_LIFE).contains(&(time - b.1)))
            .count()
    }

    /// Forgets every burst (after a restart).
    pub fn clear(&mut self) {
        self.bursts.clear();
    }
}

/// How many things of each kind a frame draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameCounts {
    /// Capsules and discs (lines, overlays, stick figures).
    pub capsules: usize,
    /// Model instances (holds and body parts).
    pub parts: usize,
    /// Particles.
    pub particles: usize,
}

/// Everything one frame draws, as instance lists.
///
/// ```
/// use agents::{Scenario, World};
/// use render::{DrawOptions, Frame, Particles};
/// let world = World::new(Scenario::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/walls/default.ron"))?, 1)?;
/// let plain = Frame::build(&world, &DrawOptions::default(), &Particles::default());
/// let with_roadmap = Frame::build(&world, &DrawOptions { roadmap: true, ..DrawOptions::default() }, &Particles::default());
/// assert!(with_roadmap.counts().capsules > plain.counts().capsules + world.roadmap().edge_count() - 1);
/// # Ok::<(), agents::AgentError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Drawn under the holds: margins, obstacles, roadmap, paths.
    pub(crate) under: Vec<Capsule>,
    /// Model instances, grouped by part in [`Part::ALL`] order.
    pub(crate) parts: Vec<PartInstance>,
    /// Where each part's instances start and end in `parts`.
    pub(crate) part_ranges: [(u32, u32); 7],
    /// Drawn over the bodies: stick figures, markers.
    pub(crate) over: Vec<Capsule>,
    pub(crate) particles: Vec<Particle>,
    pub(crate) time: f32,
    pub(crate) wind: Vec2,
    pub(crate) bounds: (Vec2, Vec2),
    pub(crate) waterfall: [f32; 4],
}

fn rgba(c: [f32; 3], a: f32) -> [f32; 4] {
    [c[0], c[1], c[2], a]
}

/// A deterministic number in [0, 1) from an integer.
fn hash(i: u32) -> f32 {
    let mut x = i.wrapping_mul(0x9E37_79B9) ^ 0x85EB_CA6B;
    x ^= x >> 15;
    x = x.wrapping_mul(0x2C1B_3C6D);
    x ^= x >> 12;
    x = x.wrapping_mul(0x297A_2D39);
    x ^= x >> 15;
    (x >> 8) as f32 / (1u32 << 24) as f32
}

fn capsule(a: Vec2, b: Vec2, radius: f32, px: f32, color: [f32; 4]) -> Capsule {
    Capsule {
        a: a.to_array(),
        b: b.to_array(),
        radius,
        px,
        ring: 0.0,
        _pad: 0.0,
        color,
    }
}

fn ring(c: Vec2, radius: f32, width: f32, color: [f32; 4]) -> Capsule {
    Capsule {
        ring: width,
        ..capsule(c, c, radius, 0.0, color)
    }
}

/// A part stretched from `a` to `b` with `thickness` across.
fn along(a: Vec2, b: Vec2, thickness: f32, color: [f32; 4]) -> PartInstance {
    let x = b - a;
    let perp = x.perp().try_normalize().unwrap_or(Vec2::Y) * thickness;
    PartInstance {
        origin: a.to_array(),
        x_axis: x.to_array(),
        y_axis: perp.to_array(),
        _pad: [0.0; 2],
        color,
    }
}

/// A part centred at `c`, `size` across, turned by `angle`.
fn placed(c: Vec2, size: f32, angle: f32, color: [f32; 4]) -> PartInstance {
    let x = Vec2::from_angle(angle) * size;
    PartInstance {
        origin: c.to_array(),
        x_axis: x.to_array(),
        y_axis: x.perp().to_array(),
        _pad: [0.0; 2],
        color,
    }
}

/// Thickness of a limb's links, world units.
const LINK_THICKNESS: f32 = 1.7;
const HOLD_SIZE: (f32, f32) = (3.4, 2.4);
const FINISH_GREEN: [f32; 3] = [0.15, 0.85, 0.25];
const HOLD_OUTLINE: [f32; 3] = [0.06, 0.05, 0.04];
const SLIPPERY_BLUE: [f32; 3] = [0.45, 0.75, 1.0];

impl Frame {
    /// Reads what to draw off `world` (it is not changed).
    #[must_use]
    pub fn build(world: &World, options: &DrawOptions, particles: &Particles) -> Self {
        let roadmap = world.roadmap();
        let scenario = world.scenario();
        let bounds = (
            Vec2::new(scenario.bounds.min.0, scenario.bounds.min.1),
            Vec2::new(scenario.bounds.max.0, scenario.bounds.max.1),
        );
        let size = bounds.1 - bounds.0;
        let mut frame = Self {
            time: world.time(),
            wind: world.wind(),
            bounds,
            waterfall: [
                bounds.1.x - 0.1 * size.x,
                bounds.1.y,
                bounds.0.y,
                0.05 * size.x,
            ],
            ..Self::default()
        };
        let mut groups: [Vec<PartInstance>; 7] = Default::default();

        // Obstacles and their margins.
        for o in roadmap.obstacles() {
            let (a, b, r) = match o.shape {
                Shape::Segment { a, b } => (a, b, 0.0),
                Shape::Circle { center, radius } => (center, center, radius),
            };
            if options.margins && o.margin > 0.0 {
                frame
                    .under
                    .push(capsule(a, b, r + o.margin, 0.0, [0.95, 0.35, 0.2, 0.22]));
                frame.under.push(Capsule {
                    ring: 0.25,
                    ..capsule(a, b, r + o.margin, 0.5, [0.95, 0.4, 0.2, 0.7])
                });
            }
            frame
                .under
                .push(capsule(a, b, r.max(0.6), 0.5, [0.16, 0.14, 0.13, 1.0]));
            frame.under.push(Capsule {
                ring: 0.5,
                ..capsule(a, b, r.max(0.6), 0.5, [0.45, 0.4, 0.36, 1.0])
            });
        }

        // The roadmap.
        if options.roadmap {
            for (a, b, _) in roadmap.edges() {
                if let (Some(p), Some(q)) = (roadmap.position(a), roadmap.position(b)) {
                    frame
                        .under
                        .push(capsule(p, q, 0.0, 0.9, [0.95, 0.95, 0.7, 0.3]));
                }
            }
            for m in roadmap.milestones() {
                if let Some(p) = roadmap.position(m) {
                    frame
                        .under
                        .push(capsule(p, p, 0.35, 1.5, [1.0, 0.95, 0.5, 0.9]));
                }
            }
        }

        // Paths.
        let polyline = |out: &mut Vec<Capsule>, pts: &[Vec2], r: f32, color: [f32; 4]| {
            for w in pts.windows(2) {
                out.push(capsule(w[0], w[1], r, 1.0, color));
            }
        };
        for a in world.agents() {
            let slipped = options.slip_paths && !a.route_before_slip().is_empty();
            if !(options.paths || slipped) || a.finished() {
                continue;
            }
            let route: Vec<Vec2> = a
                .planned_path(roadmap)
                .map(|p| {
                    p.milestones
                        .iter()
                        .filter_map(|&m| roadmap.position(m))
                        .collect()
                })
                .unwrap_or_default();
            if slipped {
                polyline(
                    &mut frame.under,
                    a.route_before_slip(),
                    0.35,
                    [0.95, 0.2, 0.15, 0.85],
                );
                polyline(&mut frame.under, &route, 0.35, [0.3, 0.95, 0.4, 0.85]);
            } else {
                polyline(&mut frame.under, &route, 0.3, rgba(a.color(), 0.6));
            }
        }

        // Holds: every milestone is a stone.
        let found: Vec<bool> = {
            let mut f = vec![false; roadmap.id_bound()];
            for a in world.agents() {
                for m in a.known_slippery() {
                    if let Some(x) = f.get_mut(m.index()) {
                        *x = true;
                    }
                }
            }
            f
        };
        let mut shown_slippery = Vec::new();
        for m in roadmap.milestones() {
            let Some(p) = roadmap.position(m) else {
                continue;
            };
            let h = hash(m.0);
            let authored = world.hold_at(m).and_then(|i| scenario.holds.get(i));
            let size = if authored.is_some() {
                HOLD_SIZE.0
            } else {
                HOLD_SIZE.1
            } * (0.85 + 0.3 * h);
            let finish = authored.is_some_and(|h| h.kind == HoldKind::Finish);
            let slippery = found[m.index()] || (options.reveal_slippery && world.is_slippery(m));
            if !options.stones && authored.is_none() && !slippery {
                continue;
            }
            let color = if finish {
                FINISH_GREEN
            } else if slippery {
                SLIPPERY_BLUE
            } else if authored.is_some() {
                // Hand-placed holds in a climbing-gym orange, so they stand out.
                let g = 0.1 * hash(m.0 ^ 0xABCD);
                [0.95 - g, 0.55 + g, 0.15]
            } else {
                let g = 0.5 + 0.15 * hash(m.0 ^ 0xABCD);
                [g + 0.08, g, g - 0.07]
            };
            // A dark contrast ring sets each hand-placed hold off the rock (the sampled
            // ones are the rock's own features).
            if authored.is_some() {
                frame
                    .under
                    .push(ring(p, size * 0.66, 0.5, rgba(HOLD_OUTLINE, 0.85)));
            }
            groups[Part::Hold.index()].push(placed(
                p,
                size,
                h * std::f32::consts::TAU,
                rgba(color, 1.0),
            ));
            if finish {
                frame
                    .under
                    .push(ring(p, size * 0.95, 0.6, rgba(FINISH_GREEN, 0.9)));
            }
            if slippery {
                frame
                    .under
                    .push(ring(p, size * 0.9, 0.4, rgba(SLIPPERY_BLUE, 0.9)));
                shown_slippery.push(p);
            }
        }

        // Climbers.
        for a in world.agents() {
            let body = a.body();
            let color = rgba(a.color(), 1.0);
            let spec = &a.spec().body;
            if options.stick_figures {
                for (p, q) in body.segments() {
                    frame.over.push(capsule(p, q, 0.35, 0.75, color));
                }
                for l in &body.limbs {
                    for &j in &l.chain.joint_positions() {
                        frame.over.push(capsule(j, j, 0.6, 0.75, color));
                    }
                }
                if let Some(head) = body.head() {
                    frame
                        .over
                        .push(capsule(body.neck, body.tail, 0.5, 0.75, color));
                    frame.over.push(ring(head, 2.4, 0.6, color));
                }
                continue;
            }
            for (li, l) in body.limbs.iter().enumerate() {
                let joints = l.chain.joint_positions();
                for w in joints.windows(2) {
                    groups[Part::Link.index()].push(along(w[0], w[1], LINK_THICKNESS, color));
                }
                for &j in &joints[1..joints.len() - 1] {
                    groups[Part::Joint.index()].push(placed(j, LINK_THICKNESS * 1.15, 0.0, color));
                }
                let end = joints[joints.len() - 1];
                let is_leg = matches!(spec, BodySpec::FourLimb { .. }) && li >= 2;
                if is_leg {
                    let side = if li == 2 { -1.0 } else { 1.0 };
                    groups[Part::Foot.index()].push(placed(
                        end,
                        3.0,
                        if side < 0.0 {
                            std::f32::consts::PI
                        } else {
                            0.0
                        },
                        color,
                    ));
                } else {
                    groups[Part::Hand.index()].push(placed(end, 2.3, 0.0, color));
                }
                if matches!(spec, BodySpec::Cartwheel { .. } | BodySpec::Worm { .. }) {
                    groups[Part::Hand.index()].push(placed(joints[0], 2.3, 0.0, color));
                }
            }
            if let Some(head) = body.head() {
                let up = (head - body.neck).try_normalize().unwrap_or(Vec2::Y);
                let tail = if body.tail.distance(body.neck) > 1e-3 {
                    body.tail
                } else {
                    body.neck - up * 9.0
                };
                groups[Part::Torso.index()].push(along(
                    body.neck + up * 0.8,
                    tail - up * 0.8,
                    5.0,
                    color,
                ));
                groups[Part::Head.index()].push(placed(head, 4.8, 0.0, color));
            }
        }

        // Particles.
        if options.particles {
            let mut n = 0u32;
            let mut push = |out: &mut Vec<Particle>, origin: Vec2, t0: f32, kind: u32| {
                n = n.wrapping_add(1);
                out.push(Particle {
                    origin: origin.to_array(),
                    t0,
                    seed: hash(n.wrapping_mul(31).wrapping_add(kind)),
                    kind,
                    _pad: [0; 3],
                });
            };
            if options.waterfall {
                for i in 0..WATERFALL_PARTICLES {
                    push(&mut frame.particles, Vec2::ZERO, hash(i as u32 ^ 0x77), 0);
                }
            }
            for &(at, t0) in &particles.bursts {
                let age = frame.time - t0;
                if (0.0..=DUST_LIFE).contains(&age) {
                    for _ in 0..DUST_PER_SLIP {
                        push(&mut frame.particles, at, t0, 1);
                    }
                }
            }
            for &p in &shown_slippery {
                for _ in 0..TRICKLE_PER_HOLD {
                    push(&mut frame.particles, p, 0.0, 2);
                }
            }
            let wind = frame.wind.length().min(1.0);
            let leaves = LEAVES.0 + ((LEAVES.1 - LEAVES.0) as f32 * wind) as usize;
            for i in 0..leaves {
                let origin =
                    bounds.0 + size * Vec2::new(hash(i as u32 * 2 + 901), hash(i as u32 * 2 + 902));
                push(&mut frame.particles, origin, 0.0, 3);
            }
        }

        let mut start = 0u32;
        for (i, g) in groups.iter_mut().enumerate() {
            let end = start + g.len() as u32;
            frame.part_ranges[i] = (start, end);
            frame.parts.append(g);
            start = end;
        }
        frame
    }

    /// How many capsules, model instances and particles it holds.
    #[must_use]
    pub fn counts(&self) -> FrameCounts {
        FrameCounts {
            capsules: self.under.len() + self.over.len(),
            parts: self.parts.len(),
            particles: self.particles.len(),
        }
    }

    /// The simulated time it shows.
    #[must_use]
    pub fn time(&self) -> f32 {
        self.time
    }

    /// Whether every position, size and colour it would draw is finite. A frame built from
    /// a sound world always is; the fuzz tests check it on every case.
    ///
    /// ```
    /// use agents::{Scenario, World};
    /// use render::{DrawOptions, Frame, Particles};
    /// let world = World::new(Scenario::crowd(3, true), 1)?;
    /// assert!(Frame::build(&world, &DrawOptions::default(), &Particles::default()).is_finite());
    /// # Ok::<(), agents::AgentError>(())
    /// ```
    #[must_use]
    pub fn is_finite(&self) -> bool {
        let all = |xs: &[f32]| xs.iter().all(|x| x.is_finite());
        all(bytemuck::cast_slice(&self.under))
            && all(bytemuck::cast_slice(&self.over))
            && all(bytemuck::cast_slice(&self.parts))
            && self
                .particles
                .iter()
                .all(|p| all(&p.origin) && p.t0.is_finite() && p.seed.is_finite())
            && self.time.is_finite()
            && self.wind.is_finite()
            && self.bounds.0.is_finite()
            && self.bounds.1.is_finite()
            && all(&self.waterfall)
    }
}
