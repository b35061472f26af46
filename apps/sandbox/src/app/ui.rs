//! The inspector and the wall view: everything the window shows, as one egui function
//! over a [`Session`], so tests drive it without a window (egui_kittest).

use std::path::PathBuf;
use std::time::Instant;

use agents::{
    AgentSpec, BodySpec, HoldKind, HoldSpec, ObstacleSpec, Phase, RoadmapSpec, Scenario, Tuning,
};
use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2 as EVec2};
use glam::Vec2;
use ik::Solver;
use render::{Camera, DrawOptions, Frame, Models};

use super::session::{Autosave, Session};
use super::sound::Audio;
use super::view::GpuView;

/// What a click or drag in the view does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// Select and drag holds and obstacles; drag empty rock to pan.
    Select,
    /// Click to add a hold.
    AddHold,
    /// Drag from the centre to draw a circle obstacle.
    Circle,
    /// Drag from one end to the other to draw a segment obstacle.
    Segment,
}

impl Tool {
    const ALL: [(Tool, &'static str); 4] = [
        (Tool::Select, "Select / move"),
        (Tool::AddHold, "Add hold"),
        (Tool::Circle, "Draw circle"),
        (Tool::Segment, "Draw segment"),
    ];
}

/// What is selected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Nothing.
    None,
    /// A scenario hold, by index.
    Hold(usize),
    /// An obstacle, by index.
    Obstacle(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Drag {
    Pan,
    Hold { index: usize, to: Vec2 },
    Obstacle { index: usize, from: Vec2, to: Vec2 },
    NewCircle { center: Vec2, to: Vec2 },
    NewSegment { a: Vec2, b: Vec2 },
}

/// CPU time of the latest frame, split by stage, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameTimes {
    /// Stepping the world.
    pub simulation: f32,
    /// Building the UI (inspector, plots, view interaction).
    pub ui: f32,
    /// Reading the world into a frame and encoding the GPU work.
    pub render: f32,
}

/// The whole window's state.
#[allow(clippy::struct_excessive_bools)] // independent switches of the window
pub struct SandboxUi {
    /// The model.
    pub session: Session,
    /// The overlays.
    pub draw: DrawOptions,
    /// The view's camera.
    pub camera: Camera,
    framed: bool,
    /// The active tool.
    pub tool: Tool,
    /// The selection.
    pub selection: Selection,
    /// The agent the camera follows.
    pub follow: Option<usize>,
    /// The wall file path field.
    pub path_text: String,
    /// Whether the help window is open.
    pub help_open: bool,
    /// Sound.
    pub audio: Audio,
    audio_said: bool,
    drag: Option<Drag>,
    /// Where the view was drawn in the latest frame.
    pub view_rect: Rect,
    new_body: usize,
    pending: Pending,
    race_walls: Vec<PathBuf>,
    race_pick: usize,
    gpu: Option<GpuView>,
    gpu_failed: bool,
    models: Option<Models>,
    /// The latest frame's CPU times.
    pub times: FrameTimes,
    /// 2-link configurations of the selected agent, for the configuration-space trail.
    trail: Vec<[f64; 2]>,
    /// The climber the inspector shows when there are many.
    pub inspect: usize,
    /// An autosaved wall left by an earlier run that differs from the one opened.
    pub autosave_offer: Option<Autosave>,
    /// Frames a second, smoothed.
    pub fps: f32,
    last_time: Option<f64>,
    /// Simulated seconds per real second, smoothed (the speed, unless frames are slow).
    pub real_time: f32,
    /// Draw the view at half resolution without particles: picked by itself on a software
    /// adapter (lavapipe, llvmpipe), switched in Overlays.
    pub fast: bool,
    fast_said: bool,
    /// Whether the plots take the wheel and drags (off: the panel scrolls over them).
    pub plots_zoom: bool,
    /// The climber whose colour sliders are open.
    colour_edit: Option<usize>,
    /// A link length being dragged or typed: the climber and its body as edited so far.
    link_edit: Option<(usize, BodySpec)>,
    /// What waits for the user to say whether unsaved edits may go.
    pub confirm: Option<Discard>,
    /// Set once the user has agreed to quit: the app closes the window.
    pub quit_now: bool,
    /// Frame times summed since the start, and the count (for `--screenshot` runs).
    pub totals: (FrameTimes, u32),
}

impl std::fmt::Debug for SandboxUi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SandboxUi")
            .field("session", &self.session)
            .finish_non_exhaustive()
    }
}

/// The inspector's width: fixed, so opening a section never moves the wall view.
pub const INSPECTOR_WIDTH: f32 = 340.0;
/// The height kept for the selection in the Wall section, so selecting something never
/// moves the controls below it.
const SELECTION_HEIGHT: f32 = 84.0;

/// Something that would throw away unsaved edits, waiting for the user's word.
#[derive(Debug, Clone, PartialEq)]
pub enum Discard {
    /// Opening this wall file (Open, or Start race).
    Open(PathBuf),
    /// Taking up the autosave offered.
    RestoreAutosave,
    /// Closing the window.
    Quit,
}

/// Settings that take effect only when the climb restarts ("Apply and restart"): the
/// sliders edit these, and the scenario changes only when they are applied.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    slip_probability: f32,
    roadmap: RoadmapSpec,
    /// A margin for every obstacle, once the slider has moved.
    margin: Option<f32>,
}

impl Pending {
    fn of(s: &Scenario) -> Self {
        Self {
            slip_probability: s.slip_probability,
            roadmap: s.roadmap,
            margin: None,
        }
    }
}

fn color(c: [f32; 3]) -> Color32 {
    Color32::from_rgb(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

/// The limbs' link lengths of a body, as editable lists (serial bodies: one list; two-arm:
/// the arm; four-limb: arm and leg).
fn limb_lists(body: &mut BodySpec) -> Vec<(&'static str, &mut Vec<f32>)> {
    match body {
        BodySpec::Cartwheel { links } | BodySpec::Worm { links } => vec![("links", links)],
        BodySpec::TwoArm { arm, .. } => vec![("arm links", arm)],
        BodySpec::FourLimb { arm, leg, .. } => vec![("arm links", arm), ("leg links", leg)],
    }
}

impl SandboxUi {
    /// The UI over a session, silent and without a GPU view until [`SandboxUi::with_gpu`].
    #[must_use]
    pub fn new(session: Session) -> Self {
        let pending = Pending::of(session.world.scenario());
        let path_text = session
            .path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        let walls_dir = crate::shots::assets_dir().join("walls");
        let mut race_walls: Vec<PathBuf> = std::fs::read_dir(&walls_dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                    .collect()
            })
            .unwrap_or_default();
        race_walls.sort();
        let race_pick = race_walls
            .iter()
            .position(|p| p.ends_with("race.ron"))
            .unwrap_or(0);
        Self {
            session,
            draw: DrawOptions::default(),
            camera: Camera::default(),
            framed: false,
            tool: Tool::Select,
            selection: Selection::None,
            follow: None,
            path_text,
            help_open: false,
            audio: Audio::silent("sound is off"),
            audio_said: true,
            drag: None,
            view_rect: Rect::NOTHING,
            new_body: 3,
            pending,
            race_walls,
            race_pick,
            gpu: None,
            gpu_failed: false,
            models: None,
            times: FrameTimes::default(),
            trail: Vec::new(),
            inspect: 0,
            autosave_offer: None,
            fps: 0.0,
            last_time: None,
            real_time: 1.0,
            fast: false,
            fast_said: false,
            plots_zoom: false,
            colour_edit: None,
            link_edit: None,
            confirm: None,
            quit_now: false,
            totals: (FrameTimes::default(), 0),
        }
    }

    /// Draws the wall with the `render` crate through eframe's wgpu device.
    #[must_use]
    pub fn with_gpu(mut self, models: Models) -> Self {
        self.models = Some(models);
        self
    }

    /// Keeps full quality on a software adapter too (no fast mode by itself).
    pub fn keep_full_quality(&mut self) {
        self.fast = false;
        self.fast_said = true;
    }

    /// Plays sounds on this output (says once if there is none).
    #[must_use]
    pub fn with_audio(mut self, audio: Audio) -> Self {
        self.audio_said = audio.unavailable.is_none();
        self.audio = audio;
        self
    }

    fn after_world_change(&mut self) {
        self.pending = Pending::of(self.session.world.scenario());
        self.trail.clear();
        if let Selection::Hold(i) = self.selection
            && i >= self.session.world.scenario().holds.len()
        {
            self.selection = Selection::None;
        }
        if let Selection::Obstacle(i) = self.selection
            && i >= self.session.world.scenario().obstacles.len()
        {
            self.selection = Selection::None;
        }
    }

    /// Shows the window's contents for one frame. `gpu` is eframe's wgpu state, if any.
    pub fn show(&mut self, ui: &mut egui::Ui, gpu: Option<&egui_wgpu::RenderState>) {
        let start = Instant::now();
        // A slow frame (software rendering) still advances its real time, up to a
        // quarter second, so speed 1 stays real time down to 4 frames a second.
        // The clock's own step between frames (egui's `stable_dt` smooths slow frames
        // away, which would hide them).
        let now = ui.input(|i| i.time);
        let measured = self.last_time.map(|t| (now - t) as f32);
        let real = measured.unwrap_or_else(|| ui.input(|i| i.stable_dt));
        self.last_time = Some(now);
        let dt = real.min(0.25);
        let before = self.session.world.time();
        self.session.advance(dt);
        if let Some(real) = measured.filter(|r| r.is_finite() && *r > 0.0) {
            let k = 0.2;
            self.fps = if self.fps > 0.0 {
                (1.0 - k) * self.fps + k / real
            } else {
                1.0 / real
            };
            if self.session.playing {
                let factor = (self.session.world.time() - before) / real;
                self.real_time = (1.0 - k) * self.real_time + k * factor;
            } else {
                self.real_time = self.session.speed;
            }
        }
        self.audio.play(&self.session.events);
        let _ = self.session.autosave(Instant::now());
        if !self.audio_said {
            self.audio_said = true;
            if let Some(why) = self.audio.unavailable.clone() {
                self.session.say(why, false);
            }
        }
        let sim = start.elapsed();
        self.shortcuts(ui);
        egui::Panel::top("toolbar").show(ui, |ui| {
            self.toolbar(ui);
            self.autosave_banner(ui);
        });
        egui::Panel::bottom("status").show(ui, |ui| self.status_line(ui));
        egui::Panel::right("inspector")
            .resizable(false)
            .exact_size(INSPECTOR_WIDTH)
            .show(ui, |ui| {
                // Both ways, so content wider than the panel scrolls instead of widening it.
                egui::ScrollArea::both()
                    .auto_shrink([false, false])
                    .show(ui, |ui| self.inspector(ui));
            });
        let mut render_time = std::time::Duration::ZERO;
        egui::CentralPanel::no_frame().show(ui, |ui| render_time = self.view(ui, gpu));
        if self.help_open {
            self.help(ui);
        }
        self.confirm_window(ui);
        let total = start.elapsed();
        self.times = FrameTimes {
            simulation: sim.as_secs_f32() * 1e3,
            render: render_time.as_secs_f32() * 1e3,
            ui: total
                .saturating_sub(sim)
                .saturating_sub(render_time)
                .as_secs_f32()
                * 1e3,
        };
        let (t, n) = &mut self.totals;
        t.simulation += self.times.simulation;
        t.ui += self.times.ui;
        t.render += self.times.render;
        *n += 1;
    }

    fn shortcuts(&mut self, ui: &egui::Ui) {
        use egui::{Key, Modifiers};
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let (
            space,
            step,
            restart,
            mute,
            help,
            faster,
            slower,
            del,
            undo,
            redo,
            redo2,
            save,
            follow,
        ) = ui.input_mut(|i| {
            // Counted, not merged: at a few frames a second, two quick presses arrive in
            // one frame and both count.
            let mut n = |m, k| i.count_and_consume_key(m, k);
            (
                n(Modifiers::NONE, Key::Space) % 2 == 1,
                n(Modifiers::NONE, Key::Period),
                n(Modifiers::NONE, Key::R) > 0,
                n(Modifiers::NONE, Key::M) % 2 == 1,
                (n(Modifiers::NONE, Key::F1) + n(Modifiers::NONE, Key::H)) % 2 == 1,
                n(Modifiers::NONE, Key::Plus) + n(Modifiers::NONE, Key::Equals),
                n(Modifiers::NONE, Key::Minus),
                n(Modifiers::NONE, Key::Delete) > 0,
                n(Modifiers::COMMAND, Key::Z),
                n(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z),
                n(Modifiers::COMMAND, Key::Y),
                n(Modifiers::COMMAND, Key::S) > 0,
                n(Modifiers::NONE, Key::F) % 2 == 1,
            )
        });
        let tools = ui.input_mut(|i| {
            [Key::Num1, Key::Num2, Key::Num3, Key::Num4].map(|k| i.consume_key(Modifiers::NONE, k))
        });
        if space {
            self.session.playing = !self.session.playing;
        }
        if step > 0 {
            self.session.playing = false;
            for _ in 0..step {
                self.session.single_step();
            }
        }
        if restart {
            self.session.restart();
            self.after_world_change();
        }
        if mute {
            self.audio.muted = !self.audio.muted;
        }
        if help {
            self.help_open = !self.help_open;
        }
        for _ in 0..faster {
            self.session.speed = (self.session.speed * 2.0).min(10.0);
        }
        for _ in 0..slower {
            self.session.speed = (self.session.speed / 2.0).max(0.1);
        }
        if del {
            self.delete_selection();
        }
        for _ in 0..undo {
            self.session.undo();
        }
        for _ in 0..redo + redo2 {
            self.session.redo();
        }
        if undo + redo + redo2 > 0 {
            self.after_world_change();
        }
        if save {
            self.save();
        }
        if follow {
            self.follow = match self.follow {
                Some(_) => None,
                None => (!self.session.world.agents().is_empty()).then_some(0),
            };
        }
        for (k, on) in tools.iter().enumerate() {
            if *on {
                self.tool = Tool::ALL[k].0;
            }
        }
    }

    fn save(&mut self) {
        let typed = self.path_text.trim();
        let path = (!typed.is_empty()).then(|| PathBuf::from(typed));
        match self.session.save(path.as_deref()) {
            Ok(p) => self.path_text = p.display().to_string(),
            Err(e) => self.session.say(e, true),
        }
    }

    fn open(&mut self) {
        let typed = self.path_text.trim().to_owned();
        if typed.is_empty() {
            self.session
                .say("type the path of a wall file to open", true);
            return;
        }
        self.ask_or(Discard::Open(PathBuf::from(typed)));
    }

    /// Does `action` now when nothing unsaved would be lost, else asks first.
    fn ask_or(&mut self, action: Discard) {
        if self.session.is_dirty() {
            self.confirm = Some(action);
        } else {
            self.carry_out(action);
        }
    }

    /// Asks before the window closes with unsaved edits; `true` when it may close now.
    pub fn request_quit(&mut self) -> bool {
        if self.quit_now || !self.session.is_dirty() {
            return true;
        }
        self.confirm = Some(Discard::Quit);
        false
    }

    fn carry_out(&mut self, action: Discard) {
        match action {
            Discard::Open(path) => {
                if self.session.open_in_place(&path) {
                    self.framed = false;
                    self.selection = Selection::None;
                    self.after_world_change();
                } else {
                    // Save goes on targeting the wall still open, never the broken file.
                    self.path_text = self
                        .session
                        .path
                        .as_ref()
                        .map(|p| p.display().to_string())
                        .unwrap_or_default();
                }
            }
            Discard::RestoreAutosave => {
                if let Some(offer) = self.autosave_offer.take()
                    && self.session.restore_autosave(offer)
                {
                    if let Some(p) = &self.session.path {
                        self.path_text = p.display().to_string();
                    }
                    let to = self.path_text.clone();
                    self.session.say(
                        if to.is_empty() {
                            "restored the autosaved wall (type a path and save it to keep it)"
                                .to_owned()
                        } else {
                            format!("restored the autosaved wall; Save writes it to {to}")
                        },
                        false,
                    );
                    self.after_world_change();
                }
            }
            Discard::Quit => self.quit_now = true,
        }
    }

    /// The question before unsaved edits are thrown away.
    fn confirm_window(&mut self, ui: &egui::Ui) {
        let Some(action) = self.confirm.clone() else {
            return;
        };
        let what = match &action {
            Discard::Open(p) => format!("Open {}", p.display()),
            Discard::RestoreAutosave => "Restore the autosave".to_owned(),
            Discard::Quit => "Quit".to_owned(),
        };
        let mut answer = None;
        egui::Window::new("Unsaved edits")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, EVec2::ZERO)
            .show(ui.ctx(), |ui| {
                ui.label(format!(
                    "The wall has edits that are not saved. {what} and lose them?"
                ));
                ui.horizontal(|ui| {
                    let target = self.session.path.as_ref().map(|p| p.display().to_string());
                    if let Some(t) = &target
                        && ui
                            .button("Save first")
                            .on_hover_text(format!("save to {t}, then go on"))
                            .clicked()
                    {
                        answer = Some(1);
                    }
                    if ui.button("Discard edits").clicked() {
                        answer = Some(2);
                    }
                    if ui.button("Cancel").clicked() {
                        answer = Some(0);
                    }
                });
            });
        match answer {
            Some(1) => {
                self.confirm = None;
                match self.session.save(None) {
                    Ok(_) => self.carry_out(action),
                    Err(e) => self.session.say(e, true),
                }
            }
            Some(2) => {
                self.confirm = None;
                self.carry_out(action);
            }
            Some(_) => self.confirm = None,
            None => {}
        }
    }

    fn delete_selection(&mut self) {
        match self.selection {
            Selection::Hold(i) => {
                if self.session.edit(|w| w.remove_hold(i)).is_some() {
                    self.selection = Selection::None;
                }
            }
            Selection::Obstacle(i) => {
                if self.session.edit(|w| w.remove_obstacle(i)).is_some() {
                    self.selection = Selection::None;
                }
            }
            Selection::None => {}
        }
        self.after_world_change();
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        // One row at any width from 1024: the path field and the speed slider give way.
        ui.horizontal(|ui| {
            let narrow = ui.available_width() < 1200.0;
            ui.spacing_mut().slider_width = if narrow { 90.0 } else { 150.0 };
            let dirty = if self.session.is_dirty() { " *" } else { "" };
            ui.label(format!("wall{dirty}"));
            ui.add(
                egui::TextEdit::singleline(&mut self.path_text)
                    .desired_width(if narrow { 150.0 } else { 220.0 })
                    .hint_text("path/to/wall.ron"),
            );
            if ui.button("Open").clicked() {
                self.open();
            }
            if ui
                .button("Save")
                .on_hover_text("Ctrl+S; written to a temporary file, then renamed")
                .clicked()
            {
                self.save();
            }
            ui.separator();
            if ui
                .add_enabled(self.session.can_undo(), egui::Button::new("Undo"))
                .clicked()
            {
                self.session.undo();
                self.after_world_change();
            }
            if ui
                .add_enabled(self.session.can_redo(), egui::Button::new("Redo"))
                .clicked()
            {
                self.session.redo();
                self.after_world_change();
            }
            ui.separator();
            let play = if self.session.playing {
                "Pause"
            } else {
                "Play"
            };
            if ui.button(play).clicked() {
                self.session.playing = !self.session.playing;
            }
            if ui.button("Step").clicked() {
                self.session.playing = false;
                self.session.single_step();
            }
            if ui.button("Restart").clicked() {
                self.session.restart();
                self.after_world_change();
            }
            ui.add(
                egui::Slider::new(&mut self.session.speed, 0.1..=10.0)
                    .logarithmic(true)
                    .text("speed"),
            );
            let mut seed = self.session.seed;
            if ui
                .add(egui::DragValue::new(&mut seed).prefix("seed "))
                .changed()
            {
                self.session.seed = seed;
                self.session.restart();
                self.after_world_change();
            }
            ui.separator();
            ui.checkbox(&mut self.audio.muted, "mute");
            if ui.button("Help").clicked() {
                self.help_open = !self.help_open;
            }
        });
    }

    fn autosave_banner(&mut self, ui: &mut egui::Ui) {
        let Some(offer) = &self.autosave_offer else {
            return;
        };
        let mut choice = None;
        ui.horizontal(|ui| {
            ui.colored_label(
                Color32::from_rgb(255, 200, 90),
                format!(
                    "An autosaved wall \"{}\" from an earlier run is not the one opened.",
                    offer.scenario.name
                ),
            );
            if ui.button("Restore autosave").clicked() {
                choice = Some(true);
            }
            if ui.button("Discard autosave").clicked() {
                choice = Some(false);
            }
        });
        match choice {
            Some(true) => self.ask_or(Discard::RestoreAutosave),
            Some(false) => self.autosave_offer = None,
            None => {}
        }
    }

    fn status_line(&mut self, ui: &mut egui::Ui) {
        // The message first, on its own row, so it is never cut off.
        if let Some(s) = self
            .session
            .status
            .as_ref()
            .filter(|s| s.shown(Instant::now()))
        {
            let c = if s.error {
                Color32::from_rgb(255, 110, 90)
            } else {
                ui.visuals().text_color()
            };
            ui.add(egui::Label::new(egui::RichText::new(&s.text).color(c)).wrap());
        }
        ui.horizontal(|ui| {
            let w = &self.session.world;
            ui.label(format!("t = {:.1} s", w.time()));
            ui.separator();
            ui.label(format!(
                "{} milestones, {} edges",
                w.roadmap().milestone_count(),
                w.roadmap().edge_count()
            ));
            ui.separator();
            ui.label(format!("{:.1} fps", self.fps));
            if self.session.playing && self.real_time < 0.9 * self.session.speed {
                ui.colored_label(
                    Color32::from_rgb(255, 200, 90),
                    format!(
                        "behind: {:.2}x real time (speed {:.2}); frames are too slow",
                        self.real_time, self.session.speed
                    ),
                );
            }
            ui.separator();
            ui.label(format!(
                "CPU: sim {:.1} ms · ui {:.1} ms · render {:.1} ms",
                self.times.simulation, self.times.ui, self.times.render
            ));
        });
    }

    fn inspector(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Wall")
            .default_open(true)
            .show(ui, |ui| self.wall_panel(ui));
        egui::CollapsingHeader::new("Agents")
            .default_open(true)
            .show(ui, |ui| self.agents_panel(ui));
        egui::CollapsingHeader::new("Environment")
            .default_open(true)
            .show(ui, |ui| self.environment_panel(ui));
        egui::CollapsingHeader::new("Overlays")
            .default_open(false)
            .show(ui, |ui| self.overlays_panel(ui));
        egui::CollapsingHeader::new("Plots")
            .default_open(true)
            .show(ui, |ui| self.plots(ui));
        egui::CollapsingHeader::new("Race")
            .default_open(false)
            .show(ui, |ui| self.race_panel(ui));
    }

    fn wall_panel(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            for (tool, name) in Tool::ALL {
                ui.selectable_value(&mut self.tool, tool, name);
            }
        });
        ui.label("Right-click a hold or obstacle to delete it; Delete removes the selection.");
        let width = ui.available_width();
        ui.allocate_ui(EVec2::new(width, SELECTION_HEIGHT), |ui| {
            ui.set_min_size(EVec2::new(width, SELECTION_HEIGHT));
            self.selection_box(ui);
        });
    }

    /// The selected hold or obstacle, in the fixed area the Wall section keeps for it.
    fn selection_box(&mut self, ui: &mut egui::Ui) {
        match self.selection {
            Selection::Hold(i) => {
                let Some(hold) = self.session.world.scenario().holds.get(i).copied() else {
                    return;
                };
                ui.label(format!(
                    "hold {i} at ({:.1}, {:.1})",
                    hold.pos.0, hold.pos.1
                ));
                ui.horizontal(|ui| {
                    for (kind, name) in [
                        (HoldKind::Normal, "normal"),
                        (HoldKind::Slippery, "slippery"),
                        (HoldKind::Finish, "finish"),
                    ] {
                        if ui.selectable_label(hold.kind == kind, name).clicked()
                            && hold.kind != kind
                        {
                            let finish = self.session.world.finish().index();
                            if self.session.edit(|w| w.set_hold_kind(i, kind)).is_some()
                                && kind == HoldKind::Finish
                            {
                                self.session.say(
                                    format!(
                                        "the finish moved from hold {finish} to hold {i}; every climber replans"
                                    ),
                                    false,
                                );
                            }
                        }
                    }
                });
                if ui.button("Delete hold").clicked() {
                    self.delete_selection();
                }
            }
            Selection::Obstacle(i) => {
                let Some(o) = self.session.world.scenario().obstacles.get(i).copied() else {
                    return;
                };
                let mut margin = o.margin();
                ui.label(format!("obstacle {i}"));
                let r = ui.add(egui::Slider::new(&mut margin, 0.0..=10.0).text("margin"));
                if r.drag_stopped() || (r.changed() && !r.dragged()) {
                    let new = o.with_margin(margin);
                    self.session.edit(|w| w.replace_obstacle(i, new));
                }
                if ui.button("Delete obstacle").clicked() {
                    self.delete_selection();
                }
            }
            Selection::None => {
                ui.label("Click a hold or obstacle to select it.");
            }
        }
    }

    fn agents_panel(&mut self, ui: &mut egui::Ui) {
        let n = self.session.world.agents().len();
        let mut remove = None;
        // A crowd is inspected one climber at a time.
        let shown = if n <= 8 {
            0..n
        } else {
            self.inspect = self.inspect.min(n - 1);
            ui.horizontal(|ui| {
                ui.label(format!("{n} climbers; inspect"));
                ui.add(egui::DragValue::new(&mut self.inspect).range(0..=n - 1));
            });
            self.inspect..self.inspect + 1
        };
        for i in shown {
            let a = &self.session.world.agents()[i];
            let (name, phase, solver, energy, max_energy, base) = (
                a.name().to_owned(),
                a.phase().clone(),
                a.solver(),
                a.energy(),
                a.max_energy(),
                a.spec().color.unwrap_or(a.color()),
            );
            let body = a.spec().body.clone();
            ui.push_id(i, |ui| {
                ui.group(|ui| {
                    ui.horizontal(|ui| {
                        let (rect, _) = ui.allocate_exact_size(EVec2::splat(12.0), Sense::hover());
                        // The climber's own colour; the view tints it by energy.
                        ui.painter().rect_filled(rect, 2.0, color(base));
                        ui.strong(&name);
                        ui.label(format!("{} · {}", body.kind_name(), phase_name(&phase)));
                    });
                    // Solver: every solver the ik crate has.
                    ui.horizontal_wrapped(|ui| {
                        ui.label("solver");
                        for s in Solver::ALL {
                            if ui.selectable_label(solver == s, s.name()).clicked() && solver != s {
                                self.session.edit(|w| w.set_solver(i, s));
                            }
                        }
                    });
                    // Link counts and lengths: the body rebuilds live. A length being
                    // dragged or typed lives in `link_edit` until it is let go.
                    let mut edited = match &self.link_edit {
                        Some((j, b)) if *j == i => b.clone(),
                        _ => body.clone(),
                    };
                    let mut changed = false;
                    let mut editing = false;
                    for (label, links) in limb_lists(&mut edited) {
                        ui.horizontal(|ui| {
                            ui.label(format!("{label}: {}", links.len()));
                            if ui.button("- link").clicked() && links.len() > 1 {
                                links.pop();
                                changed = true;
                            }
                            if ui.button("+ link").clicked()
                                && links.len() < ik::batch::ChainBatch::MAX_LINKS
                            {
                                let last = links.last().copied().unwrap_or(5.0);
                                links.push(last);
                                changed = true;
                            }
                        });
                        ui.horizontal_wrapped(|ui| {
                            for (k, l) in links.iter_mut().enumerate() {
                                let r = ui.add(
                                    egui::DragValue::new(l)
                                        .range(0.5..=40.0)
                                        .speed(0.1)
                                        .prefix(format!("{k}: ")),
                                );
                                if r.drag_stopped() || r.lost_focus() {
                                    changed = true;
                                } else if r.dragged() || r.has_focus() {
                                    editing = true;
                                }
                            }
                        });
                    }
                    if changed {
                        self.link_edit = None;
                        self.session.edit(|w| w.set_body(i, edited));
                    } else if editing {
                        self.link_edit = Some((i, edited));
                    } else if self.link_edit.as_ref().is_some_and(|(j, _)| *j == i) {
                        self.link_edit = None;
                    }
                    // Energy: set it, watch it drain, see the rest.
                    let mut e = energy;
                    let r = ui.add(egui::Slider::new(&mut e, 0.0..=max_energy).text("energy"));
                    if r.changed() {
                        self.session.edit(|w| w.set_energy(i, e));
                    }
                    ui.add(egui::ProgressBar::new(energy / max_energy.max(1e-6)).text(
                        if matches!(phase, Phase::Rest) {
                            "resting"
                        } else {
                            ""
                        },
                    ));
                    ui.horizontal(|ui| {
                        // A swatch that opens three sliders (egui's own picker has a
                        // clipboard button whose glyph the default fonts lack).
                        let (rect, swatch) =
                            ui.allocate_exact_size(EVec2::new(28.0, 16.0), Sense::click());
                        ui.painter().rect_filled(rect, 3.0, color(base));
                        if swatch.on_hover_text("edit the colour").clicked() {
                            self.colour_edit = if self.colour_edit == Some(i) {
                                None
                            } else {
                                Some(i)
                            };
                        }
                        ui.label("colour");
                        if ui.button("Follow").clicked() {
                            self.follow = Some(i);
                        }
                        if n > 1 && ui.button("Remove").clicked() {
                            remove = Some(i);
                        }
                    });
                    if self.colour_edit == Some(i) {
                        let mut c = base;
                        let mut done = false;
                        for (k, name) in ["red", "green", "blue"].iter().enumerate() {
                            let r = ui.add(egui::Slider::new(&mut c[k], 0.0..=1.0).text(*name));
                            done |= r.changed();
                        }
                        if done {
                            self.session.edit(|w| w.set_color(i, c));
                        }
                    }
                });
            });
        }
        if let Some(i) = remove {
            let mut s = self.session.world.scenario().clone();
            let gone = s.agents.remove(i).name;
            if self.session.rebuild(s) {
                self.follow = None;
                self.session
                    .say(format!("removed {gone}; the climb restarted"), false);
                self.after_world_change();
            }
        }
        ui.horizontal(|ui| {
            egui::ComboBox::new("new body", "body kind")
                .selected_text(BodySpec::KINDS[self.new_body])
                .show_ui(ui, |ui| {
                    for (k, name) in BodySpec::KINDS.iter().enumerate() {
                        ui.selectable_value(&mut self.new_body, k, *name);
                    }
                });
            if ui.button("Add agent").clicked() {
                self.add_agent();
            }
        });
    }

    fn add_agent(&mut self) {
        let mut s = self.session.world.scenario().clone();
        let Some(start) = s
            .holds
            .iter()
            .filter(|h| h.kind == HoldKind::Normal)
            .min_by(|a, b| a.pos.1.total_cmp(&b.pos.1))
            .map(|h| h.pos)
        else {
            self.session
                .say("add a normal hold for the new climber to start on", true);
            return;
        };
        let kind = BodySpec::KINDS[self.new_body.min(BodySpec::KINDS.len() - 1)];
        let Some(body) = BodySpec::example(kind) else {
            return;
        };
        let name = format!("climber {}", s.agents.len() + 1);
        s.agents.push(AgentSpec {
            name: name.clone(),
            body,
            solver: "jacobian_transpose".into(),
            start,
            energy: 100.0,
            color: None,
            tuning: Tuning::default(),
        });
        if self.session.rebuild(s) {
            self.session.say(
                format!(
                    "added {name} on the lowest hold ({:.1}, {:.1}); the climb restarted",
                    start.0, start.1
                ),
                false,
            );
            self.after_world_change();
        }
    }

    /// The margin the Environment panel shows: the one set there, else the largest of the
    /// wall's obstacles, else 1. Obstacles drawn with the mouse get it.
    fn drawing_margin(&self) -> f32 {
        self.pending.margin.unwrap_or_else(|| {
            self.session
                .world
                .scenario()
                .obstacles
                .iter()
                .map(ObstacleSpec::margin)
                .reduce(f32::max)
                .unwrap_or(1.0)
        })
    }

    fn environment_panel(&mut self, ui: &mut egui::Ui) {
        let wind = self.session.world.scenario().wind;
        let (mut strength, mut direction) = (wind.strength, wind.direction);
        let a = ui.add(egui::Slider::new(&mut strength, 0.0..=2.0).text("wind strength"));
        let b = ui.add(
            egui::Slider::new(&mut direction, -std::f32::consts::PI..=std::f32::consts::PI)
                .text("wind direction"),
        );
        if (a.changed() || b.changed())
            && let Err(e) = self.session.world.set_wind(strength, direction)
        {
            self.session.say(e.to_string(), true);
        }
        ui.separator();
        ui.label("Changes below restart the climb:");
        let p = &mut self.pending;
        ui.add(egui::Slider::new(&mut p.slip_probability, 0.0..=0.5).text("slip probability"));
        ui.add(egui::Slider::new(&mut p.roadmap.samples, 0..=5000).text("samples"));
        ui.add(egui::Slider::new(&mut p.roadmap.min_edge, 0.0..=20.0).text("min edge"));
        ui.add(egui::Slider::new(&mut p.roadmap.max_edge, 1.0..=40.0).text("max edge"));
        let mut margin = self.drawing_margin();
        if ui
            .add(egui::Slider::new(&mut margin, 0.0..=10.0).text("obstacle margin"))
            .on_hover_text("obstacles drawn from now on get it; Apply gives it to all")
            .changed()
        {
            self.pending.margin = Some(margin);
        }
        if ui.button("Apply and restart").clicked() {
            let mut s = self.session.world.scenario().clone();
            s.slip_probability = self.pending.slip_probability;
            s.roadmap = self.pending.roadmap;
            if let Some(m) = self.pending.margin {
                for o in &mut s.obstacles {
                    *o = o.with_margin(m);
                }
            }
            if self.session.rebuild(s) {
                self.after_world_change();
            } else {
                // Refused: the fields go back to what is in force.
                self.pending = Pending::of(self.session.world.scenario());
            }
        }
    }

    fn overlays_panel(&mut self, ui: &mut egui::Ui) {
        ui.checkbox(&mut self.fast, "fast mode").on_hover_text(
            "half resolution, no particles, no sampled stones: for software rendering",
        );
        let d = &mut self.draw;
        ui.checkbox(&mut d.roadmap, "roadmap");
        ui.checkbox(&mut d.paths, "planned paths");
        ui.checkbox(&mut d.slip_paths, "path before and after a slip");
        ui.checkbox(&mut d.margins, "obstacle margins");
        ui.checkbox(&mut d.stick_figures, "stick figures");
        ui.checkbox(&mut d.particles, "particles");
        ui.checkbox(&mut d.waterfall, "waterfall");
        ui.checkbox(&mut d.reveal_slippery, "reveal slippery holds");
        ui.horizontal_wrapped(|ui| {
            ui.label("follow");
            let names: Vec<String> = self
                .session
                .world
                .agents()
                .iter()
                .map(|a| a.name().to_owned())
                .collect();
            egui::ComboBox::new("follow", "camera target")
                .selected_text(
                    self.follow
                        .and_then(|i| names.get(i).cloned())
                        .unwrap_or_else(|| "nobody".into()),
                )
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut self.follow, None, "nobody");
                    for (i, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.follow, Some(i), n);
                    }
                });
            if ui.button("Frame the wall").clicked() {
                self.framed = false;
                self.follow = None;
            }
        });
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        use egui_plot::{Line, Plot, PlotPoints, Points};
        ui.checkbox(&mut self.plots_zoom, "pan and zoom the plots")
            .on_hover_text("off: the wheel scrolls the panel, and the plots fit their data");
        let zoom = self.plots_zoom;
        let world = &self.session.world;
        if let Some((i, (now, goal))) = world
            .agents()
            .iter()
            .enumerate()
            .find_map(|(i, a)| a.configuration().map(|c| (i, c)))
        {
            let p = [f64::from(now[0]), f64::from(now[1])];
            if self.trail.last() != Some(&p) {
                self.trail.push(p);
                if self.trail.len() > 400 {
                    self.trail.remove(0);
                }
            }
            ui.label(format!(
                "configuration space of {} (θ₁, θ₂)",
                world.agents()[i].name()
            ));
            let trail = self.trail.clone();
            Plot::new("cspace")
                .height(160.0)
                .data_aspect(1.0)
                .allow_zoom(zoom)
                .allow_scroll(zoom)
                .allow_drag(zoom)
                .allow_boxed_zoom(zoom)
                .show(ui, |plot| {
                    plot.line(Line::new("path", PlotPoints::from(trail)));
                    plot.points(Points::new("now", PlotPoints::from(vec![p])).radius(4.0));
                    if let Some(g) = goal {
                        plot.points(
                            Points::new(
                                "goal",
                                PlotPoints::from(vec![[f64::from(g[0]), f64::from(g[1])]]),
                            )
                            .radius(4.0)
                            .shape(egui_plot::MarkerShape::Cross),
                        );
                    }
                });
        } else {
            ui.label("The configuration-space plot (θ₁, θ₂) shows a climber with 2-link limbs; none here has them.");
        }
        let series = &self.session.series;
        let zoom = self.plots_zoom;
        time_plot(ui, "energy over time", world, series, zoom, |s| &s.energy);
        time_plot(ui, "IK residual over time", world, series, zoom, |s| {
            &s.residual
        });
    }

    fn race_panel(&mut self, ui: &mut egui::Ui) {
        if !self.race_walls.is_empty() {
            let names: Vec<String> = self
                .race_walls
                .iter()
                .map(|p| {
                    p.file_name()
                        .map(|f| f.to_string_lossy().into_owned())
                        .unwrap_or_default()
                })
                .collect();
            egui::ComboBox::new("race wall", "race wall")
                .selected_text(names.get(self.race_pick).cloned().unwrap_or_default())
                .show_ui(ui, |ui| {
                    for (k, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.race_pick, k, n);
                    }
                });
            if ui.button("Start race").clicked()
                && let Some(p) = self.race_walls.get(self.race_pick).cloned()
            {
                self.path_text = p.display().to_string();
                self.open();
                self.session.playing = true;
            }
        }
        ui.label("Every climber starts together; add or remove agents above.");
        let w = &self.session.world;
        for (place, &i) in w.standings().iter().enumerate() {
            let a = &w.agents()[i];
            let t = a
                .stats()
                .finish_seconds
                .map_or_else(|| phase_name(a.phase()).to_owned(), |t| format!("{t:.1} s"));
            ui.label(format!("{}. {} — {t}", place + 1, a.name()));
        }
        if w.agents().len() > 1
            && let Some(win) = w.winner()
        {
            ui.strong(format!("winner: {}", w.agents()[win].name()));
        }
    }

    fn help(&mut self, ui: &mut egui::Ui) {
        let mut open = self.help_open;
        egui::Window::new("Help")
            .open(&mut open)
            .show(ui.ctx(), |ui| {
                egui::Grid::new("keys").show(ui, |ui| {
                    for (k, what) in [
                        ("Space", "play / pause"),
                        (".", "single step"),
                        ("R", "restart"),
                        ("+ / -", "faster / slower"),
                        ("1 2 3 4", "select, add hold, circle, segment"),
                        ("Delete", "delete the selected hold or obstacle"),
                        ("Ctrl+Z / Ctrl+Y", "undo / redo"),
                        ("Ctrl+S", "save"),
                        ("F", "follow the first agent / stop"),
                        ("M", "mute"),
                        ("H or F1", "this help"),
                        ("wheel / drag", "zoom about the cursor / pan"),
                    ] {
                        ui.monospace(k);
                        ui.label(what);
                        ui.end_row();
                    }
                });
            });
        self.help_open = open;
    }

    fn size_of(rect: Rect) -> [f32; 2] {
        [rect.width().max(1.0), rect.height().max(1.0)]
    }

    fn to_world(&self, p: Pos2) -> Vec2 {
        let r = self.view_rect;
        self.camera
            .screen_to_world(Vec2::new(p.x - r.min.x, p.y - r.min.y), Self::size_of(r))
    }

    fn to_screen(&self, p: Vec2) -> Pos2 {
        let r = self.view_rect;
        let s = self.camera.world_to_screen(p, Self::size_of(r));
        Pos2::new(r.min.x + s.x, r.min.y + s.y)
    }

    fn hold_near(&self, p: Vec2) -> Option<usize> {
        let r = (8.0 / self.camera.pixels_per_unit(Self::size_of(self.view_rect))).max(2.0);
        self.session
            .world
            .scenario()
            .holds
            .iter()
            .enumerate()
            .map(|(i, h)| (i, Vec2::new(h.pos.0, h.pos.1).distance(p)))
            .filter(|&(_, d)| d <= r)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    fn obstacle_near(&self, p: Vec2) -> Option<usize> {
        self.session
            .world
            .roadmap()
            .obstacles()
            .iter()
            .position(|o| o.distance_to_point(p) <= 1.0)
    }

    fn view(
        &mut self,
        ui: &mut egui::Ui,
        gpu: Option<&egui_wgpu::RenderState>,
    ) -> std::time::Duration {
        let rect = ui.max_rect();
        self.view_rect = rect;
        let size = Self::size_of(rect);
        if !self.framed {
            let b = &self.session.world.scenario().bounds;
            self.camera = Camera::framing(
                Vec2::new(b.min.0, b.min.1),
                Vec2::new(b.max.0, b.max.1),
                size[0] / size[1],
            );
            self.framed = true;
        }
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.interact(ui, &response);
        if let Some(i) = self.follow
            && let Some(a) = self.session.world.agents().get(i)
        {
            self.camera
                .follow(a.body().focus(), ui.input(|i| i.stable_dt));
        }
        let started = Instant::now();
        let painter = ui.painter_at(rect);
        let mut drew = false;
        if let (Some(state), Some(models)) = (gpu, self.models.as_ref())
            && !self.gpu_failed
        {
            if self.gpu.is_none() {
                if !self.fast_said {
                    self.fast_said = true;
                    let info = state.adapter.get_info();
                    if info.device_type == render::wgpu::DeviceType::Cpu {
                        self.fast = true;
                        self.session.say(
                            format!(
                                "software renderer ({}): fast mode, half resolution, no particles or sampled stones; untick \"fast mode\" in Overlays for full quality",
                                info.name
                            ),
                            false,
                        );
                    }
                }
                match GpuView::new(state, models) {
                    Ok(v) => self.gpu = Some(v),
                    Err(e) => {
                        self.gpu_failed = true;
                        self.session
                            .say(format!("renderer: {e}; drawing a plain view"), true);
                    }
                }
            }
            if let Some(view) = self.gpu.as_mut() {
                let ppp = ui.ctx().pixels_per_point() * if self.fast { 0.5 } else { 1.0 };
                let px = [(size[0] * ppp) as u32, (size[1] * ppp) as u32];
                let draw = DrawOptions {
                    particles: self.draw.particles && !self.fast,
                    stones: self.draw.stones && !self.fast,
                    ..self.draw
                };
                let frame = Frame::build(&self.session.world, &draw, &self.session.particles);
                let id = view.paint(state, &frame, &self.camera, px);
                painter.image(
                    id,
                    rect,
                    Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                    Color32::WHITE,
                );
                drew = true;
            }
        }
        if !drew {
            self.plain_view(&painter);
        }
        self.overlay(&painter);
        started.elapsed()
    }

    fn interact(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let size = Self::size_of(self.view_rect);
        if response.hovered() {
            let (scroll, pos) = ui.input(|i| (i.smooth_scroll_delta.y, i.pointer.hover_pos()));
            if scroll != 0.0
                && let Some(p) = pos
            {
                let r = self.view_rect;
                self.camera.zoom_at(
                    (scroll * 0.003).exp(),
                    Vec2::new(p.x - r.min.x, p.y - r.min.y),
                    size,
                );
            }
        }
        let pointer = response
            .interact_pointer_pos()
            .or_else(|| ui.input(|i| i.pointer.hover_pos()));
        let Some(pos) = pointer else { return };
        let w = self.to_world(pos);
        if response.secondary_clicked() {
            if let Some(i) = self.hold_near(w) {
                self.selection = Selection::Hold(i);
                self.delete_selection();
            } else if let Some(i) = self.obstacle_near(w) {
                self.selection = Selection::Obstacle(i);
                self.delete_selection();
            }
            return;
        }
        if response.clicked() {
            match self.tool {
                Tool::AddHold => {
                    if let Some(i) = self.session.edit(|world| {
                        world.add_hold(HoldSpec {
                            pos: (w.x, w.y),
                            kind: HoldKind::Normal,
                        })
                    }) {
                        self.selection = Selection::Hold(i);
                    }
                }
                _ => {
                    self.selection = self
                        .hold_near(w)
                        .map(Selection::Hold)
                        .or_else(|| self.obstacle_near(w).map(Selection::Obstacle))
                        .unwrap_or(Selection::None);
                }
            }
            self.after_world_change();
            return;
        }
        if response.drag_started() {
            // Where the button went down, not where the drag was recognised.
            let w = ui
                .input(|i| i.pointer.press_origin())
                .map_or(w, |p| self.to_world(p));
            self.drag = Some(match self.tool {
                Tool::Select | Tool::AddHold => {
                    if let Some(i) = self.hold_near(w) {
                        self.selection = Selection::Hold(i);
                        Drag::Hold { index: i, to: w }
                    } else if let Some(i) = self.obstacle_near(w) {
                        self.selection = Selection::Obstacle(i);
                        Drag::Obstacle {
                            index: i,
                            from: w,
                            to: w,
                        }
                    } else {
                        Drag::Pan
                    }
                }
                Tool::Circle => Drag::NewCircle { center: w, to: w },
                Tool::Segment => Drag::NewSegment { a: w, b: w },
            });
        }
        if response.dragged() {
            match &mut self.drag {
                Some(Drag::Pan) => {
                    let d = response.drag_delta();
                    self.camera.pan_pixels(Vec2::new(d.x, d.y), size);
                }
                Some(
                    Drag::Hold { to, .. }
                    | Drag::Obstacle { to, .. }
                    | Drag::NewCircle { to, .. }
                    | Drag::NewSegment { b: to, .. },
                ) => *to = w,
                None => {}
            }
        }
        if response.drag_stopped() {
            match self.drag.take() {
                Some(Drag::Hold { index, to }) => {
                    self.session
                        .edit(|world| world.move_hold(index, (to.x, to.y)));
                }
                Some(Drag::Obstacle { index, from, to }) => {
                    let d = to - from;
                    if let Some(o) = self.session.world.scenario().obstacles.get(index).copied() {
                        let moved = o.translated((d.x, d.y));
                        self.session
                            .edit(|world| world.replace_obstacle(index, moved));
                    }
                }
                Some(Drag::NewCircle { center, to }) => {
                    let radius = center.distance(to);
                    let circle = ObstacleSpec::Circle {
                        center: (center.x, center.y),
                        radius,
                        margin: self.drawing_margin(),
                    };
                    if radius > 0.5
                        && let Some(i) = self.session.edit(|world| world.add_obstacle(circle))
                    {
                        self.selection = Selection::Obstacle(i);
                    }
                }
                Some(Drag::NewSegment { a, b }) => {
                    let segment = ObstacleSpec::Segment {
                        a: (a.x, a.y),
                        b: (b.x, b.y),
                        margin: self.drawing_margin(),
                    };
                    if a.distance(b) > 0.5
                        && let Some(i) = self.session.edit(|world| world.add_obstacle(segment))
                    {
                        self.selection = Selection::Obstacle(i);
                    }
                }
                Some(Drag::Pan) | None => {}
            }
            self.after_world_change();
        }
    }

    /// A plain view drawn with egui's painter, when there is no GPU renderer (tests).
    fn plain_view(&self, painter: &egui::Painter) {
        painter.rect_filled(self.view_rect, 0.0, Color32::from_rgb(60, 54, 48));
        let k = self.camera.pixels_per_unit(Self::size_of(self.view_rect));
        let w = &self.session.world;
        for o in w.roadmap().obstacles() {
            match o.shape {
                planner::Shape::Segment { a, b } => {
                    painter.line_segment(
                        [self.to_screen(a), self.to_screen(b)],
                        Stroke::new((1.2 * k).max(2.0), Color32::from_gray(25)),
                    );
                }
                planner::Shape::Circle { center, radius } => {
                    painter.circle_filled(
                        self.to_screen(center),
                        radius * k,
                        Color32::from_gray(25),
                    );
                }
            }
        }
        for m in w.roadmap().milestones() {
            if let Some(p) = w.roadmap().position(m) {
                let finish = m == w.finish();
                let c = if finish {
                    Color32::from_rgb(40, 215, 60)
                } else if w.hold_at(m).is_some() {
                    Color32::from_rgb(240, 145, 40)
                } else {
                    Color32::from_gray(150)
                };
                let r = (1.2 * k).max(1.5);
                painter.circle(
                    self.to_screen(p),
                    r,
                    c,
                    Stroke::new(1.0, Color32::from_gray(15)),
                );
            }
        }
        for a in w.agents() {
            let c = color(a.color());
            for (p, q) in a.body().segments() {
                painter.line_segment(
                    [self.to_screen(p), self.to_screen(q)],
                    Stroke::new((1.0 * k).max(2.0), c),
                );
            }
        }
    }

    /// Selection and drag feedback, over either view.
    fn overlay(&self, painter: &egui::Painter) {
        let k = self.camera.pixels_per_unit(Self::size_of(self.view_rect));
        let hi = Stroke::new(2.0, Color32::from_rgb(255, 230, 80));
        match self.selection {
            Selection::Hold(i) => {
                if let Some(h) = self.session.world.scenario().holds.get(i) {
                    painter.circle_stroke(
                        self.to_screen(Vec2::new(h.pos.0, h.pos.1)),
                        (2.4 * k).max(6.0),
                        hi,
                    );
                }
            }
            Selection::Obstacle(i) => {
                if let Some(o) = self.session.world.roadmap().obstacles().get(i) {
                    let (lo, up) = o.bounds();
                    painter.rect_stroke(
                        Rect::from_two_pos(self.to_screen(lo), self.to_screen(up)),
                        2.0,
                        hi,
                        egui::StrokeKind::Outside,
                    );
                }
            }
            Selection::None => {}
        }
        let ghost = Stroke::new(2.0, Color32::from_rgba_unmultiplied(255, 255, 255, 160));
        match self.drag {
            Some(Drag::Hold { to, .. }) => {
                painter.circle_stroke(self.to_screen(to), (1.7 * k).max(5.0), ghost);
            }
            Some(Drag::Obstacle { index, from, to }) => {
                if let Some(o) = self.session.world.roadmap().obstacles().get(index) {
                    let (lo, up) = o.bounds();
                    let d = to - from;
                    painter.rect_stroke(
                        Rect::from_two_pos(self.to_screen(lo + d), self.to_screen(up + d)),
                        2.0,
                        ghost,
                        egui::StrokeKind::Outside,
                    );
                }
            }
            Some(Drag::NewCircle { center, to }) => {
                painter.circle_stroke(self.to_screen(center), center.distance(to) * k, ghost);
            }
            Some(Drag::NewSegment { a, b }) => {
                painter.line_segment([self.to_screen(a), self.to_screen(b)], ghost);
            }
            Some(Drag::Pan) | None => {}
        }
    }
}

/// One line per climber (the first eight) of a per-agent series over simulated time.
fn time_plot(
    ui: &mut egui::Ui,
    title: &str,
    world: &agents::World,
    series: &[super::session::Sample],
    zoom: bool,
    values: impl Fn(&super::session::Sample) -> &[f32],
) {
    use egui_plot::{Line, Plot, PlotPoints};
    ui.label(title);
    let plot = Plot::new(title)
        .id(egui::Id::unique(title))
        .height(110.0)
        .allow_zoom(zoom)
        .allow_scroll(zoom)
        .allow_drag(zoom)
        .allow_boxed_zoom(zoom);
    plot.show(ui, |plot| {
        for (k, a) in world.agents().iter().enumerate().take(8) {
            let pts: Vec<[f64; 2]> = series
                .iter()
                .filter_map(|s| values(s).get(k).map(|v| [f64::from(s.time), f64::from(*v)]))
                .collect();
            plot.line(Line::new(a.name().to_owned(), PlotPoints::from(pts)));
        }
    });
}

fn phase_name(p: &Phase) -> &'static str {
    match p {
        Phase::Idle => "choosing",
        Phase::Limb { .. } => "reaching",
        Phase::Shift { .. } => "shifting",
        Phase::Fall { .. } => "falling",
        Phase::Rest => "resting",
        Phase::Done => "finished",
        Phase::Stuck(_) => "stuck",
    }
}
