//! The wgpu renderer of stick-solo: a rock wall drawn by a shader, holds as stones,
//! obstacles and their margins, the roadmap and paths as overlays, climbers from glTF
//! body parts (or plain stick figures) coloured by their energy, and particles
//! (a waterfall, dust, leaves in the wind) moving on the GPU.
//!
//! It reads the `agents` crate's state and never changes it:
//! 1. [`Frame::build`] reads a [`agents::World`] into instance lists;
//! 2. [`Renderer::prepare`] uploads them, [`Renderer::render`] draws into any texture view;
//! 3. [`Offscreen`] does both into an [`Image`], on a GPU or a software adapter.
//!
//! ```no_run
//! use agents::{Scenario, World};
//! use render::{Camera, DrawOptions, Frame, Models, Offscreen, Particles};
//! let world = World::new(Scenario::load("assets/walls/default.ron")?, 1)?;
//! let b = &world.scenario().bounds;
//! let camera = Camera::framing(b.min.into(), b.max.into(), 1280.0 / 800.0);
//! let mut offscreen = Offscreen::new(&Models::load("assets/models")?)?;
//! let frame = Frame::build(&world, &DrawOptions::default(), &Particles::default());
//! let image = offscreen.render(&frame, &camera, [1280, 800])?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod camera;
mod error;
mod gpu;
pub mod models;
mod png_io;
mod scene;

pub use camera::Camera;
pub use error::RenderError;
pub use gpu::{
    DrawStats, Gpu, Image, MAX_SIDE, OFFSCREEN_FORMAT, Offscreen, Renderer, SAMPLE_COUNT, SHADERS,
    check_shader,
};
pub use models::{Mesh, Models, Part};
pub use scene::{DUST_PER_SLIP, DrawOptions, Frame, FrameCounts, Particles, WATERFALL_PARTICLES};

/// The `wgpu` this crate draws with (the version egui-wgpu uses).
pub use wgpu;

/// The README's example, run as a doctest so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
