//! The Overlays section: what the view draws, fast mode, and the camera's target.

use crate::app::canvas::Canvas;
use crate::app::session::Session;

/// The Overlays section (its state is the canvas's).
#[derive(Debug, Default)]
pub struct OverlaysPanel;

impl OverlaysPanel {
    /// What the view draws, and whom the camera follows.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &Session, canvas: &mut Canvas) {
        ui.checkbox(&mut canvas.fast, "fast mode").on_hover_text(
            "half resolution, no particles, no sampled stones: for software rendering",
        );
        let d = &mut canvas.draw;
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
            let names: Vec<String> = session
                .world
                .agents()
                .iter()
                .map(|a| a.name().to_owned())
                .collect();
            egui::ComboBox::new("follow", "camera target")
                .selected_text(
                    canvas
                        .follow
                        .and_then(|i| names.get(i).cloned())
                        .unwrap_or_else(|| "nobody".into()),
                )
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut canvas.follow, None, "nobody");
                    for (i, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut canvas.follow, Some(i), n);
                    }
                });
            if ui.button("Frame the wall").clicked() {
                canvas.framed = false;
                canvas.follow = None;
            }
        });
    }
}
