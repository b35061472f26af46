//! The Agents section: each climber's state and controls, and adding climbers.

use agents::{AgentSpec, BodySpec, HoldKind, Phase, Tuning};
use egui::{Sense, Vec2 as EVec2};
use ik::Solver;

use super::phase_name;
use crate::app::canvas::color;
use crate::app::session::Session;

/// The Agents section.
#[derive(Debug)]
pub struct AgentsPanel {
    /// The body a new climber gets (an index into the body kinds).
    new_body: usize,
    /// The climber shown when there are many.
    pub inspect: usize,
    /// The climber whose colour sliders are open.
    colour_edit: Option<usize>,
    /// A link length being dragged or typed: the climber and its body as edited so far.
    link_edit: Option<(usize, BodySpec)>,
}

impl Default for AgentsPanel {
    fn default() -> Self {
        Self {
            new_body: 3,
            inspect: 0,
            colour_edit: None,
            link_edit: None,
        }
    }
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

impl AgentsPanel {
    /// The climbers: each one's state, body, solver, energy and colour; adding and removing.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session, follow: &mut Option<usize>) {
        let n = session.world.agents().len();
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
            let a = &session.world.agents()[i];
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
                                session.edit(|w| w.set_solver(i, s));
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
                        session.edit(|w| w.set_body(i, edited));
                    } else if editing {
                        self.link_edit = Some((i, edited));
                    } else if self.link_edit.as_ref().is_some_and(|(j, _)| *j == i) {
                        self.link_edit = None;
                    }
                    // Energy: set it, watch it drain, see the rest.
                    let mut e = energy;
                    let r = ui.add(egui::Slider::new(&mut e, 0.0..=max_energy).text("energy"));
                    if r.changed() {
                        session.edit(|w| w.set_energy(i, e));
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
                            *follow = Some(i);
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
                            session.edit(|w| w.set_color(i, c));
                        }
                    }
                });
            });
        }
        if let Some(i) = remove {
            let mut s = session.world.scenario().clone();
            let gone = s.agents.remove(i).name;
            if session.rebuild(s) {
                *follow = None;
                session.say(format!("removed {gone}; the climb restarted"), false);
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
                self.add_agent(session);
            }
        });
    }

    fn add_agent(&mut self, session: &mut Session) {
        let mut s = session.world.scenario().clone();
        let Some(start) = s
            .holds
            .iter()
            .filter(|h| h.kind == HoldKind::Normal)
            .min_by(|a, b| a.pos.1.total_cmp(&b.pos.1))
            .map(|h| h.pos)
        else {
            session.say("add a normal hold for the new climber to start on", true);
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
            solver: ik::Solver::JacobianTranspose,
            start,
            energy: 100.0,
            color: None,
            tuning: Tuning::default(),
        });
        if session.rebuild(s) {
            session.say(
                format!(
                    "added {name} on the lowest hold ({:.1}, {:.1}); the climb restarted",
                    start.0, start.1
                ),
                false,
            );
        }
    }
}
