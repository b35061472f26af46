//! The Race section: a wall to race on, and the standings.

use std::path::PathBuf;

use super::phase_name;
use crate::app::session::Session;

/// The Race section.
#[derive(Debug)]
pub struct RacePanel {
    /// The walls in the assets folder.
    walls: Vec<PathBuf>,
    /// The one picked.
    pick: usize,
}

impl RacePanel {
    /// The section over the walls in [`crate::shots::assets_dir`]`/walls`, `race.ron`
    /// picked.
    pub(crate) fn new() -> Self {
        let walls_dir = crate::shots::assets_dir().join("walls");
        let mut walls: Vec<PathBuf> = std::fs::read_dir(&walls_dir)
            .map(|d| {
                d.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                    .collect()
            })
            .unwrap_or_default();
        walls.sort();
        let pick = walls
            .iter()
            .position(|p| p.ends_with("race.ron"))
            .unwrap_or(0);
        Self { walls, pick }
    }

    /// The race wall to start and the standings. Returns the wall to open when the user
    /// starts a race.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &Session) -> Option<PathBuf> {
        let mut start = None;
        if !self.walls.is_empty() {
            let names: Vec<String> = self
                .walls
                .iter()
                .map(|p| {
                    p.file_name()
                        .map(|f| f.to_string_lossy().into_owned())
                        .unwrap_or_default()
                })
                .collect();
            egui::ComboBox::new("race wall", "race wall")
                .selected_text(names.get(self.pick).cloned().unwrap_or_default())
                .show_ui(ui, |ui| {
                    for (k, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.pick, k, n);
                    }
                });
            if ui.button("Start race").clicked()
                && let Some(p) = self.walls.get(self.pick).cloned()
            {
                start = Some(p);
            }
        }
        ui.label("Every climber starts together; add or remove agents above.");
        let w = &session.world;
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
        start
    }
}
