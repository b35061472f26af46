//! The inspector's sections, one file each: every section is a struct with its own state
//! and a `ui` function over the [`Session`] (and the parts of the [`Canvas`] it edits).

mod agents;
mod environment;
mod overlays;
mod plots;
mod race;
mod wall;

use std::path::PathBuf;

use ::agents::Phase;

pub use self::agents::AgentsPanel;
pub use environment::EnvironmentPanel;
pub use overlays::OverlaysPanel;
pub use plots::PlotsPanel;
pub use race::RacePanel;
pub use wall::WallPanel;

use super::canvas::Canvas;
use super::session::Session;

/// The inspector: its sections in order.
#[derive(Debug)]
pub struct Panels {
    /// Tools and the selection.
    pub wall: WallPanel,
    /// The climbers.
    pub agents: AgentsPanel,
    /// Wind and restart settings.
    pub environment: EnvironmentPanel,
    /// What the view draws.
    pub overlays: OverlaysPanel,
    /// The plots.
    pub plots: PlotsPanel,
    /// The race.
    pub race: RacePanel,
}

impl Panels {
    /// The sections over a session.
    pub(crate) fn new(session: &Session) -> Self {
        Self {
            wall: WallPanel,
            agents: AgentsPanel::default(),
            environment: EnvironmentPanel::new(session),
            overlays: OverlaysPanel,
            plots: PlotsPanel::default(),
            race: RacePanel::new(),
        }
    }

    /// After the world changed (an edit, an undo, a restart, another wall).
    pub(crate) fn world_changed(&mut self, session: &Session) {
        self.environment.world_changed(session);
        self.plots.world_changed();
    }

    /// Shows every section; returns the wall to open when the Race section starts a race.
    pub(crate) fn ui(
        &mut self,
        ui: &mut egui::Ui,
        session: &mut Session,
        canvas: &mut Canvas,
    ) -> Option<PathBuf> {
        egui::CollapsingHeader::new("Wall")
            .default_open(true)
            .show(ui, |ui| self.wall.ui(ui, session, canvas));
        egui::CollapsingHeader::new("Agents")
            .default_open(true)
            .show(ui, |ui| self.agents.ui(ui, session, &mut canvas.follow));
        egui::CollapsingHeader::new("Environment")
            .default_open(true)
            .show(ui, |ui| self.environment.ui(ui, session));
        egui::CollapsingHeader::new("Overlays")
            .default_open(false)
            .show(ui, |ui| self.overlays.ui(ui, session, canvas));
        egui::CollapsingHeader::new("Plots")
            .default_open(true)
            .show(ui, |ui| self.plots.ui(ui, session));
        egui::CollapsingHeader::new("Race")
            .default_open(false)
            .show(ui, |ui| self.race.ui(ui, session))
            .body_returned
            .flatten()
    }
}

/// What a climber is doing, in a word.
pub(crate) fn phase_name(p: &Phase) -> &'static str {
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
