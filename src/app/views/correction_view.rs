//! The selected sensor's correction map (thesis Fig. 5.11, live): an arrow from each mesh
//! node's measured direction towards its corrected one, magnified so it is visible (the header
//! says how much), the nodes, the mesh's boundary (outside it the correction is held at the
//! boundary's value and the samples there are counted) and the field of view, over azimuth and
//! elevation in degrees. Azimuth grows to the left, as in the image plane. The field is
//! precomputed in [`crate::app::PlotCache`] (recomputed only when the map changes); this only
//! draws it.

use egui_plot::{Arrows, Line, MarkerShape, Plot, PlotPoints, Points};

use super::ViewCtx;
use super::solver_panel::correction_choice;
use crate::app::plot_cache::CorrectionField;
use crate::app::style;

/// View state: the plot's rectangle in the last frame, which sensor it was fitted to.
#[derive(Debug, Default)]
pub struct CorrectionView {
    frame: Option<egui::Rect>,
    fitted_to: Option<(String, Option<String>)>,
    /// Frames left in which the view re-fits (the first frame may not know the plot's shape).
    refit_frames: u8,
}

/// "×10" for a magnification.
fn times(k: f64) -> String {
    if k.fract() == 0.0 {
        format!("×{k:.0}")
    } else {
        format!("×{k}")
    }
}

impl CorrectionView {
    /// Draws the view; `show_image`: set to go back to the image plane.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, show_image: &mut bool) {
        let Some(field) = v.cache.correction.as_ref() else {
            ui.horizontal_wrapped(|ui| {
                ui.strong("Correction map");
                if ui.button("Image plane").clicked() {
                    *show_image = true;
                }
            });
            ui.label("Select a sensor to see its correction map.");
            return;
        };
        ui.horizontal_wrapped(|ui| {
            ui.strong(format!("Correction map of {}", field.sensor));
            if ui
                .button("Image plane")
                .on_hover_text("Back to the image plane")
                .clicked()
            {
                *show_image = true;
            }
            if let Some(i) = v.doc.project().sensor_index(&field.sensor) {
                correction_choice(ui, v, i, "correction-view-map");
            }
        });
        let Some(name) = &field.map else {
            ui.add_space(8.0);
            ui.label(format!(
                "Sensor {} has no correction map: its raw angles are used.",
                field.sensor
            ));
            if v.doc.project().correction_maps.is_empty() {
                ui.weak("Import one with File > Import correction mesh (mesh.csv).");
            } else {
                ui.weak("Choose one of the project's maps above.");
            }
            return;
        };
        if let Some(e) = &field.error {
            ui.colored_label(
                ui.visuals().error_fg_color,
                format!("Map '{name}' cannot be used: {e}. The raw angles are used."),
            );
            return;
        }
        ui.horizontal_wrapped(|ui| {
            ui.label(format!(
                "map '{name}': {} nodes, correction median {:.2}°, max {:.2}°, arrows {}",
                field.nodes.len(),
                field.median_correction_deg,
                field.max_correction_deg,
                times(field.scale)
            ))
            .on_hover_text(format!(
                "Each arrow goes from a node's measured direction towards its corrected (true) \
                 direction, drawn {} its length so it is visible",
                times(field.scale)
            ));
            if !field.applied {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    "corrections are switched off (solver panel)",
                );
            } else if let Some((samples, outside)) = field.outside {
                ui.weak(format!("{outside} of {samples} samples outside the mesh"))
                    .on_hover_text(
                        "Outside the mesh's boundary the correction is held at the boundary's \
                         value (extrapolated)",
                    );
            }
        });
        let weak = ui.visuals().weak_text_color();
        let node_color = if ui.visuals().dark_mode {
            egui::Color32::from_gray(0xd0)
        } else {
            style::MESH_NODE
        };
        style::legend_row(ui, &legend(field, weak, node_color));
        self.plot(ui, field, weak, node_color);
    }

    fn plot(
        &mut self,
        ui: &mut egui::Ui,
        field: &CorrectionField,
        weak: egui::Color32,
        node_color: egui::Color32,
    ) {
        let key = (field.sensor.clone(), field.map.clone());
        let mut plot = Plot::new("correction-map");
        // The field of view with a margin, whatever the plot's shape (equal axes).
        let [a, e] = field.fov_deg;
        let (mut ha, he) = (a + 8.0, e + 8.0);
        if let Some(f) = self.frame.filter(|f| f.height() > 1.0 && f.width() > 1.0) {
            ha = ha.max(he * f64::from(f.width() / f.height()));
        }
        plot = plot.default_x_bounds(-ha, ha).default_y_bounds(-he, he);
        if self.fitted_to.as_ref() != Some(&key) {
            self.fitted_to = Some(key);
            self.refit_frames = 2;
        }
        if self.refit_frames > 0 {
            plot = plot.reset();
            self.refit_frames -= 1;
        }
        let response = plot
            .data_aspect(1.0)
            .invert_x(true)
            .x_axis_label("azimuth (deg, left +)")
            .y_axis_label("elevation (deg, up +)")
            .width(ui.available_width())
            .height(ui.available_height())
            .show(ui, |plot| {
                plot.line(
                    Line::new("field of view", PlotPoints::Borrowed(&field.fov))
                        .color(weak)
                        .style(egui_plot::LineStyle::dashed_dense())
                        .width(1.0),
                );
                for (k, b) in field.boundary.iter().enumerate() {
                    plot.line(
                        Line::new(
                            if k == 0 { "mesh boundary" } else { "" },
                            PlotPoints::Borrowed(b),
                        )
                        .color(style::CALIBRATION)
                        .width(1.5),
                    );
                }
                plot.add(
                    Points::new("mesh nodes", PlotPoints::Borrowed(&field.nodes))
                        .color(node_color)
                        .shape(MarkerShape::Circle)
                        .filled(true)
                        .radius(1.8),
                );
                plot.add(
                    Arrows::new(
                        format!("correction {}", times(field.scale)),
                        PlotPoints::Borrowed(&field.nodes),
                        PlotPoints::Borrowed(&field.tips),
                    )
                    .color(style::CORRECTION)
                    .tip_length(5.0),
                );
            });
        self.frame = Some(*response.transform.frame());
    }

    /// The plot's screen rectangle in the last frame.
    pub fn frame(&self) -> Option<egui::Rect> {
        self.frame
    }
}

fn legend(
    field: &CorrectionField,
    fov: egui::Color32,
    node: egui::Color32,
) -> Vec<style::LegendEntry> {
    use style::{LegendEntry as E, Swatch};
    vec![
        E::new(
            format!(
                "field of view ±{:.0}° × ±{:.0}°",
                field.fov_deg[0], field.fov_deg[1]
            ),
            fov,
            Swatch::Dashed,
        ),
        E::new("mesh boundary", style::CALIBRATION, Swatch::Line),
        E::new("measured direction (node)", node, Swatch::SmallDot),
        E::new(
            format!("to corrected, {}", times(field.scale)),
            style::CORRECTION,
            Swatch::Arrow,
        ),
    ]
}
