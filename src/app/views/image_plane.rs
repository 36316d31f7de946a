//! The selected sensor's image plane (thesis Figure 5.13, live): raw samples, aggregated
//! measurements, the points predicted by the solved pose with residual vectors, the points
//! predicted by the rough pose, the test points with their held-out residuals (predicted by a
//! solved pose that never saw them), and the field-of-view boundary. `u` grows to the left
//! (CONVENTIONS: positive azimuth = left), so the axis is drawn inverted: the plot looks out of
//! the sensor, as a camera image does. `u = tan az`, `v = √(1+u²)·tan el`.
//!
//! The header wraps in a narrow window, and the legend is a row above the plot (hidden with
//! "key"), so neither is cut off nor covers a point; point labels are drawn only where they
//! overlap no label drawn before them.

use egui_plot::{Arrows, Line, MarkerShape, Plot, PlotPoints, Points, Text};

use super::ViewCtx;
use crate::app::style;

/// View state: residual magnification, and which sensor the view was last fitted to.
#[derive(Debug)]
pub struct ImagePlaneView {
    /// Residual vectors are drawn this many times their length (1, 10, 100).
    pub residual_scale: f64,
    /// Draw the test points and their held-out residuals.
    pub show_test: bool,
    /// Show the legend row.
    pub show_key: bool,
    fitted_to: Option<String>,
    /// Frames left in which the view re-fits (the first frame may not know the plot's shape).
    refit_frames: u8,
    frame: Option<egui::Rect>,
}

impl Default for ImagePlaneView {
    fn default() -> Self {
        Self {
            residual_scale: 1.0,
            show_test: true,
            show_key: true,
            fitted_to: None,
            refit_frames: 0,
            frame: None,
        }
    }
}

/// The measured and predicted points with a margin (at least ±0.25 around them), so a
/// newly selected sensor opens zoomed to its points (double-click returns there).
fn fit_bounds(image: &crate::app::plot_cache::ImagePlane) -> Option<egui_plot::PlotBounds> {
    let pts = image
        .measured
        .iter()
        .chain(&image.predicted)
        .chain(&image.measured_test)
        .chain(&image.unused);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
    }
    if !(lo[0].is_finite() && hi[0].is_finite()) {
        return None;
    }
    let margin = |a: f64, b: f64| (0.15 * (b - a)).max(0.25);
    let (mx, my) = (margin(lo[0], hi[0]), margin(lo[1], hi[1]));
    Some(egui_plot::PlotBounds::from_min_max(
        [lo[0] - mx, lo[1] - my],
        [hi[0] + mx, hi[1] + my],
    ))
}

/// Residual vector heads `from + k (to − from)`: the predictions themselves at ×1 (borrowed).
fn tips<'a>(
    from: &[egui_plot::PlotPoint],
    to: &'a [egui_plot::PlotPoint],
    k: f64,
) -> PlotPoints<'a> {
    if k == 1.0 {
        return PlotPoints::Borrowed(to);
    }
    PlotPoints::Owned(
        from.iter()
            .zip(to)
            .map(|(m, p)| egui_plot::PlotPoint::new(m.x + k * (p.x - m.x), m.y + k * (p.y - m.y)))
            .collect(),
    )
}

impl ImagePlaneView {
    /// Draws the view; true when its "Correction map" button asks for the correction view.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>) -> bool {
        let Some(image) = &v.cache.image else {
            ui.strong("Image plane");
            ui.label("Select a sensor to see its image plane.");
            return false;
        };
        let mut to_correction = false;
        ui.horizontal_wrapped(|ui| {
            ui.strong(format!("Image plane of {}", image.sensor));
            to_correction = ui
                .button("Correction view")
                .on_hover_text("Show this sensor's angle correction map instead")
                .clicked();
            ui.weak("residuals ×");
            for k in [1.0, 10.0, 100.0] {
                ui.selectable_value(&mut self.residual_scale, k, format!("{k}"))
                    .on_hover_text(format!("draw residual vectors {k} times their length"));
            }
            if !image.measured_test.is_empty() {
                ui.checkbox(&mut self.show_test, "test points")
                    .on_hover_text(
                        "Show the test points and their held-out residuals (the solved pose \
                         never saw them)",
                    );
            }
            ui.toggle_value(&mut self.show_key, "key")
                .on_hover_text("Show or hide the legend");
        });
        let weak = ui.visuals().weak_text_color();
        if self.show_key {
            style::legend_row(ui, &self.legend_entries(image, weak));
        }
        let mut plot = Plot::new("image-plane");
        if let Some(b) = fit_bounds(image) {
            // Equal axes: the plot derives v's range from u's and the plot's shape, so widen u
            // until that range holds every point (else points at the top or bottom are cut).
            let (mut lo, mut hi) = (b.min(), b.max());
            if let Some(f) = self.frame.filter(|f| f.height() > 1.0 && f.width() > 1.0) {
                let need = (hi[1] - lo[1]) * f64::from(f.width() / f.height());
                let have = hi[0] - lo[0];
                if need > have {
                    let grow = (need - have) / 2.0;
                    lo[0] -= grow;
                    hi[0] += grow;
                }
            }
            plot = plot
                .default_x_bounds(lo[0], hi[0])
                .default_y_bounds(lo[1], hi[1]);
        }
        if self.fitted_to.as_deref() != Some(image.sensor.as_str()) {
            self.fitted_to = Some(image.sensor.clone());
            self.refit_frames = 2;
        }
        if self.refit_frames > 0 {
            plot = plot.reset();
            self.refit_frames -= 1;
        }
        let glyph = {
            let font = egui::TextStyle::Small.resolve(ui.style());
            let g = ui.painter().layout_no_wrap("W0".into(), font, weak);
            egui::vec2(g.size().x / 2.0, g.size().y)
        };
        let response = plot
            .data_aspect(1.0)
            .invert_x(true)
            .x_axis_label("u (left +)")
            .y_axis_label("v (up +)")
            .width(ui.available_width())
            .height(ui.available_height())
            .show(ui, |plot| {
                plot.line(
                    Line::new("field of view", PlotPoints::Borrowed(&image.fov))
                        .color(weak)
                        .width(1.0),
                );
                if !image.raw_samples.is_empty() {
                    plot.add(
                        Points::new("raw samples", PlotPoints::Borrowed(&image.raw_samples))
                            .color(style::RAW_SAMPLES)
                            .radius(1.0)
                            .filled(true),
                    );
                }
                plot.add(
                    Points::new(
                        if image.corrected_by.is_some() {
                            "corrected samples"
                        } else {
                            "raw samples"
                        },
                        PlotPoints::Borrowed(&image.samples),
                    )
                    .color(style::SAMPLES)
                    .radius(1.0)
                    .filled(true),
                );
                plot.add(
                    Points::new(
                        "predicted by rough pose",
                        PlotPoints::Borrowed(&image.predicted_rough),
                    )
                    .color(style::ROUGH)
                    .shape(MarkerShape::Cross)
                    .radius(4.0),
                );
                // Residual vectors, measured → predicted, optionally magnified.
                let k = self.residual_scale;
                let name = if k == 1.0 {
                    "residual".to_owned()
                } else {
                    format!("residual ×{k}")
                };
                plot.add(
                    Arrows::new(
                        name,
                        PlotPoints::Borrowed(&image.residual_from),
                        tips(&image.residual_from, &image.predicted, k),
                    )
                    .color(style::PREDICTED)
                    .tip_length(6.0),
                );
                if self.show_test && !image.test_predicted.is_empty() {
                    plot.add(
                        Arrows::new(
                            "held-out residual (test)",
                            PlotPoints::Borrowed(&image.test_residual_from),
                            tips(&image.test_residual_from, &image.test_predicted, k),
                        )
                        .color(style::TEST)
                        .tip_length(6.0),
                    );
                }
                plot.add(
                    Points::new(
                        "predicted by solved pose",
                        PlotPoints::Borrowed(&image.predicted),
                    )
                    .color(style::PREDICTED)
                    .shape(MarkerShape::Plus)
                    .radius(5.0),
                );
                plot.add(
                    Points::new(
                        "measured (aggregated)",
                        PlotPoints::Borrowed(&image.measured),
                    )
                    .color(style::CALIBRATION)
                    .filled(true)
                    .radius(3.0),
                );
                plot.add(
                    Points::new(
                        if image.measured_test.is_empty() || !self.show_test {
                            ""
                        } else {
                            "test points"
                        },
                        PlotPoints::Borrowed(if self.show_test {
                            &image.measured_test
                        } else {
                            &[]
                        }),
                    )
                    .color(style::TEST)
                    .shape(MarkerShape::Diamond)
                    .filled(true)
                    .radius(3.5),
                );
                plot.add(
                    Points::new(
                        if image.unused.is_empty() {
                            ""
                        } else {
                            "not used"
                        },
                        PlotPoints::Borrowed(&image.unused),
                    )
                    .color(style::status_color(crate::solve::Status::NotConverged))
                    .shape(MarkerShape::Asterisk)
                    .radius(5.0),
                );
                let test_labels: &[(String, egui_plot::PlotPoint)] = if self.show_test {
                    &image.test_labels
                } else {
                    &[]
                };
                // A label only where it overlaps no label drawn before it (zoom in for more).
                let transform = *plot.transform();
                if transform.bounds().is_valid() {
                    let mut placer = style::LabelPlacer::new(*transform.frame());
                    for (id, at) in image.labels.iter().chain(test_labels) {
                        let pos = transform.position_from_point(at);
                        let rect = style::label_rect(
                            pos,
                            id.chars().count(),
                            glyph,
                            egui::Align2::LEFT_BOTTOM,
                        );
                        if placer.place(rect, false) {
                            plot.text(
                                Text::new("", *at, egui::RichText::new(id).small())
                                    .anchor(egui::Align2::LEFT_BOTTOM),
                            );
                        }
                    }
                }
            });
        self.frame = Some(*response.transform.frame());
        to_correction
    }

    /// The plot's screen rectangle in the last frame.
    pub fn frame(&self) -> Option<egui::Rect> {
        self.frame
    }

    /// The legend: only the series drawn, each with its own colour and marker.
    fn legend_entries(
        &self,
        image: &crate::app::plot_cache::ImagePlane,
        fov: egui::Color32,
    ) -> Vec<style::LegendEntry> {
        use style::{LegendEntry as E, Swatch};
        let k = self.residual_scale;
        let mut out = vec![E::new("field of view", fov, Swatch::Line)];
        if let Some(map) = &image.corrected_by {
            out.push(E::new("raw samples", style::RAW_SAMPLES, Swatch::SmallDot));
            out.push(E::new(
                format!("corrected samples ({map})"),
                style::SAMPLES,
                Swatch::SmallDot,
            ));
        } else {
            out.push(E::new("raw samples", style::SAMPLES, Swatch::SmallDot));
        }
        out.extend([
            E::new("measured", style::CALIBRATION, Swatch::Dot),
            E::new("predicted (solved)", style::PREDICTED, Swatch::Plus),
            E::new("predicted (rough)", style::ROUGH, Swatch::Cross),
            E::new(
                if k == 1.0 {
                    "residual".to_owned()
                } else {
                    format!("residual ×{k}")
                },
                style::PREDICTED,
                Swatch::Arrow,
            ),
        ]);
        if self.show_test && !image.measured_test.is_empty() {
            out.push(E::new("test point", style::TEST, Swatch::Diamond));
            out.push(E::new("held-out residual", style::TEST, Swatch::Arrow));
        }
        if !image.unused.is_empty() {
            out.push(E::new(
                "not used",
                style::status_color(crate::solve::Status::NotConverged),
                Swatch::Asterisk,
            ));
        }
        out
    }
}
