//! The window: toolbar, inspector, wall view and status line, as one egui function over a
//! [`Session`], so tests drive it without a window (egui_kittest). The inspector's sections
//! are in [`super::panels`], the wall view in [`super::canvas`].

use std::path::PathBuf;
use std::time::Instant;

use egui::{Color32, Vec2 as EVec2};
use render::Models;

pub use super::canvas::{Canvas, Selection, Tool};
use super::panels::Panels;
use super::session::{Autosave, Session};
use super::sound::Audio;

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
pub struct SandboxUi {
    /// The model.
    pub session: Session,
    /// The wall view.
    pub canvas: Canvas,
    /// The inspector's sections.
    pub panels: Panels,
    /// The wall file path field.
    pub path_text: String,
    /// Whether the help window is open.
    pub help_open: bool,
    /// Sound.
    pub audio: Audio,
    audio_said: bool,
    /// The latest frame's CPU times.
    pub times: FrameTimes,
    /// An autosaved wall left by an earlier run that differs from the one opened.
    pub autosave_offer: Option<Autosave>,
    /// Frames a second, smoothed.
    pub fps: f32,
    last_time: Option<f64>,
    /// Simulated seconds per real second, smoothed (the speed, unless frames are slow).
    pub real_time: f32,
    /// What waits for the user to say whether unsaved edits may go.
    pub confirm: Option<Discard>,
    /// Set once the user has agreed to quit: the app closes the window.
    pub quit_now: bool,
    /// Frame times summed since the start, and the count (for `--screenshot` runs).
    pub totals: (FrameTimes, u32),
    /// The session's [`Session::revision`] the view and panels last caught up with.
    seen_revision: u64,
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

impl SandboxUi {
    /// The UI over a session, silent and without a GPU view until [`SandboxUi::with_gpu`].
    #[must_use]
    pub fn new(session: Session) -> Self {
        let path_text = session
            .path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        let panels = Panels::new(&session);
        let seen_revision = session.revision();
        Self {
            session,
            canvas: Canvas::default(),
            panels,
            path_text,
            help_open: false,
            audio: Audio::silent("sound is off"),
            audio_said: true,
            times: FrameTimes::default(),
            autosave_offer: None,
            fps: 0.0,
            last_time: None,
            real_time: 1.0,
            confirm: None,
            quit_now: false,
            totals: (FrameTimes::default(), 0),
            seen_revision,
        }
    }

    /// Draws the wall with the `render` crate through eframe's wgpu device.
    #[must_use]
    pub fn with_gpu(mut self, models: Models) -> Self {
        self.canvas.models = Some(models);
        self
    }

    /// Keeps full quality on a software adapter too (no fast mode by itself).
    pub fn keep_full_quality(&mut self) {
        self.canvas.fast = false;
        self.canvas.fast_said = true;
    }

    /// Plays sounds on this output (says once if there is none).
    #[must_use]
    pub fn with_audio(mut self, audio: Audio) -> Self {
        self.audio_said = audio.unavailable.is_none();
        self.audio = audio;
        self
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
        self.world_changed();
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
        self.world_changed();
        let mut render_time = std::time::Duration::ZERO;
        let margin = self.panels.environment.drawing_margin(&self.session);
        egui::CentralPanel::no_frame().show(ui, |ui| {
            render_time = self.canvas.view(ui, &mut self.session, gpu, margin);
        });
        self.world_changed();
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
            self.canvas.delete_selection(&mut self.session);
        }
        for _ in 0..undo {
            self.session.undo();
        }
        for _ in 0..redo + redo2 {
            self.session.redo();
        }
        if save {
            self.save();
        }
        if follow {
            self.canvas.follow = match self.canvas.follow {
                Some(_) => None,
                None => (!self.session.world.agents().is_empty()).then_some(0),
            };
        }
        for (k, on) in tools.iter().enumerate() {
            if *on {
                self.canvas.tool = Tool::ALL[k].0;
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
                    self.canvas.framed = false;
                    self.canvas.selection = Selection::None;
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
            }
            if ui
                .add_enabled(self.session.can_redo(), egui::Button::new("Redo"))
                .clicked()
            {
                self.session.redo();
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

    /// After the world changed (an edit, an undo, a restart, another wall): the panels
    /// and the selection catch up.
    fn world_changed(&mut self) {
        if self.session.revision() != self.seen_revision {
            self.seen_revision = self.session.revision();
            self.panels.world_changed(&self.session);
            self.canvas.world_changed(&self.session);
        }
    }

    fn inspector(&mut self, ui: &mut egui::Ui) {
        if let Some(wall) = self.panels.ui(ui, &mut self.session, &mut self.canvas) {
            self.path_text = wall.display().to_string();
            self.open();
            self.session.playing = true;
        }
    }
}
