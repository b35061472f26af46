//! The Environment section: wind now, and slips, sampling, edges and margins on restart.

use agents::{ObstacleSpec, RoadmapSpec, Scenario};

use crate::app::session::Session;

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

/// The Environment section.
#[derive(Debug)]
pub struct EnvironmentPanel {
    pending: Pending,
}

impl EnvironmentPanel {
    /// The section over a session's wall.
    pub(crate) fn new(session: &Session) -> Self {
        Self {
            pending: Pending::of(session.world.scenario()),
        }
    }

    /// After the world changed: the fields show what is in force.
    pub(crate) fn world_changed(&mut self, session: &Session) {
        self.pending = Pending::of(session.world.scenario());
    }

    /// Wind, and the settings that restart the climb.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let wind = session.world.scenario().wind;
        let (mut strength, mut direction) = (wind.strength, wind.direction);
        let a = ui.add(egui::Slider::new(&mut strength, 0.0..=2.0).text("wind strength"));
        let b = ui.add(
            egui::Slider::new(&mut direction, -std::f32::consts::PI..=std::f32::consts::PI)
                .text("wind direction"),
        );
        if (a.changed() || b.changed())
            && let Err(e) = session.world.set_wind(strength, direction)
        {
            session.say(e.to_string(), true);
        }
        ui.separator();
        ui.label("Changes below restart the climb:");
        let p = &mut self.pending;
        ui.add(egui::Slider::new(&mut p.slip_probability, 0.0..=0.5).text("slip probability"));
        ui.add(egui::Slider::new(&mut p.roadmap.samples, 0..=5000).text("samples"));
        ui.add(egui::Slider::new(&mut p.roadmap.min_edge, 0.0..=20.0).text("min edge"));
        ui.add(egui::Slider::new(&mut p.roadmap.max_edge, 1.0..=40.0).text("max edge"));
        let mut margin = self.drawing_margin(session);
        if ui
            .add(egui::Slider::new(&mut margin, 0.0..=10.0).text("obstacle margin"))
            .on_hover_text("obstacles drawn from now on get it; Apply gives it to all")
            .changed()
        {
            self.pending.margin = Some(margin);
        }
        if ui.button("Apply and restart").clicked() {
            let mut s = session.world.scenario().clone();
            s.slip_probability = self.pending.slip_probability;
            s.roadmap = self.pending.roadmap;
            if let Some(m) = self.pending.margin {
                for o in &mut s.obstacles {
                    *o = o.with_margin(m);
                }
            }
            if !session.rebuild(s) {
                // Refused: the fields go back to what is in force.
                self.pending = Pending::of(session.world.scenario());
            }
        }
    }

    /// The margin the Environment panel shows: the one set there, else the largest of the
    /// wall's obstacles, else 1. Obstacles drawn with the mouse get it.
    pub(crate) fn drawing_margin(&self, session: &Session) -> f32 {
        self.pending.margin.unwrap_or_else(|| {
            session
                .world
                .scenario()
                .obstacles
                .iter()
                .map(ObstacleSpec::margin)
                .reduce(f32::max)
                .unwrap_or(1.0)
        })
    }
}
