//! The Plots section: a 2-link climber's configuration space, energy and IK residual.

use crate::app::session::Session;

/// The Plots section.
#[derive(Debug, Default)]
pub struct PlotsPanel {
    /// 2-link configurations of the plotted climber, for the configuration-space trail.
    trail: Vec<[f64; 2]>,
    /// Whether the plots take the wheel and drags (off: the panel scrolls over them).
    pub zoom: bool,
}

impl PlotsPanel {
    /// After the world changed: the trail starts again.
    pub(crate) fn world_changed(&mut self) {
        self.trail.clear();
    }

    /// The configuration-space trail and the energy and residual plots.
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &Session) {
        use egui_plot::{Line, Plot, PlotPoints, Points};
        ui.checkbox(&mut self.zoom, "pan and zoom the plots")
            .on_hover_text("off: the wheel scrolls the panel, and the plots fit their data");
        let zoom = self.zoom;
        let world = &session.world;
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
        let series = &session.series;
        let zoom = self.zoom;
        time_plot(ui, "energy over time", world, series, zoom, |s| &s.energy);
        time_plot(ui, "IK residual over time", world, series, zoom, |s| {
            &s.residual
        });
    }
}

/// One line per climber (the first eight) of a per-agent series over simulated time.
fn time_plot(
    ui: &mut egui::Ui,
    title: &str,
    world: &agents::World,
    series: &[crate::app::session::Sample],
    zoom: bool,
    values: impl Fn(&crate::app::session::Sample) -> &[f32],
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
