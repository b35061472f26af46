//! The Wall section: the tools, and the selected hold or obstacle with its controls.

use egui::Vec2 as EVec2;

use crate::app::canvas::{Canvas, Selection, Tool};
use crate::app::session::Session;
use agents::HoldKind;

/// The height kept for the selection, so selecting something never moves the controls
/// below it.
const SELECTION_HEIGHT: f32 = 84.0;

/// The Wall section (its state is the canvas's tool and selection).
#[derive(Debug, Default)]
pub struct WallPanel;

impl WallPanel {
    /// The tools and the selected hold or obstacle.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session, canvas: &mut Canvas) {
        ui.horizontal_wrapped(|ui| {
            for (tool, name) in Tool::ALL {
                ui.selectable_value(&mut canvas.tool, tool, name);
            }
        });
        ui.label("Right-click a hold or obstacle to delete it; Delete removes the selection.");
        let width = ui.available_width();
        ui.allocate_ui(EVec2::new(width, SELECTION_HEIGHT), |ui| {
            ui.set_min_size(EVec2::new(width, SELECTION_HEIGHT));
            Self::selection_box(ui, session, canvas);
        });
    }

    /// The selected hold or obstacle, in the fixed area the Wall section keeps for it.
    fn selection_box(ui: &mut egui::Ui, session: &mut Session, canvas: &mut Canvas) {
        match canvas.selection {
            Selection::Hold(i) => {
                let Some(hold) = session.world.scenario().holds.get(i).copied() else {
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
                            let finish = session.world.finish().index();
                            if session.edit(|w| w.set_hold_kind(i, kind)).is_some()
                                && kind == HoldKind::Finish
                            {
                                session.say(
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
                    canvas.delete_selection(session);
                }
            }
            Selection::Obstacle(i) => {
                let Some(o) = session.world.scenario().obstacles.get(i).copied() else {
                    return;
                };
                let mut margin = o.margin();
                ui.label(format!("obstacle {i}"));
                let r = ui.add(egui::Slider::new(&mut margin, 0.0..=10.0).text("margin"));
                if r.drag_stopped() || (r.changed() && !r.dragged()) {
                    let new = o.with_margin(margin);
                    session.edit(|w| w.replace_obstacle(i, new));
                }
                if ui.button("Delete obstacle").clicked() {
                    canvas.delete_selection(session);
                }
            }
            Selection::None => {
                ui.label("Click a hold or obstacle to select it.");
            }
        }
    }
}
