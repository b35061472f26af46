//! The wall view: camera, tools, dragging, selection and following, and painting the wall
//! (through the GPU renderer where there is one, else with egui's painter).

use std::time::Instant;

use egui::{Color32, Pos2, Rect, Sense, Stroke};
use glam::Vec2;
use render::{Camera, DrawOptions, Frame, Models};

use super::session::Session;
use super::view::GpuView;
use agents::{HoldKind, HoldSpec, ObstacleSpec};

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
    pub(super) const ALL: [(Tool, &'static str); 4] = [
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

/// The view's state: what it shows, how the mouse edits it, and its renderer.
#[allow(clippy::struct_excessive_bools)] // independent switches of the view
pub struct Canvas {
    /// The overlays.
    pub draw: DrawOptions,
    /// The camera.
    pub camera: Camera,
    /// Whether the camera has framed the wall since it was opened.
    pub(super) framed: bool,
    /// The active tool.
    pub tool: Tool,
    /// The selection.
    pub selection: Selection,
    /// The agent the camera follows.
    pub follow: Option<usize>,
    drag: Option<Drag>,
    /// Where the view was drawn in the latest frame.
    pub view_rect: Rect,
    gpu: Option<GpuView>,
    gpu_failed: bool,
    pub(super) models: Option<Models>,
    /// Draw the view at half resolution without particles: picked by itself on a software
    /// adapter (lavapipe, llvmpipe), switched in Overlays.
    pub fast: bool,
    pub(super) fast_said: bool,
}

impl Default for Canvas {
    fn default() -> Self {
        Self {
            draw: DrawOptions::default(),
            camera: Camera::default(),
            framed: false,
            tool: Tool::Select,
            selection: Selection::None,
            follow: None,
            drag: None,
            view_rect: Rect::NOTHING,
            gpu: None,
            gpu_failed: false,
            models: None,
            fast: false,
            fast_said: false,
        }
    }
}

pub(super) fn color(c: [f32; 3]) -> Color32 {
    Color32::from_rgb(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

impl Canvas {
    /// After the world changed: a selection past the wall's holds or obstacles goes.
    pub(super) fn world_changed(&mut self, session: &Session) {
        let scenario = session.world.scenario();
        match self.selection {
            Selection::Hold(i) if i >= scenario.holds.len() => self.selection = Selection::None,
            Selection::Obstacle(i) if i >= scenario.obstacles.len() => {
                self.selection = Selection::None;
            }
            _ => {}
        }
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

    fn hold_near(&self, session: &Session, p: Vec2) -> Option<usize> {
        let r = (8.0 / self.camera.pixels_per_unit(Self::size_of(self.view_rect))).max(2.0);
        session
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

    fn obstacle_near(session: &Session, p: Vec2) -> Option<usize> {
        session
            .world
            .roadmap()
            .obstacles()
            .iter()
            .position(|o| o.distance_to_point(p) <= 1.0)
    }

    /// Draws the wall (with the GPU renderer where there is one) and handles the mouse;
    /// `margin` is the one new obstacles get. Returns the time the drawing took.
    pub(super) fn view(
        &mut self,
        ui: &mut egui::Ui,
        session: &mut Session,
        gpu: Option<&egui_wgpu::RenderState>,
        margin: f32,
    ) -> std::time::Duration {
        let rect = ui.max_rect();
        self.view_rect = rect;
        let size = Self::size_of(rect);
        if !self.framed {
            let b = &session.world.scenario().bounds;
            self.camera = Camera::framing(
                Vec2::new(b.min.0, b.min.1),
                Vec2::new(b.max.0, b.max.1),
                size[0] / size[1],
            );
            self.framed = true;
        }
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.interact(ui, &response, session, margin);
        if let Some(i) = self.follow
            && let Some(a) = session.world.agents().get(i)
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
                        session.say(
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
                        session.say(format!("renderer: {e}; drawing a plain view"), true);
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
                let frame = Frame::build(&session.world, &draw, &session.particles);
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
            self.plain_view(&painter, session);
        }
        self.overlay(&painter, session);
        started.elapsed()
    }

    fn interact(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        session: &mut Session,
        margin: f32,
    ) {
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
            if let Some(i) = self.hold_near(session, w) {
                self.selection = Selection::Hold(i);
                self.delete_selection(session);
            } else if let Some(i) = Self::obstacle_near(session, w) {
                self.selection = Selection::Obstacle(i);
                self.delete_selection(session);
            }
            return;
        }
        if response.clicked() {
            match self.tool {
                Tool::AddHold => {
                    if let Some(i) = session.edit(|world| {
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
                        .hold_near(session, w)
                        .map(Selection::Hold)
                        .or_else(|| Self::obstacle_near(session, w).map(Selection::Obstacle))
                        .unwrap_or(Selection::None);
                }
            }
            return;
        }
        if response.drag_started() {
            // Where the button went down, not where the drag was recognised.
            let w = ui
                .input(|i| i.pointer.press_origin())
                .map_or(w, |p| self.to_world(p));
            self.drag = Some(match self.tool {
                Tool::Select | Tool::AddHold => {
                    if let Some(i) = self.hold_near(session, w) {
                        self.selection = Selection::Hold(i);
                        Drag::Hold { index: i, to: w }
                    } else if let Some(i) = Self::obstacle_near(session, w) {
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
                    session.edit(|world| world.move_hold(index, (to.x, to.y)));
                }
                Some(Drag::Obstacle { index, from, to }) => {
                    let d = to - from;
                    if let Some(o) = session.world.scenario().obstacles.get(index).copied() {
                        let moved = o.translated((d.x, d.y));
                        session.edit(|world| world.replace_obstacle(index, moved));
                    }
                }
                Some(Drag::NewCircle { center, to }) => {
                    let radius = center.distance(to);
                    let circle = ObstacleSpec::Circle {
                        center: (center.x, center.y),
                        radius,
                        margin,
                    };
                    if radius > 0.5
                        && let Some(i) = session.edit(|world| world.add_obstacle(circle))
                    {
                        self.selection = Selection::Obstacle(i);
                    }
                }
                Some(Drag::NewSegment { a, b }) => {
                    let segment = ObstacleSpec::Segment {
                        a: (a.x, a.y),
                        b: (b.x, b.y),
                        margin,
                    };
                    if a.distance(b) > 0.5
                        && let Some(i) = session.edit(|world| world.add_obstacle(segment))
                    {
                        self.selection = Selection::Obstacle(i);
                    }
                }
                Some(Drag::Pan) | None => {}
            }
        }
    }

    /// A plain view drawn with egui's painter, when there is no GPU renderer (tests).
    fn plain_view(&self, painter: &egui::Painter, session: &Session) {
        painter.rect_filled(self.view_rect, 0.0, Color32::from_rgb(60, 54, 48));
        let k = self.camera.pixels_per_unit(Self::size_of(self.view_rect));
        let w = &session.world;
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
    fn overlay(&self, painter: &egui::Painter, session: &Session) {
        let k = self.camera.pixels_per_unit(Self::size_of(self.view_rect));
        let hi = Stroke::new(2.0, Color32::from_rgb(255, 230, 80));
        match self.selection {
            Selection::Hold(i) => {
                if let Some(h) = session.world.scenario().holds.get(i) {
                    painter.circle_stroke(
                        self.to_screen(Vec2::new(h.pos.0, h.pos.1)),
                        (2.4 * k).max(6.0),
                        hi,
                    );
                }
            }
            Selection::Obstacle(i) => {
                if let Some(o) = session.world.roadmap().obstacles().get(i) {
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
                if let Some(o) = session.world.roadmap().obstacles().get(index) {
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

    /// Deletes the selected hold or obstacle.
    pub(super) fn delete_selection(&mut self, session: &mut Session) {
        match self.selection {
            Selection::Hold(i) => {
                if session.edit(|w| w.remove_hold(i)).is_some() {
                    self.selection = Selection::None;
                }
            }
            Selection::Obstacle(i) => {
                if session.edit(|w| w.remove_obstacle(i)).is_some() {
                    self.selection = Selection::None;
                }
            }
            Selection::None => {}
        }
    }
}
