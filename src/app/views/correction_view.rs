//! The selected sensor's correction map (thesis Fig. 5.11, live): an arrow from each mesh
//! node's measured direction towards its corrected one, magnified so it is visible (the header
//! says how much), the nodes, the mesh's boundary (outside it the correction is held at the
//! boundary's value and the samples there are counted) and the field of view, over azimuth and
//! elevation in degrees. Azimuth grows to the left, as in the image plane. The field is
//! precomputed in [`crate::app::PlotCache`] (recomputed only when the map changes); this only
//! draws it. With an in-situ correction on, the sensor's fitted radial model is drawn too
//! (arrows over a grid of the field of view, in its own colour, at the mesh's arrow scale when
//! there is a mesh), with whether it is used.

use egui_plot::{Arrows, Line, MarkerShape, Plot, PlotPoints, Points};

use super::ViewCtx;
use super::solver_panel::correction_choice;
use crate::app::plot_cache::{CorrectionField, InSituField};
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
        let in_situ = v
            .cache
            .in_situ
            .as_ref()
            .filter(|f| f.sensor == field.sensor);
        // The mesh is drawn when the sensor has a usable map.
        let mut mesh = true;
        match (&field.map, &field.error) {
            (None, _) => {
                mesh = false;
                ui.add_space(8.0);
                ui.label(format!(
                    "Sensor {} has no correction map: its raw angles are used.",
                    field.sensor
                ));
                if in_situ.is_none() {
                    if v.doc.project().correction_maps.is_empty() {
                        ui.weak("Import one with File > Import correction mesh (mesh.csv).");
                    } else {
                        ui.weak("Choose one of the project's maps above.");
                    }
                }
            }
            (Some(name), Some(e)) => {
                mesh = false;
                ui.colored_label(
                    ui.visuals().error_fg_color,
                    format!("Map '{name}' cannot be used: {e}. The raw angles are used."),
                );
            }
            (Some(name), None) => {
                ui.horizontal_wrapped(|ui| {
                    ui.label(format!(
                        "map '{name}': {} nodes, correction median {:.2}°, max {:.2}°, arrows {}",
                        field.nodes.len(),
                        field.median_correction_deg,
                        field.max_correction_deg,
                        times(field.scale)
                    ))
                    .on_hover_text(format!(
                        "Each arrow goes from a node's measured direction towards its corrected \
                         (true) direction, drawn {} its length so it is visible",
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
                                "Outside the mesh's boundary the correction is held at the \
                                 boundary's value (extrapolated)",
                            );
                    }
                });
            }
        }
        let in_situ_drawn = in_situ.filter(|f| f.note.is_none() && !f.grid.is_empty());
        if let Some(f) = in_situ {
            in_situ_line(ui, f);
        }
        if !mesh && in_situ_drawn.is_none() {
            return;
        }
        let weak = ui.visuals().weak_text_color();
        let node_color = if ui.visuals().dark_mode {
            egui::Color32::from_gray(0xd0)
        } else {
            style::MESH_NODE
        };
        let mut entries = legend(field, weak, node_color, mesh);
        if let Some(f) = in_situ_drawn {
            entries.push(style::LegendEntry::new(
                format!(
                    "in-situ correction{}, {}",
                    if f.used { "" } else { " (not used)" },
                    times(f.scale)
                ),
                style::IN_SITU,
                style::Swatch::Arrow,
            ));
        }
        style::legend_row(ui, &entries);
        self.plot(ui, field, in_situ_drawn, mesh, weak, node_color);
    }

    fn plot(
        &mut self,
        ui: &mut egui::Ui,
        field: &CorrectionField,
        in_situ: Option<&InSituField>,
        mesh: bool,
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
                if let Some(f) = in_situ {
                    plot.add(
                        Points::new("in-situ grid", PlotPoints::Borrowed(&f.grid))
                            .color(style::IN_SITU)
                            .shape(MarkerShape::Circle)
                            .filled(true)
                            .radius(1.5),
                    );
                    plot.add(
                        Arrows::new(
                            format!("in-situ correction {}", times(f.scale)),
                            PlotPoints::Borrowed(&f.grid),
                            PlotPoints::Borrowed(&f.tips),
                        )
                        .color(style::IN_SITU)
                        .tip_length(5.0),
                    );
                }
                if !mesh {
                    return;
                }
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
    mesh: bool,
) -> Vec<style::LegendEntry> {
    use style::{LegendEntry as E, Swatch};
    let mut out = vec![E::new(
        format!(
            "field of view ±{:.0}° × ±{:.0}°",
            field.fov_deg[0], field.fov_deg[1]
        ),
        fov,
        Swatch::Dashed,
    )];
    if mesh {
        out.extend([
            E::new("mesh boundary", style::CALIBRATION, Swatch::Line),
            E::new("measured direction (node)", node, Swatch::SmallDot),
            E::new(
                format!("to corrected, {}", times(field.scale)),
                style::CORRECTION,
                Swatch::Arrow,
            ),
        ]);
    }
    out
}

/// The in-situ model's line: its parameters and verdict, or why there is no field.
fn in_situ_line(ui: &mut egui::Ui, f: &InSituField) {
    ui.horizontal_wrapped(|ui| {
        if let Some(note) = &f.note {
            if note.starts_with("fitting") {
                ui.spinner();
            }
            ui.weak(note);
            return;
        }
        let shared = if f.group.len() > 1 {
            format!(" (shared by {})", f.group.join(", "))
        } else {
            String::new()
        };
        if f.used {
            ui.label("in-situ correction used").on_hover_text(&f.reason);
        } else {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "in-situ correction fitted but not used",
            )
            .on_hover_text(&f.reason);
        }
        ui.label(format!("in-situ {}{shared}", f.parameters));
    });
    ui.weak(format!(
        "max {:.2}° at the edge of the field of view, arrows {}",
        f.max_correction_deg,
        times(f.scale)
    ))
    .on_hover_text(format!(
        "The radial correction fitted at the site with the poses (p_c = p_m (1 + k1 r²)): \
         each arrow goes from a measured direction on a grid over the field of view to the \
         corrected one, drawn {} its length. It is fitted where the calibration points are; \
         towards the corners it extrapolates.",
        times(f.scale)
    ));
}
