//! The Accuracy tab: how well this site will locate tags with each method's poses — the
//! percentile table of XY and 3D error (thesis Table 4.4) and the CDF of 3D error per method
//! with the 90 % line (Figure 5.14). Recomputed when the project or a solve changes; on large
//! sites only on request. The evaluation (leave-one-out re-solves every sensor per point, and
//! every epoch is a fix) runs on a worker thread; the tab shows a spinner meanwhile.

use egui_plot::{HLine, Line, Plot, PlotPoint, PlotPoints};

use super::ViewCtx;
use crate::locate::{EvalOptions, Evaluation, Holdout, evaluate};
use crate::solve::SiteData;

/// Above this many samples the evaluation runs only when asked (leave-one-out re-solves
/// every sensor once per point).
const AUTO_SAMPLES: usize = 50_000;

type Key = (u64, u64, usize);

/// The flexible method's fixes as arrows from the true to the estimated position, in three
/// bins of 3D error (≤ p50, ≤ p90, beyond), for the plan (0) and elevation (1) views.
#[derive(Debug, Clone, Default)]
pub struct FixArrows {
    /// Per view, per bin: (tails at the truth, heads at the estimates).
    pub bins: [[(Vec<PlotPoint>, Vec<PlotPoint>); 3]; 2],
    /// The bin limits (m): p50 and p90 of the 3D error.
    pub limits_m: [f64; 2],
}

fn fix_arrows(e: &Evaluation) -> Option<FixArrows> {
    let m = e.methods.iter().find(|m| m.name == "flexible")?;
    let limits_m = [m.xyz_m[0], m.xyz_m[1]];
    let mut out = FixArrows {
        limits_m,
        ..FixArrows::default()
    };
    for f in e.fixes.iter().filter(|f| f.method == "flexible") {
        let Some(est) = f.estimate else { continue };
        let err = f.error_xyz_m();
        let bin = if err <= limits_m[0] {
            0
        } else if err <= limits_m[1] {
            1
        } else {
            2
        };
        for (view, (a, b)) in [
            ((f.truth.x, f.truth.y), (est.x, est.y)),
            ((f.truth.x, f.truth.z), (est.x, est.z)),
        ]
        .into_iter()
        .enumerate()
        {
            out.bins[view][bin].0.push(PlotPoint::new(a.0, a.1));
            out.bins[view][bin].1.push(PlotPoint::new(b.0, b.1));
        }
    }
    Some(out)
}

/// View state: the last evaluation, what it was computed from, and the one being computed.
#[derive(Debug, Default)]
pub struct AccuracyView {
    key: Option<Key>,
    evaluation: Option<Evaluation>,
    curves: Vec<(String, Vec<PlotPoint>)>,
    pending: Option<(Key, std::sync::mpsc::Receiver<Evaluation>)>,
    arrows: Option<FixArrows>,
}

fn curves(e: &Evaluation) -> Vec<(String, Vec<PlotPoint>)> {
    e.methods
        .iter()
        .map(|m| {
            let mut errors: Vec<f64> = e
                .fixes
                .iter()
                .filter(|f| f.method == m.name)
                .map(|f| f.error_xyz_m())
                .collect();
            (
                m.name.clone(),
                crate::app::plot_cache::cdf_of(&mut errors, m.fixes),
            )
        })
        .collect()
}

fn cm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.1}", 100.0 * v)
    } else {
        "failed".into()
    }
}

impl AccuracyView {
    /// The last evaluation shown.
    pub fn evaluation(&self) -> Option<&Evaluation> {
        self.evaluation.as_ref()
    }

    /// Waits for the evaluation being computed, if any (tests, scripts).
    pub fn wait(&mut self) {
        if let Some((key, rx)) = self.pending.take()
            && let Ok(e) = rx.recv()
        {
            self.accept(key, e);
        }
    }

    /// The flexible fixes as arrows for the site view (once evaluated).
    pub fn arrows(&self) -> Option<&FixArrows> {
        self.arrows.as_ref()
    }

    fn accept(&mut self, key: Key, e: Evaluation) {
        self.curves = curves(&e);
        self.arrows = fix_arrows(&e);
        self.evaluation = Some(e);
        self.key = Some(key);
    }

    fn poll(&mut self) {
        let Some((key, rx)) = &self.pending else {
            return;
        };
        match rx.try_recv() {
            Ok(e) => {
                let key = *key;
                self.pending = None;
                self.accept(key, e);
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => {}
            Err(std::sync::mpsc::TryRecvError::Disconnected) => self.pending = None,
        }
    }

    fn compute(&mut self, ctx: &egui::Context, v: &ViewCtx<'_>, key: Key) {
        if self.pending.as_ref().is_some_and(|(k, _)| *k == key) {
            return;
        }
        let project = v.doc.project().clone();
        let data = SiteData {
            sensors: (0..project.sensors.len())
                .filter_map(|i| v.doc.live().data(i).cloned())
                .collect(),
        };
        if data.sensors.len() != project.sensors.len() {
            return; // still aggregating
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let ctx = ctx.clone();
        std::thread::spawn(move || {
            let e = evaluate(&project, &data, &[], &EvalOptions::default());
            // The tab may be gone (another project): then nobody listens, which is fine.
            let _ = tx.send(e);
            ctx.request_repaint();
        });
        self.pending = Some((key, rx));
    }

    /// Draws the tab.
    pub fn ui(&mut self, ui: &mut egui::Ui, v: &mut ViewCtx<'_>, generation: u64) {
        let key = (generation, v.doc.state(), v.doc.live().version() as usize);
        let small = v.doc.project().sample_count() <= AUTO_SAMPLES;
        self.poll();
        let stale = self.key != Some(key) && self.pending.as_ref().is_none_or(|(k, _)| *k != key);
        ui.horizontal(|ui| {
            if ui
                .button("Evaluate")
                .on_hover_text("Locate the tag at the held-out points with every method's poses")
                .clicked()
                || (stale
                    && small
                    && v.doc.live().is_current()
                    && !ui.input(|i| i.pointer.any_down()))
            {
                self.compute(ui.ctx(), v, key);
            }
            if self.pending.is_some() {
                ui.spinner();
                ui.label("evaluating…");
            }
            match &self.evaluation {
                Some(e) => {
                    let what = match e.holdout {
                        Holdout::TestPoints => "fixes at the test points",
                        Holdout::LeaveOneOut => {
                            "fixes at each calibration point, left out of its own calibration"
                        }
                    };
                    ui.label(what);
                    if self.key != Some(key) {
                        ui.weak("(the project changed since: press Evaluate)");
                    }
                }
                None => {
                    ui.weak("No evaluation yet.");
                }
            }
        });
        let Some(e) = &self.evaluation else { return };
        ui.horizontal_top(|ui| {
            ui.vertical(|ui| {
                egui::Grid::new("accuracy-table")
                    .striped(true)
                    .show(ui, |ui| {
                        for h in [
                            "method", "fixes", "failed", "XY p50", "XY p90", "XY p95", "3D p50",
                            "3D p90", "3D p95",
                        ] {
                            ui.strong(h);
                        }
                        ui.end_row();
                        for m in &e.methods {
                            ui.label(&m.name);
                            ui.label(m.fixes.to_string());
                            ui.label(m.failed.to_string());
                            for q in m.xy_m.iter().chain(&m.xyz_m) {
                                ui.label(format!("{} cm", cm(*q)));
                            }
                            ui.end_row();
                        }
                    });
                ui.weak("A failed fix counts as the largest error (thesis, CONVENTIONS).");
            });
            let colors = [
                crate::app::style::SOLVED,
                crate::app::style::CALIBRATION,
                crate::app::style::TEST,
                crate::app::style::ROUGH,
                crate::app::style::PREDICTED,
            ];
            Plot::new("accuracy-cdf")
                .legend(crate::app::style::legend(egui_plot::Corner::RightBottom))
                .x_axis_label("3D error (m)")
                .y_axis_label("fraction of fixes")
                .include_y(0.0)
                .include_y(1.0)
                .include_x(0.0)
                .width(ui.available_width())
                .height(ui.available_height())
                .show(ui, |plot| {
                    for (k, (name, pts)) in self.curves.iter().enumerate() {
                        plot.line(
                            Line::new(name.clone(), PlotPoints::Borrowed(pts))
                                .color(colors[k % colors.len()])
                                .allow_band(false)
                                .width(if k == 0 { 2.0 } else { 1.2 }),
                        );
                    }
                    plot.hline(HLine::new("90 %", 0.9).color(crate::app::style::ROUGH));
                });
        });
    }
}
