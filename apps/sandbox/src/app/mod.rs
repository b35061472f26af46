//! The sandbox window: an eframe app whose UI ([`ui::SandboxUi`]) lives in this library
//! so tests can drive it without a display.

pub mod canvas;
pub mod panels;
pub mod session;
pub mod sound;
pub mod ui;
pub mod view;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use agents::Scenario;
use render::Models;

use self::session::Session;
use self::sound::Audio;
use self::ui::SandboxUi;

/// How the window starts.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowOptions {
    /// The wall to open.
    pub wall: PathBuf,
    /// The seed.
    pub seed: u64,
    /// Save a screenshot here after `frames` frames, then exit.
    pub screenshot: Option<PathBuf>,
    /// Frames before the screenshot.
    pub frames: u32,
    /// No sound at all.
    pub mute: bool,
    /// Window size in points.
    pub size: [f32; 2],
    /// Instead of a wall file: `Scenario::crowd` with this many climbers (for timing).
    pub crowd: Option<usize>,
    /// Full quality even on a software adapter (no fast mode by itself).
    pub full_quality: bool,
}

impl WindowOptions {
    /// The default: the shipped default wall, seed 1.
    #[must_use]
    pub fn new(wall: PathBuf) -> Self {
        Self {
            wall,
            seed: 1,
            screenshot: None,
            frames: 60,
            crowd: None,
            mute: false,
            full_quality: false,
            size: [1280.0, 800.0],
        }
    }
}

/// Frames before a `--screenshot` run starts timing.
const WARM_UP: u32 = 10;

type ShotResult = Arc<Mutex<Option<Result<PathBuf, String>>>>;

/// The eframe app.
pub struct SandboxApp {
    ui: SandboxUi,
    screenshot: Option<(PathBuf, u32)>,
    frames: u32,
    requested: bool,
    closing: bool,
    started: std::time::Instant,
    shot: ShotResult,
}

impl std::fmt::Debug for SandboxApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SandboxApp")
            .field("ui", &self.ui)
            .finish_non_exhaustive()
    }
}

/// Writes an egui screenshot as a PNG.
fn save_shot(path: &std::path::Path, image: &egui::ColorImage) -> Result<PathBuf, String> {
    let rgba: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(egui::Color32::to_array)
        .collect();
    let img = render::Image {
        width: image.size[0] as u32,
        height: image.size[1] as u32,
        rgba,
    };
    img.save_png(path).map_err(|e| e.to_string())?;
    Ok(path.to_path_buf())
}

impl eframe::App for SandboxApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.ui.show(ui, frame.wgpu_render_state());
        self.frames += 1;
        if self.frames == WARM_UP {
            // Time steady frames only: the first ones compile shaders and fill caches.
            self.started = std::time::Instant::now();
            self.ui.totals = Default::default();
        }
        let ctx = ui.ctx().clone();
        // Closing with unsaved edits asks first; the answer "discard" closes for real.
        if ctx.input(|i| i.viewport().close_requested()) && !self.ui.request_quit() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
        }
        if self.ui.quit_now && !self.closing {
            self.closing = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if let Some((path, n)) = &self.screenshot {
            if self.frames >= *n && !self.requested {
                self.requested = true;
                let (path, slot) = (path.clone(), self.shot.clone());
                ctx.request_screenshot(move |image| {
                    let r = save_shot(&path, &image);
                    if let Ok(mut s) = slot.lock() {
                        *s = Some(r);
                    }
                });
            }
            let done = self.shot.lock().ok().and_then(|s| s.clone());
            if let Some(r) = done.filter(|_| !self.closing) {
                self.closing = true;
                match r {
                    Ok(p) => {
                        let (t, n) = self.ui.totals;
                        let n = n.max(1) as f32;
                        let steady = self.frames.saturating_sub(WARM_UP).max(1);
                        let wall = self.started.elapsed().as_secs_f32() * 1e3 / steady as f32;
                        println!("{}: screenshot after {} frames", p.display(), self.frames);
                        println!(
                            "frame {wall:.1} ms on average (CPU: simulation {:.2} ms, UI {:.2} ms, render {:.2} ms) with {} climbers",
                            t.simulation / n,
                            t.ui / n,
                            t.render / n,
                            self.ui.session.world.agents().len()
                        );
                        if let Some(state) = frame.wgpu_render_state() {
                            let info = state.adapter.get_info();
                            println!(
                                "view on {} ({:?}): {}",
                                info.name,
                                info.device_type,
                                if self.ui.canvas.fast {
                                    "fast mode, half resolution, no particles or sampled stones"
                                } else {
                                    "full quality"
                                }
                            );
                        }
                    }
                    Err(e) => eprintln!("{e}"),
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
        }
        ctx.request_repaint();
    }
}

/// Opens the window; returns when it closes.
///
/// # Errors
/// A message: the wall does not load, the models are broken, or no window can be opened.
pub fn run(options: &WindowOptions) -> Result<(), String> {
    let session = match options.crowd {
        Some(n) => Session::new(Scenario::crowd(n, false), None, options.seed)
            .map_err(|e| e.to_string())?,
        None => Session::open(&options.wall, options.seed).map_err(|e| {
            let m = e.to_string();
            let w = options.wall.display().to_string();
            if m.starts_with(&w) {
                m
            } else {
                format!("{w}: {m}")
            }
        })?,
    };
    let models = Models::load(crate::shots::models_dir(None)).map_err(|e| e.to_string())?;
    let mut session = session;
    let mut offer = None;
    if options.screenshot.is_none() {
        let path = session::default_autosave_path();
        offer = session::Autosave::read(&path).filter(|a| a.scenario != *session.world.scenario());
        session.autosave_path = Some(path);
    }
    let audio = if options.mute || options.screenshot.is_some() {
        Audio::silent("sound is off")
    } else {
        Audio::open()
    };
    let mut ui = SandboxUi::new(session).with_gpu(models).with_audio(audio);
    if options.full_quality {
        ui.keep_full_quality();
    }
    ui.autosave_offer = offer;
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("stick-solo sandbox")
            .with_inner_size(options.size),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let shot: ShotResult = Arc::new(Mutex::new(None));
    let app = SandboxApp {
        ui,
        screenshot: options
            .screenshot
            .clone()
            .map(|p| (p, options.frames.max(1))),
        frames: 0,
        requested: false,
        closing: false,
        started: std::time::Instant::now(),
        shot: shot.clone(),
    };
    eframe::run_native(
        "stick-solo sandbox",
        native,
        Box::new(move |_cc| Ok(Box::new(app))),
    )
    .map_err(|e| format!("could not open the window: {e}"))?;
    if let Some(Err(e)) = shot.lock().ok().and_then(|s| s.clone()) {
        return Err(e);
    }
    if options.screenshot.is_some() && shot.lock().ok().and_then(|s| s.clone()).is_none() {
        return Err("the window closed before the screenshot was taken".into());
    }
    Ok(())
}

/// The wall the window opens when none is given.
#[must_use]
pub fn default_wall() -> PathBuf {
    crate::shots::assets_dir().join("walls/default.ron")
}

/// A scenario's session for tests and tools (no autosave, no sound).
///
/// # Errors
/// The world's build error.
pub fn session_of(scenario: Scenario, seed: u64) -> Result<Session, agents::AgentError> {
    Session::new(scenario, None, seed)
}
