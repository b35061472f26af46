//! `sandbox render`: pictures of a climb, drawn offscreen (on a GPU or Mesa's software
//! adapter) to a PNG, a numbered PNG sequence, or an animated GIF.

use std::path::{Path, PathBuf};

use agents::{Scenario, World};
use render::{Camera, DrawOptions, Frame, Models, Offscreen, Particles};

/// Where `sandbox render` writes.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// One PNG of the scene at `at` seconds.
    Png(PathBuf),
    /// `frame-00000.png`, `frame-00001.png`, ... in a folder.
    Frames(PathBuf),
    /// An animated GIF.
    Gif(PathBuf),
}

/// Options of `sandbox render`.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// The scenario file.
    pub wall: PathBuf,
    /// What to write.
    pub output: Output,
    /// Simulated time of the picture (PNG) or of the first frame (sequences).
    pub at: f32,
    /// Image size in pixels; `None` picks 1280x800 (640x400 for a GIF).
    pub size: Option<[u32; 2]>,
    /// The world's seed.
    pub seed: u64,
    /// Frames per second of a sequence; `None` picks 30 for PNG frames, 15 for a GIF.
    pub fps: Option<f32>,
    /// The climber to frame, by name; `None` frames the whole wall (a PNG, or a wall
    /// with several climbers) or its one climber (a sequence of a single climber).
    pub follow: Option<String>,
    /// How much closer than the whole wall a followed climber is framed (default 3).
    pub zoom: f32,
    /// Simulated span of a sequence, in seconds: frames at `at`, `at + 1/fps`, ... up to
    /// `at + seconds`, or up to a second after the climb is over if that comes first.
    pub seconds: f32,
    /// What to draw.
    pub draw: DrawOptions,
    /// Where the models are; `None` looks in `assets/models` here, then in the
    /// workspace's.
    pub models: Option<PathBuf>,
}

impl RenderOptions {
    /// Default options for a wall and an output.
    #[must_use]
    pub fn new(wall: PathBuf, output: Output) -> Self {
        Self {
            wall,
            output,
            at: 0.0,
            size: None,
            seed: 1,
            fps: None,
            follow: None,
            zoom: 3.0,
            seconds: 60.0,
            draw: DrawOptions::default(),
            models: None,
        }
    }

    /// Frames per second: the one asked for, else 30 (15 for a GIF, which suits the web).
    #[must_use]
    pub fn frame_rate(&self) -> f32 {
        self.fps.unwrap_or(match self.output {
            Output::Gif(_) => 15.0,
            _ => 30.0,
        })
    }

    /// The image size used.
    #[must_use]
    pub fn image_size(&self) -> [u32; 2] {
        self.size.unwrap_or(match self.output {
            Output::Gif(_) => [640, 400],
            _ => [1280, 800],
        })
    }
}

/// The assets folder, by one rule: `$STICK_SOLO_ASSETS` if set, else `assets` in the
/// working directory if it is there, else the workspace's own (where the sandbox was
/// built). Walls are in its `walls`, models in its `models`.
///
/// ```
/// let assets = sandbox::shots::assets_dir();
/// assert!(assets.join("walls/default.ron").is_file());
/// ```
#[must_use]
pub fn assets_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("STICK_SOLO_ASSETS") {
        return PathBuf::from(d);
    }
    let here = PathBuf::from("assets");
    if here.join("walls").is_dir() {
        return here;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    // `crates/../..` spelled out is hard to read in a message: tidy it where it exists.
    built.canonicalize().unwrap_or(built)
}

/// The models folder: `dir` if given, else [`assets_dir`]`/models`.
#[must_use]
pub fn models_dir(dir: Option<&Path>) -> PathBuf {
    dir.map_or_else(|| assets_dir().join("models"), Path::to_path_buf)
}

/// Moves the camera only when `target` leaves the middle half of the picture, and then
/// only as far as brings it back in: between such moves the background stands still, so
/// a GIF stores little but the climber.
fn pan_to_keep(camera: &mut Camera, target: glam::Vec2, size: [u32; 2], world: &World) {
    let view = glam::Vec2::new(
        camera.half_height * size[0] as f32 / size[1] as f32,
        camera.half_height,
    );
    let d = target - camera.center;
    camera.center += d - d.clamp(-0.5 * view, 0.5 * view);
    // Show the wall rather than the dark beyond it, where the wall is larger than the view.
    let b = &world.scenario().bounds;
    let (lo, hi) = (
        glam::Vec2::from(b.min) + view,
        glam::Vec2::from(b.max) - view,
    );
    for k in 0..2 {
        if lo[k] <= hi[k] {
            camera.center[k] = camera.center[k].clamp(lo[k], hi[k]);
        }
    }
}

/// Colour difference (summed over R, G, B) under which a pixel counts as unchanged.
const GIF_UNCHANGED: i32 = 0;

/// One GIF frame of `rgba`, `shown` being what the GIF shows so far (empty at the first
/// frame): pixels that have not changed from it are left transparent, so each frame
/// stores only what moved and LZW packs the rest into long runs. The palette is
/// quantized per frame (NeuQuant) from the pixels that changed.
fn gif_frame(
    rgba: &mut [u8],
    shown: &mut Vec<u8>,
    size: [u32; 2],
    fps: f32,
) -> gif::Frame<'static> {
    if shown.len() == rgba.len() {
        for (px, old) in rgba.chunks_exact_mut(4).zip(shown.chunks_exact_mut(4)) {
            let d: i32 = (0..3)
                .map(|k| (i32::from(px[k]) - i32::from(old[k])).abs())
                .sum();
            if d <= GIF_UNCHANGED {
                px[3] = 0;
            } else {
                old.copy_from_slice(px);
            }
        }
    } else {
        shown.clear();
        shown.extend_from_slice(rgba);
    }
    let mut f = gif::Frame::from_rgba_speed(size[0] as u16, size[1] as u16, rgba, 10);
    f.delay = (100.0 / fps).round().max(1.0) as u16;
    f.dispose = gif::DisposalMethod::Keep;
    f
}

/// A camera framing the whole wall.
#[must_use]
pub fn wall_camera(world: &World, size: [u32; 2]) -> Camera {
    let b = &world.scenario().bounds;
    Camera::framing(
        glam::Vec2::new(b.min.0, b.min.1),
        glam::Vec2::new(b.max.0, b.max.1),
        size[0] as f32 / size[1].max(1) as f32,
    )
}

/// Simulated seconds [`advance`] goes on after the climb is over, for the particles.
pub const SETTLE_SECONDS: f32 = 1.0;

/// Steps `world` to simulated time `t`, feeding its events to `particles`; or, once every
/// climber is done or stuck, [`SETTLE_SECONDS`] past that, whatever `t` says.
pub fn advance(world: &mut World, particles: &mut Particles, t: f32) {
    let mut over_since = None;
    while world.time() + 1e-4 < t {
        if world.is_over() {
            let since = *over_since.get_or_insert(world.time());
            if world.time() >= since + SETTLE_SECONDS {
                break;
            }
        }
        world.tick();
        particles.observe(&world.drain_events());
    }
}

/// What `render` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// Images made.
    pub frames: usize,
    /// Simulated time of the last one.
    pub last_time: f32,
    /// The adapter used.
    pub adapter: String,
}

/// Renders as the options say.
///
/// # Errors
/// A message naming the file or setting at fault.
pub fn render(options: &RenderOptions) -> Result<Rendered, String> {
    let wall = options.wall.display().to_string();
    let scenario = Scenario::load(&options.wall).map_err(|e| {
        let m = e.to_string();
        if m.starts_with(&wall) {
            m
        } else {
            format!("{wall}: {m}")
        }
    })?;
    let mut world = World::new(scenario, options.seed).map_err(|e| format!("{wall}: {e}"))?;
    let size = options.image_size();
    let models = Models::load(models_dir(options.models.as_deref())).map_err(|e| e.to_string())?;
    let mut offscreen = Offscreen::new(&models).map_err(|e| e.to_string())?;
    let adapter = format!(
        "{} ({:?})",
        offscreen.gpu().info.name,
        offscreen.gpu().info.backend
    );
    let whole = wall_camera(&world, size);
    let sequence = !matches!(options.output, Output::Png(_));
    let followed = match &options.follow {
        Some(name) => Some(
            world
                .agents()
                .iter()
                .position(|a| a.name() == name)
                .ok_or_else(|| {
                    let names: Vec<&str> = world.agents().iter().map(agents::Agent::name).collect();
                    format!(
                        "{wall}: no climber named '{name}' (there are: {})",
                        names.join(", ")
                    )
                })?,
        ),
        None if sequence && world.agents().len() == 1 && options.zoom > 1.0 => Some(0),
        None => None,
    };
    let mut particles = Particles::default();
    advance(&mut world, &mut particles, options.at);
    let mut camera = whole;
    if let Some(i) = followed {
        camera.half_height = whole.half_height / options.zoom.max(1.0);
        camera.center = world.agents()[i].body().focus();
        let c = camera.center;
        pan_to_keep(&mut camera, c, size, &world);
    }
    let mut shoot = |world: &World, particles: &Particles, camera: &Camera| {
        let frame = Frame::build(world, &options.draw, particles);
        offscreen
            .render(&frame, camera, size)
            .map_err(|e| e.to_string())
    };
    match &options.output {
        Output::Png(path) => {
            let image = shoot(&world, &particles, &camera)?;
            image.save_png(path).map_err(|e| e.to_string())?;
            Ok(Rendered {
                frames: 1,
                last_time: world.time(),
                adapter,
            })
        }
        Output::Frames(dir) | Output::Gif(dir) => {
            let gif = matches!(options.output, Output::Gif(_));
            if !gif {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            let mut encoder = if gif {
                let file =
                    std::fs::File::create(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                let mut enc = gif::Encoder::new(
                    std::io::BufWriter::new(file),
                    size[0] as u16,
                    size[1] as u16,
                    &[],
                )
                .map_err(|e| format!("{}: {e}", dir.display()))?;
                enc.set_repeat(gif::Repeat::Infinite)
                    .map_err(|e| format!("{}: {e}", dir.display()))?;
                Some(enc)
            } else {
                None
            };
            let start = world.time();
            let fps = options.frame_rate();
            let mut frames = 0usize;
            let mut over_at: Option<f32> = None;
            let mut shown: Vec<u8> = Vec::new();
            loop {
                let t = start + frames as f32 / fps;
                if frames > 0 && t > start + options.seconds + 1e-4 {
                    break;
                }
                advance(&mut world, &mut particles, t);
                if let Some(i) = followed {
                    pan_to_keep(&mut camera, world.agents()[i].body().focus(), size, &world);
                }
                let mut image = shoot(&world, &particles, &camera)?;
                if let Some(enc) = encoder.as_mut() {
                    let f = gif_frame(&mut image.rgba, &mut shown, size, fps);
                    enc.write_frame(&f)
                        .map_err(|e| format!("{}: {e}", dir.display()))?;
                } else {
                    image
                        .save_png(&dir.join(format!("frame-{frames:05}.png")))
                        .map_err(|e| e.to_string())?;
                }
                frames += 1;
                if world.is_over() && over_at.is_none() {
                    over_at = Some(world.time());
                }
                if over_at.is_some_and(|o| world.time() >= o + 1.0) {
                    break;
                }
            }
            Ok(Rendered {
                frames,
                last_time: world.time(),
                adapter,
            })
        }
    }
}

/// Parses `WxH`.
///
/// ```
/// assert_eq!(sandbox::shots::parse_size("640x400"), Ok([640, 400]));
/// assert!(sandbox::shots::parse_size("640").is_err());
/// assert!(sandbox::shots::parse_size("0x400").is_err());
/// ```
///
/// # Errors
/// A message saying what is wrong.
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`--size` takes WIDTHxHEIGHT, such as 1280x800, not `{s}`"))?;
    let side = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| format!("`--size`: `{v}` is not a whole number"))?;
        if n == 0 || n > render::MAX_SIDE {
            return Err(format!(
                "`--size`: each side must be 1 to {} pixels, not {n}",
                render::MAX_SIDE
            ));
        }
        Ok(n)
    };
    Ok([side(w)?, side(h)?])
}
