//! Geometry the plots draw, computed once per change of the project, the reports or the
//! selection — never per frame. The plots borrow these vectors (`PlotPoints::Borrowed`).
//!
//! * Site views: plan (x, y) and side elevation (x, z) of each sensor's rough (ghost) and solved
//!   pose — position, a 1 m boresight arrow and the field-of-view wedge (the horizontal FOV in
//!   plan, the vertical FOV in elevation) — and of the surveyed points.
//! * Image plane of the selected sensor (thesis Figure 5.13): `u = tan az`, `v = √(1+u²) tan el`
//!   (CONVENTIONS); raw samples, aggregated measurements, points predicted by the solved pose and
//!   by the rough pose, the residual vectors and the FOV boundary (`|u| = tan az_max` and
//!   `v = ±√(1+u²) tan el_max`).
//! * Residuals: per point (azimuth, elevation) in degrees for the selected sensor; the CDF of
//!   residual magnitudes `√(Δaz² + Δel²)` over every sensor's used points; the cost history.

use egui_plot::PlotPoint;
use nalgebra::Vector3;

use crate::correction::MeshMap;
use crate::geometry::{Aoa, Fov, Pose};
use crate::model::{Role, RoughKnown};
use crate::session::Document;
use crate::solve::Status;

use super::Selection;

/// One pose as drawn in one view.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseShape {
    /// Position.
    pub at: [f64; 2],
    /// Tip of the 1 m boresight arrow.
    pub tip: [f64; 2],
    /// FOV wedge outline (closed).
    pub wedge: Vec<PlotPoint>,
}

/// One sensor in the site views.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorShape {
    /// Sensor id.
    pub id: String,
    /// Index in the project.
    pub index: usize,
    /// Rough pose, in plan and elevation (placeholders where `rough_known` says a part is
    /// unknown: such a pose is not drawn).
    pub rough: [PoseShape; 2],
    /// Which parts of the rough pose are known: a rough pose is drawn only when complete, a
    /// known position alone as a marker, an unknown position not at all.
    pub rough_known: RoughKnown,
    /// Solved pose (only if it is trustworthy), in plan and elevation.
    pub solved: Option<[PoseShape; 2]>,
    /// Status of the solve, `None` while it runs.
    pub status: Option<Status>,
    /// What the shapes were computed from (rough pose, FOV, trustworthy solved pose).
    inputs: (Pose, RoughKnown, Fov, Option<Pose>),
}

impl SensorShape {
    /// Where the rough position is drawn in `view`, if it is known.
    pub fn rough_at(&self, view: usize) -> Option<[f64; 2]> {
        self.rough_known.position.then_some(self.rough[view].at)
    }

    /// Where the sensor is labelled in `view`: at its solved position, else at its rough
    /// position, if either is known.
    pub fn label_at(&self, view: usize) -> Option<[f64; 2]> {
        self.solved
            .as_ref()
            .map(|p| p[view].at)
            .or_else(|| self.rough_at(view))
    }
}

/// One surveyed point in the site views.
#[derive(Debug, Clone, PartialEq)]
pub struct PointShape {
    /// Point id.
    pub id: String,
    /// Plan and elevation positions.
    pub at: [[f64; 2]; 2],
    /// Calibration or test.
    pub role: Role,
    /// False for a tag position that was not surveyed: drawn hollow, at the site
    /// adjustment's estimate when it ran (else at its start value).
    pub surveyed: bool,
}

/// Everything of one site view (plan or elevation) as point lists, for single plot items.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SiteLayer {
    /// Rough positions and arrow tips.
    pub rough_at: Vec<PlotPoint>,
    /// Rough boresight tips.
    pub rough_tip: Vec<PlotPoint>,
    /// Rough positions of sensors whose rough orientation is unknown (no arrow).
    pub rough_position_only: Vec<PlotPoint>,
    /// Trustworthy solved positions.
    pub solved_at: Vec<PlotPoint>,
    /// Solved boresight tips.
    pub solved_tip: Vec<PlotPoint>,
    /// Calibration points.
    pub calibration: Vec<PlotPoint>,
    /// Test points.
    pub test: Vec<PlotPoint>,
    /// Calibration points that were not surveyed (estimated tag positions).
    pub estimated: Vec<PlotPoint>,
    /// The 95 % error ellipses of the estimated points in this view (closed outlines).
    pub ellipses: Vec<Vec<PlotPoint>>,
}

/// The TDOA residuals of the site adjustment's last phase, per sensor pair, in mm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TdoaResiduals {
    /// The phase they are of.
    pub phase: String,
    /// Pair names (`sensor–reference`), in x order.
    pub pairs: Vec<String>,
    /// (pair index, residual mm) per TDOA term, spread a little sideways per point.
    pub residuals: Vec<PlotPoint>,
    /// Terms whose residual exceeds 3 σ (drawn in the warning colour).
    pub outliers: Vec<PlotPoint>,
    /// Per pair, the median σ (mm) as a short horizontal segment at +σ and at −σ.
    pub sigma_lines: Vec<[PlotPoint; 2]>,
    /// Per pair: (RMS mm, terms).
    pub stats: Vec<(f64, usize)>,
    /// RMS over every term (mm).
    pub rms_mm: f64,
}

/// The TDOA residual plot's data from a site adjustment (`None` without TDOA terms).
pub fn tdoa_residuals(
    project: &crate::model::Project,
    adjustment: &crate::calibrate::SiteAdjustment,
) -> Option<TdoaResiduals> {
    let phase = adjustment.last()?;
    let input = &phase.input;
    let res = &phase.report.tdoa_residuals_m;
    if input.tdoa.is_empty() || res.len() != input.tdoa.len() {
        return None;
    }
    let name = |i: usize| {
        input
            .sensors
            .get(i)
            .map(|s| s.id.clone())
            .or_else(|| project.sensors.get(i).map(|s| s.id.clone()))
            .unwrap_or_else(|| format!("#{i}"))
    };
    let mut keys: Vec<(usize, usize)> =
        input.tdoa.iter().map(|t| (t.sensor, t.reference)).collect();
    keys.sort_unstable();
    keys.dedup();
    let mut out = TdoaResiduals {
        phase: phase.name.to_owned(),
        pairs: keys
            .iter()
            .map(|&(s, r)| format!("{}-{}", name(s), name(r)))
            .collect(),
        ..TdoaResiduals::default()
    };
    let mut per_pair: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); keys.len()];
    for (t, r) in input.tdoa.iter().zip(res) {
        let Ok(k) = keys.binary_search(&(t.sensor, t.reference)) else {
            continue;
        };
        per_pair[k].0.push(r * 1000.0);
        per_pair[k].1.push(t.sigma_m * 1000.0);
    }
    let mut sum = 0.0;
    let mut n = 0usize;
    for (k, (values, sigmas)) in per_pair.iter_mut().enumerate() {
        let count = values.len();
        for (j, (v, sigma)) in values.iter().zip(sigmas.iter()).enumerate() {
            // Spread the points of one pair over ±0.25 so they do not hide each other.
            let dx = if count > 1 {
                -0.25 + 0.5 * j as f64 / (count - 1) as f64
            } else {
                0.0
            };
            let p = PlotPoint::new(k as f64 + dx, *v);
            if v.abs() > 3.0 * sigma {
                out.outliers.push(p);
            } else {
                out.residuals.push(p);
            }
            sum += v * v;
            n += 1;
        }
        let rms = if count > 0 {
            (values.iter().map(|v| v * v).sum::<f64>() / count as f64).sqrt()
        } else {
            0.0
        };
        out.stats.push((rms, count));
        let sigma = crate::stats::median(sigmas).unwrap_or(0.0);
        let (a, b) = (k as f64 - 0.4, k as f64 + 0.4);
        out.sigma_lines
            .push([PlotPoint::new(a, sigma), PlotPoint::new(b, sigma)]);
        out.sigma_lines
            .push([PlotPoint::new(a, -sigma), PlotPoint::new(b, -sigma)]);
    }
    out.rms_mm = if n > 0 { (sum / n as f64).sqrt() } else { 0.0 };
    Some(out)
}

/// Scale of the 1-σ ellipse that holds 95 % of a 2-D normal (√χ²₂(0.95)).
pub const ELLIPSE_95: f64 = 2.447_746_830_680_816;

/// The 95 % ellipse of a 2 × 2 covariance block (m²) around `at`, as a closed outline.
fn ellipse(at: [f64; 2], c: [[f64; 2]; 2]) -> Option<Vec<PlotPoint>> {
    let (a, b, d) = (c[0][0], c[0][1], c[1][1]);
    if !(a.is_finite() && b.is_finite() && d.is_finite()) {
        return None;
    }
    let tr = a + d;
    let disc = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    let l1 = (tr / 2.0 + disc).max(0.0);
    let l2 = (tr / 2.0 - disc).max(0.0);
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    let (r1, r2) = (ELLIPSE_95 * l1.sqrt(), ELLIPSE_95 * l2.sqrt());
    let (c_t, s_t) = (theta.cos(), theta.sin());
    let n = 32;
    Some(
        (0..=n)
            .map(|k| {
                let t = std::f64::consts::TAU * f64::from(k) / f64::from(n);
                let (x, y) = (r1 * t.cos(), r2 * t.sin());
                PlotPoint::new(at[0] + c_t * x - s_t * y, at[1] + s_t * x + c_t * y)
            })
            .collect(),
    )
}

/// The selected sensor's image plane.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImagePlane {
    /// Sensor id.
    pub sensor: String,
    /// Samples (u, v) as the solve uses them: corrected where the sensor's correction map
    /// applies, else raw.
    pub samples: Vec<PlotPoint>,
    /// The raw samples (u, v) when `samples` are corrected (else empty).
    pub raw_samples: Vec<PlotPoint>,
    /// The correction map that corrected `samples`, if any.
    pub corrected_by: Option<String>,
    /// Aggregated measurements of calibration points.
    pub measured: Vec<PlotPoint>,
    /// Aggregated measurements of test points.
    pub measured_test: Vec<PlotPoint>,
    /// Measurements the solve used, same order as `predicted` (residual vector tails).
    pub residual_from: Vec<PlotPoint>,
    /// Predicted by the solved pose (residual vector heads).
    pub predicted: Vec<PlotPoint>,
    /// Test points measured (residual vector tails), same order as `test_predicted`.
    pub test_residual_from: Vec<PlotPoint>,
    /// Test points predicted by the solved pose, which never saw them (held-out residuals).
    pub test_predicted: Vec<PlotPoint>,
    /// Predicted by the rough pose (points in front of it).
    pub predicted_rough: Vec<PlotPoint>,
    /// Calibration point ids at the measured positions.
    pub labels: Vec<(String, PlotPoint)>,
    /// Test point ids at the measured positions.
    pub test_labels: Vec<(String, PlotPoint)>,
    /// Measured points not used by the solve (rejected), with why.
    pub unused: Vec<PlotPoint>,
    /// The FOV boundary (closed).
    pub fov: Vec<PlotPoint>,
}

/// Per-point residuals of the selected sensor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Residuals {
    /// Point ids, in bar order.
    pub points: Vec<String>,
    /// Azimuth residuals (deg), predicted − measured.
    pub azimuth_deg: Vec<f64>,
    /// Elevation residuals (deg).
    pub elevation_deg: Vec<f64>,
    /// Bars from this index on are test points (held out: predicted by the solved pose, never
    /// used to solve it).
    pub test_from: usize,
    /// CDF of residual magnitudes over all sensors: (deg, fraction).
    pub cdf_all: Vec<PlotPoint>,
    /// CDF of the test points' (held-out) residual magnitudes over all sensors.
    pub cdf_test: Vec<PlotPoint>,
    /// 90 % of the held-out residual magnitudes are below this (deg).
    pub p90_test_deg: Option<f64>,
    /// The same for the selected sensor.
    pub cdf_selected: Vec<PlotPoint>,
    /// 90 % of residual magnitudes are below this (deg), over all sensors.
    pub p90_all_deg: Option<f64>,
    /// Cost per iteration of the selected sensor (log10).
    pub cost_log10: Vec<PlotPoint>,
    /// When the site adjustment ran: its cost per step (log10, whitened `Σ ρ`), one line per
    /// phase, the steps numbered on through the phases. It replaces the per-sensor cost.
    pub cost_phases: Vec<(&'static str, Vec<PlotPoint>)>,
}

/// Everything the plots draw.
#[derive(Debug, Clone, Default)]
pub struct PlotCache {
    key: Option<(u64, u64, Selection)>,
    /// Sensors in the site views.
    pub sensors: Vec<SensorShape>,
    /// Points in the site views.
    pub points: Vec<PointShape>,
    /// The selected sensor's image plane.
    pub image: Option<ImagePlane>,
    /// Residual plots.
    pub residuals: Residuals,
    /// The site adjustment's TDOA residuals, when it ran with TDOA.
    pub tdoa: Option<TdoaResiduals>,
    /// Per point (project order): its 3 × 3 covariance from the site adjustment, when
    /// estimated and determined.
    pub point_covariance: Vec<Option<nalgebra::Matrix3<f64>>>,
    /// Per point (project order): (samples, sample series).
    pub point_samples: Vec<(usize, usize)>,
    /// Plan (0) and elevation (1) layers.
    pub layers: [SiteLayer; 2],
    /// The selected sensor's correction map as a vector field.
    pub correction: Option<CorrectionField>,
    /// The selected sensor's in-situ correction (when switched on) as a vector field.
    pub in_situ: Option<InSituField>,
    /// What `correction`'s field was computed from: (the map, its fov).
    correction_key: Option<(crate::model::CorrectionMap, Fov)>,
    points_source: Vec<crate::model::SurveyPoint>,
    points_key: Option<(usize, usize)>,
}

/// The selected sensor's correction map, drawn as in the thesis's Fig. 5.11: an arrow from each
/// node's measured direction towards its corrected one (magnified `scale` times), the nodes,
/// the mesh's boundary and the field of view, in degrees of azimuth and elevation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CorrectionField {
    /// Sensor id.
    pub sensor: String,
    /// The map the sensor names (`None`: it has none).
    pub map: Option<String>,
    /// Why the map cannot be used (it does not build, or the project lacks it).
    pub error: Option<String>,
    /// Whether corrections are switched on for the project.
    pub applied: bool,
    /// The nodes' measured directions (deg).
    pub nodes: Vec<PlotPoint>,
    /// Arrow tips: measured + `scale` × correction (deg).
    pub tips: Vec<PlotPoint>,
    /// The mesh's boundary as closed loops (deg).
    pub boundary: Vec<Vec<PlotPoint>>,
    /// The sensor's field of view as a closed rectangle (deg).
    pub fov: Vec<PlotPoint>,
    /// The field of view's half-widths (deg).
    pub fov_deg: [f64; 2],
    /// Arrows are drawn this many times the correction's length.
    pub scale: f64,
    /// The largest correction (deg).
    pub max_correction_deg: f64,
    /// The median correction (deg).
    pub median_correction_deg: f64,
    /// (samples corrected, of those outside the mesh) from the aggregation, when corrected.
    pub outside: Option<(usize, usize)>,
}

/// The selected sensor's in-situ (radial) correction: arrows from measured directions on a
/// grid over the field of view towards the corrected ones, magnified `scale` times (the mesh
/// map's scale when the sensor has one, so both compare).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InSituField {
    /// Sensor id.
    pub sensor: String,
    /// Why there is no field (fitting, not fitted and why); the rest is then empty.
    pub note: Option<String>,
    /// Whether the correction is used (the sensor's solution is the corrected solve).
    pub used: bool,
    /// The verdict in words (`used: …` / `fitted but not used: …`).
    pub reason: String,
    /// `k1 = … ± …`.
    pub parameters: String,
    /// Sensors sharing the model (more than one per antenna model).
    pub group: Vec<String>,
    /// Grid of measured directions (deg).
    pub grid: Vec<PlotPoint>,
    /// Arrow tips: measured + `scale` × correction (deg).
    pub tips: Vec<PlotPoint>,
    /// Arrows are drawn this many times the correction's length.
    pub scale: f64,
    /// The largest correction over the grid (deg).
    pub max_correction_deg: f64,
}

/// Grid columns and rows of the in-situ field.
const IN_SITU_GRID: (i32, i32) = (9, 7);

/// The in-situ field of sensor `index` (`None`: in-situ is off); `mesh_scale`: the mesh map's
/// arrow scale, if it has one.
fn in_situ_field(doc: &Document, index: usize, mesh_scale: Option<f64>) -> Option<InSituField> {
    let project = doc.project();
    let sensor = project.sensors.get(index)?;
    if project.settings.in_situ == crate::model::InSitu::Off {
        return None;
    }
    let mut out = InSituField {
        sensor: sensor.id.clone(),
        ..InSituField::default()
    };
    let live = doc.live();
    let report = match live.in_situ(index).map(|g| &g.outcome) {
        _ if live.in_situ_pending() => {
            out.note = Some("fitting the in-situ correction…".into());
            return Some(out);
        }
        None => {
            out.note = Some("in-situ correction not fitted".into());
            return Some(out);
        }
        Some(Err(e)) => {
            out.note = Some(format!("in-situ correction not fitted: {e}"));
            return Some(out);
        }
        Some(Ok(r)) if !r.sensor_indices.contains(&index) => {
            out.note = Some(
                "in-situ correction not fitted for this sensor: its plain solve is not ok                  (or the method is not Flexible)"
                    .into(),
            );
            return Some(out);
        }
        Some(Ok(r)) => r,
    };
    out.used = report.used;
    out.reason = report.reason.replace('≤', "<=");
    out.parameters = report.parameters_text();
    out.group = report.sensors.clone();
    let (na, ne) = IN_SITU_GRID;
    let (a, e) = (
        sensor.fov.azimuth_rad.to_degrees(),
        sensor.fov.elevation_rad.to_degrees(),
    );
    let mut corr = Vec::new();
    for i in 0..na {
        for j in 0..ne {
            let az = -a + 2.0 * a * f64::from(i) / f64::from(na - 1);
            let el = -e + 2.0 * e * f64::from(j) / f64::from(ne - 1);
            let Ok(c) = report.correction.correct_aoa(Aoa::from_deg(az, el)) else {
                continue;
            };
            let d = [
                c.azimuth_rad.to_degrees() - az,
                c.elevation_rad.to_degrees() - el,
            ];
            if d[0].is_finite() && d[1].is_finite() {
                out.grid.push(PlotPoint::new(az, el));
                corr.push(d);
            }
        }
    }
    out.max_correction_deg = corr.iter().map(|d| d[0].hypot(d[1])).fold(0.0, f64::max);
    let spacing = (2.0 * a / f64::from(na - 1)).min(2.0 * e / f64::from(ne - 1));
    out.scale = mesh_scale.unwrap_or_else(|| arrow_scale(out.max_correction_deg, spacing));
    out.tips = out
        .grid
        .iter()
        .zip(&corr)
        .map(|(g, d)| PlotPoint::new(g.x + out.scale * d[0], g.y + out.scale * d[1]))
        .collect();
    Some(out)
}

/// The field of a built map: nodes, magnified arrows and the boundary loops.
fn correction_field(map: &MeshMap, fov: &Fov) -> CorrectionField {
    let nodes: Vec<PlotPoint> = map
        .measured_deg()
        .iter()
        .map(|m| PlotPoint::new(m[0], m[1]))
        .collect();
    let corr_deg: Vec<[f64; 2]> = map
        .corrections_rad()
        .iter()
        .map(|c| [c[0].to_degrees(), c[1].to_degrees()])
        .collect();
    let mut lengths: Vec<f64> = corr_deg.iter().map(|c| c[0].hypot(c[1])).collect();
    lengths.sort_by(f64::total_cmp);
    let max = lengths.last().copied().unwrap_or(0.0);
    let median = lengths.get(lengths.len() / 2).copied().unwrap_or(0.0);
    // The node spacing: the median distance to the nearest other node.
    let mut nearest: Vec<f64> = nodes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            nodes
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, b)| (a.x - b.x).hypot(a.y - b.y))
                .fold(f64::INFINITY, f64::min)
        })
        .filter(|d| d.is_finite())
        .collect();
    nearest.sort_by(f64::total_cmp);
    let spacing = nearest.get(nearest.len() / 2).copied().unwrap_or(10.0);
    let scale = arrow_scale(max, spacing);
    let tips = nodes
        .iter()
        .zip(&corr_deg)
        .map(|(n, c)| PlotPoint::new(n.x + scale * c[0], n.y + scale * c[1]))
        .collect();
    let (a, e) = (fov.azimuth_rad.to_degrees(), fov.elevation_rad.to_degrees());
    CorrectionField {
        nodes,
        tips,
        boundary: boundary_loops(map),
        fov: vec![
            PlotPoint::new(-a, -e),
            PlotPoint::new(a, -e),
            PlotPoint::new(a, e),
            PlotPoint::new(-a, e),
            PlotPoint::new(-a, -e),
        ],
        fov_deg: [a, e],
        scale,
        max_correction_deg: max,
        median_correction_deg: median,
        ..CorrectionField::default()
    }
}

/// A round magnification (1, 2, 2.5, 5, 10, 20 …) that makes the longest arrow about one and
/// a half node spacings long, so arrows are visible without burying their neighbours.
pub fn arrow_scale(max_correction_deg: f64, spacing_deg: f64) -> f64 {
    if max_correction_deg.is_nan() || max_correction_deg <= 1e-12 || !spacing_deg.is_finite() {
        return 1.0;
    }
    let want = 1.5 * spacing_deg / max_correction_deg;
    let mut best = 1.0;
    for decade in 0..6 {
        for m in [1.0, 2.0, 2.5, 5.0] {
            let k = m * 10f64.powi(decade);
            if k <= want {
                best = k;
            }
        }
    }
    best
}

/// The boundary edges chained into closed loops.
fn boundary_loops(map: &MeshMap) -> Vec<Vec<PlotPoint>> {
    let m = map.measured_deg();
    let at = |i: usize| m.get(i).map(|p| PlotPoint::new(p[0], p[1]));
    let mut edges: Vec<(usize, usize)> = map.boundary().to_vec();
    let mut loops = Vec::new();
    while let Some((start, mut next)) = edges.pop() {
        let mut line: Vec<PlotPoint> = at(start).into_iter().chain(at(next)).collect();
        while next != start {
            let Some(k) = edges.iter().position(|e| e.0 == next) else {
                break;
            };
            next = edges.swap_remove(k).1;
            line.extend(at(next));
        }
        loops.push(line);
    }
    loops
}

/// The map sensor `index` names, built, or why it cannot be used (`None`: it names none).
fn sensor_map(project: &crate::model::Project, index: usize) -> Option<Result<MeshMap, String>> {
    let name = project.sensors.get(index)?.correction.as_ref()?;
    Some(match project.correction_map(name) {
        Some(m) => MeshMap::build(m).map_err(|e| e.to_string()),
        None => Err(format!("the project has no map named '{name}'")),
    })
}

const WEDGE_RANGE_M: f64 = 2.0;

fn project(v: &Vector3<f64>, view: usize) -> [f64; 2] {
    if view == 0 { [v.x, v.y] } else { [v.x, v.z] }
}

fn pose_shape(pose: &Pose, fov: &Fov, view: usize) -> PoseShape {
    let r = pose.world_from_sensor_rotation();
    let p = pose.position_m;
    let tip = p + r * Vector3::new(1.0, 0.0, 0.0);
    let mut wedge = vec![PlotPoint::from(project(&p, view))];
    let n = 16;
    for k in 0..=n {
        let t = -1.0 + 2.0 * f64::from(k) / f64::from(n);
        let aoa = if view == 0 {
            Aoa::new(t * fov.azimuth_rad, 0.0)
        } else {
            Aoa::new(0.0, t * fov.elevation_rad)
        };
        let q = p + r * aoa.direction_in_sensor() * WEDGE_RANGE_M;
        wedge.push(PlotPoint::from(project(&q, view)));
    }
    wedge.push(PlotPoint::from(project(&p, view)));
    PoseShape {
        at: project(&p, view),
        tip: project(&tip, view),
        wedge,
    }
}

fn fov_outline(fov: &Fov) -> Vec<PlotPoint> {
    let um = fov.azimuth_rad.tan();
    let te = fov.elevation_rad.tan();
    let n = 24;
    let mut out = Vec::with_capacity(2 * n + 3);
    for k in 0..=n {
        let u = -um + 2.0 * um * k as f64 / n as f64;
        out.push(PlotPoint::new(u, (1.0 + u * u).sqrt() * te));
    }
    for k in 0..=n {
        let u = um - 2.0 * um * k as f64 / n as f64;
        out.push(PlotPoint::new(u, -(1.0 + u * u).sqrt() * te));
    }
    if let Some(first) = out.first().copied() {
        out.push(first);
    }
    out
}

/// The empirical CDF as steps; sorts `values` in place (finite values only).
fn cdf(values: &mut Vec<f64>) -> Vec<PlotPoint> {
    values.retain(|v| v.is_finite());
    let n = values.len();
    cdf_of(values, n)
}

/// The empirical CDF as steps over `total` values of which `values` are the finite ones (so a
/// curve with failures stops below 1); sorts `values` in place.
pub fn cdf_of(values: &mut Vec<f64>, total: usize) -> Vec<PlotPoint> {
    crate::stats::cdf_steps(values, total)
        .into_iter()
        .map(|[x, y]| PlotPoint::new(x, y))
        .collect()
}

impl PlotCache {
    /// Recomputes if the document, its reports or the selection changed since the last call.
    /// Returns true if it recomputed.
    pub fn refresh(&mut self, doc: &Document, selection: &Selection) -> bool {
        let key = (doc.state(), doc.live().version(), selection.clone());
        if self.key.as_ref() == Some(&key) {
            return false;
        }
        self.rebuild(doc, selection);
        self.key = Some(key);
        true
    }

    fn rebuild(&mut self, doc: &Document, selection: &Selection) {
        let project = doc.project();
        // Sensor shapes: recomputed only for sensors whose rough pose, FOV or solution changed
        // (a drag changes one of 200).
        let old: std::collections::HashMap<&str, &SensorShape> =
            self.sensors.iter().map(|s| (s.id.as_str(), s)).collect();
        let sensors: Vec<SensorShape> = project
            .sensors
            .iter()
            .enumerate()
            .map(|(index, s)| {
                // The pose shown is the pose exported: the site adjustment's when it ran.
                let shown = doc.shown_pose(index);
                let status = shown.map(|(_, s)| s);
                let solved_pose = shown.filter(|(_, s)| *s == Status::Ok).map(|(p, _)| p);
                let inputs = (s.rough_pose, s.rough_known, s.fov, solved_pose);
                if let Some(prev) = old.get(s.id.as_str())
                    && prev.inputs == inputs
                {
                    let mut shape = (*prev).clone();
                    shape.index = index;
                    shape.status = status;
                    return shape;
                }
                SensorShape {
                    id: s.id.clone(),
                    index,
                    rough: [
                        pose_shape(&s.rough_pose, &s.fov, 0),
                        pose_shape(&s.rough_pose, &s.fov, 1),
                    ],
                    rough_known: s.rough_known,
                    solved: solved_pose
                        .map(|p| [pose_shape(&p, &s.fov, 0), pose_shape(&p, &s.fov, 1)]),
                    status,
                    inputs,
                }
            })
            .collect();
        drop(old);
        self.sensors = sensors;
        // Points and their sample counts: only when the points or the samples changed.
        let points_key = (doc.series_count(), doc.sample_count());
        // Estimated tag positions: where the site adjustment put them.
        let estimates: std::collections::HashMap<&str, &crate::calibrate::PointAdjusted> = doc
            .site_adjustment()
            .map(|a| a.points.iter().map(|p| (p.id.as_str(), p)).collect())
            .unwrap_or_default();
        self.points = project
            .points
            .iter()
            .map(|p| {
                let at = estimates
                    .get(p.id.as_str())
                    .filter(|_| !p.surveyed)
                    .map_or(p.point_in_world, |e| e.position_m);
                PointShape {
                    id: p.id.clone(),
                    at: [project_point(&at, 0), project_point(&at, 1)],
                    role: p.role,
                    surveyed: p.surveyed,
                }
            })
            .collect();
        self.point_covariance = project
            .points
            .iter()
            .map(|p| {
                estimates
                    .get(p.id.as_str())
                    .filter(|_| !p.surveyed)
                    .and_then(|e| e.covariance)
            })
            .collect();
        self.tdoa = doc
            .site_adjustment()
            .and_then(|a| tdoa_residuals(project, a));
        if self.points_key != Some(points_key) || self.points_source != project.points {
            let mut counts: std::collections::HashMap<&str, (usize, usize)> =
                std::collections::HashMap::new();
            for s in &project.samples {
                let c = counts.entry(s.point.as_str()).or_default();
                c.0 += s.len();
                c.1 += 1;
            }
            self.point_samples = project
                .points
                .iter()
                .map(|p| counts.get(p.id.as_str()).copied().unwrap_or_default())
                .collect();
            self.points_source = project.points.clone();
            self.points_key = Some(points_key);
        }
        for (view, layer) in self.layers.iter_mut().enumerate() {
            let pt = |a: [f64; 2]| PlotPoint::new(a[0], a[1]);
            *layer = SiteLayer::default();
            for s in &self.sensors {
                if s.rough_known.is_complete() {
                    layer.rough_at.push(pt(s.rough[view].at));
                    layer.rough_tip.push(pt(s.rough[view].tip));
                } else if s.rough_known.position {
                    layer.rough_position_only.push(pt(s.rough[view].at));
                }
                if let Some(solved) = &s.solved {
                    layer.solved_at.push(pt(solved[view].at));
                    layer.solved_tip.push(pt(solved[view].tip));
                }
            }
            for (p, cov) in self.points.iter().zip(&self.point_covariance) {
                match p.role {
                    Role::Calibration if !p.surveyed => layer.estimated.push(pt(p.at[view])),
                    Role::Calibration => layer.calibration.push(pt(p.at[view])),
                    Role::Test => layer.test.push(pt(p.at[view])),
                }
                // The plan's x-y block, the elevation's x-z block.
                if let Some(c) = cov {
                    let j = if view == 0 { 1 } else { 2 };
                    let block = [[c[(0, 0)], c[(0, j)]], [c[(j, 0)], c[(j, j)]]];
                    layer.ellipses.extend(ellipse(p.at[view], block));
                }
            }
        }
        let selected = selection.sensor().and_then(|id| project.sensor_index(id));
        let map = selected.and_then(|i| sensor_map(project, i));
        self.image = selected.map(|i| image_plane(doc, i, map.as_ref()));
        let correction = selected.map(|i| self.correction_of(doc, i, map.as_ref()));
        self.correction = correction;
        let mesh_scale = self
            .correction
            .as_ref()
            .filter(|f| !f.nodes.is_empty() && f.error.is_none())
            .map(|f| f.scale);
        self.in_situ = selected.and_then(|i| in_situ_field(doc, i, mesh_scale));
        self.residuals = residuals(doc, selected);
    }
}

impl PlotCache {
    /// The selected sensor's correction view; the field is recomputed only when its map (or
    /// field of view) changed.
    fn correction_of(
        &mut self,
        doc: &Document,
        index: usize,
        map: Option<&Result<MeshMap, String>>,
    ) -> CorrectionField {
        let project = doc.project();
        let sensor = &project.sensors[index];
        let source = sensor
            .correction
            .as_deref()
            .and_then(|n| project.correction_map(n));
        let mut field = match (map, source) {
            (Some(Ok(built)), Some(source)) => {
                let key = (source.clone(), sensor.fov);
                match &self.correction {
                    Some(old) if self.correction_key.as_ref() == Some(&key) => old.clone(),
                    _ => {
                        self.correction_key = Some(key);
                        correction_field(built, &sensor.fov)
                    }
                }
            }
            (Some(Err(e)), _) => CorrectionField {
                error: Some(e.clone()),
                ..CorrectionField::default()
            },
            _ => CorrectionField::default(),
        };
        field.sensor = sensor.id.clone();
        field.map = sensor.correction.clone();
        if field.fov.is_empty() {
            // Without a usable map the view still draws the field of view (in-situ field).
            let (a, e) = (
                sensor.fov.azimuth_rad.to_degrees(),
                sensor.fov.elevation_rad.to_degrees(),
            );
            field.fov = vec![
                PlotPoint::new(-a, -e),
                PlotPoint::new(a, -e),
                PlotPoint::new(a, e),
                PlotPoint::new(-a, e),
                PlotPoint::new(-a, -e),
            ];
            field.fov_deg = [a, e];
        }
        field.applied = project.settings.apply_corrections;
        field.outside = doc.live().data(index).and_then(|d| match &d.correction {
            crate::solve::CorrectionUse::Mesh {
                samples,
                extrapolated,
                ..
            } => Some((*samples, *extrapolated)),
            _ => None,
        });
        if let Some(crate::solve::CorrectionUse::Failed { message, .. }) =
            doc.live().data(index).map(|d| &d.correction)
            && field.error.is_none()
        {
            field.error = Some(message.clone());
        }
        field
    }
}

fn project_point(v: &Vector3<f64>, view: usize) -> [f64; 2] {
    project(v, view)
}

fn image_plane(doc: &Document, index: usize, map: Option<&Result<MeshMap, String>>) -> ImagePlane {
    let project = doc.project();
    let sensor = &project.sensors[index];
    // Corrected samples where the sensor's map applies (as the aggregation corrects them).
    let map = map
        .and_then(|m| m.as_ref().ok())
        .filter(|_| project.settings.apply_corrections);
    let mut out = ImagePlane {
        sensor: sensor.id.clone(),
        fov: fov_outline(&sensor.fov),
        corrected_by: map.map(|m| m.name.clone()),
        ..ImagePlane::default()
    };
    let wide = Fov {
        azimuth_rad: 80f64.to_radians(),
        elevation_rad: 80f64.to_radians(),
    };
    let to_plot = |az: f64, el: f64| {
        let aoa = Aoa::new(az, el);
        if aoa.within(&wide) {
            aoa.to_image().ok().map(|p| PlotPoint::new(p.u, p.v))
        } else {
            None
        }
    };
    for series in project.samples.iter().filter(|s| s.sensor == sensor.id) {
        for (az, el) in series.azimuth_rad().iter().zip(series.elevation_rad()) {
            match map {
                Some(m) => {
                    let c = m.correct(*az, *el);
                    out.samples.extend(to_plot(c.azimuth_rad, c.elevation_rad));
                    out.raw_samples.extend(to_plot(*az, *el));
                }
                None => out.samples.extend(to_plot(*az, *el)),
            }
        }
    }
    if let Some(data) = doc.live().data(index) {
        for o in &data.test_observations {
            out.measured_test
                .push(PlotPoint::new(o.measured_image.u, o.measured_image.v));
            out.test_labels.push((
                o.point.to_string(),
                PlotPoint::new(o.measured_image.u, o.measured_image.v),
            ));
        }
        for o in &data.observations {
            let m = PlotPoint::new(o.measured_image.u, o.measured_image.v);
            out.measured.push(m);
            out.labels.push((o.point.to_string(), m));
            // An incomplete rough pose predicts nothing (its unknown parts are placeholders).
            if sensor.rough_known.is_complete()
                && let Some(p) = predict_image(&sensor.rough_pose, &o.point_in_world)
            {
                out.predicted_rough.push(p);
            }
        }
        // With a site adjustment the predictions are its pose's (the pose shown and
        // exported), at the estimated positions of tags that were not surveyed.
        if let (Some(a), Some(s)) = (doc.site_adjustment(), doc.site_sensor(index)) {
            for o in &data.unsurveyed_observations {
                let m = PlotPoint::new(o.measured_image.u, o.measured_image.v);
                out.measured.push(m);
                out.labels.push((o.point.to_string(), m));
            }
            for o in data
                .observations
                .iter()
                .chain(&data.unsurveyed_observations)
            {
                let q = a
                    .points
                    .iter()
                    .find(|p| !p.surveyed && *p.id == *o.point)
                    .map_or(o.point_in_world, |p| p.position_m);
                let m = PlotPoint::new(o.measured_image.u, o.measured_image.v);
                match predict_image(&s.pose, &q) {
                    Some(p) => {
                        out.residual_from.push(m);
                        out.predicted.push(p);
                    }
                    None => out.unused.push(m),
                }
            }
            for r in data.held_out_residuals(&s.pose) {
                out.test_residual_from
                    .push(PlotPoint::new(r.measured_image.u, r.measured_image.v));
                out.test_predicted
                    .push(PlotPoint::new(r.predicted_image.u, r.predicted_image.v));
            }
        } else if let Some(report) = doc.report(index) {
            for r in &report.residuals {
                let m = PlotPoint::new(r.measured_image.u, r.measured_image.v);
                if r.used {
                    out.residual_from.push(m);
                    out.predicted
                        .push(PlotPoint::new(r.predicted_image.u, r.predicted_image.v));
                } else {
                    out.unused.push(m);
                }
            }
            for r in data.held_out_residuals(&report.pose) {
                out.test_residual_from
                    .push(PlotPoint::new(r.measured_image.u, r.measured_image.v));
                out.test_predicted
                    .push(PlotPoint::new(r.predicted_image.u, r.predicted_image.v));
            }
            // Points the solve could not use at all (behind the sensor at its rough pose).
            for rejected in &report.rejected_points {
                if let Some(o) = data.observations.iter().find(|o| o.point == rejected.point) {
                    out.unused
                        .push(PlotPoint::new(o.measured_image.u, o.measured_image.v));
                }
            }
        }
    }
    out
}

/// Where `pose` puts a world point on its image plane (`None` behind it).
fn predict_image(pose: &Pose, point_in_world: &Vector3<f64>) -> Option<PlotPoint> {
    let p =
        crate::geometry::ImagePoint::from_point_in_sensor(&pose.point_in_sensor(point_in_world))
            .ok()?;
    Some(PlotPoint::new(p.u, p.v))
}

fn residuals(doc: &Document, selected: Option<usize>) -> Residuals {
    let mut out = Residuals::default();
    let magnitude = |r: &crate::solve::PointResidual| {
        let [a, e] = r.angles_rad();
        a.hypot(e).to_degrees()
    };
    let (mut all, mut test) = (Vec::new(), Vec::new());
    for i in 0..doc.project().sensors.len() {
        if let Some(report) = doc.report(i) {
            all.extend(report.residuals.iter().filter(|r| r.used).map(magnitude));
            // Held out only where the pose is trustworthy, as the Accuracy tab uses them.
            if let Some(data) = doc.live().data(i)
                && report.status() == Status::Ok
            {
                test.extend(data.held_out_residuals(&report.pose).iter().map(magnitude));
            }
        }
    }
    out.cdf_all = cdf(&mut all);
    out.p90_all_deg = crate::stats::nearest_rank(&all, 0.9);
    out.cdf_test = cdf(&mut test);
    out.p90_test_deg = crate::stats::nearest_rank(&test, 0.9);
    if let Some(a) = doc.site_adjustment() {
        let mut first = 0.0;
        for phase in &a.phases {
            let history = &phase.report.lsq.cost_history;
            let mut line = cost_log10(history);
            for p in &mut line {
                p.x += first;
            }
            first += history.len().saturating_sub(1) as f64;
            out.cost_phases.push((phase.name, line));
        }
    }
    if let Some(a) = doc.site_adjustment()
        && let Some(phase) = a.last()
        && !phase.input.aoa.is_empty()
    {
        // The site adjustment's AOA residuals: those of the poses shown.
        let input = &phase.input;
        let res = &phase.report.aoa_residuals_rad;
        all = res.iter().map(|r| r[0].hypot(r[1]).to_degrees()).collect();
        out.cdf_all = cdf(&mut all);
        out.p90_all_deg = crate::stats::nearest_rank(&all, 0.9);
        let mut test = Vec::new();
        for i in 0..doc.project().sensors.len() {
            if let (Some(d), Some(s)) = (doc.live().data(i), doc.site_sensor(i))
                && s.status == Status::Ok
            {
                test.extend(d.held_out_residuals(&s.pose).iter().map(magnitude));
            }
        }
        out.cdf_test = cdf(&mut test);
        out.p90_test_deg = crate::stats::nearest_rank(&test, 0.9);
        if let Some(i) = selected {
            let mut mine = Vec::new();
            for (t, r) in input.aoa.iter().zip(res).filter(|(t, _)| t.sensor == i) {
                out.points.push(
                    input
                        .points
                        .get(t.point)
                        .map(|p| p.id.clone())
                        .unwrap_or_default(),
                );
                out.azimuth_deg.push(r[0].to_degrees());
                out.elevation_deg.push(r[1].to_degrees());
                mine.push(r[0].hypot(r[1]).to_degrees());
            }
            out.test_from = out.points.len();
            if let Some(data) = doc.live().data(i)
                && let Some(s) = doc.site_sensor(i)
            {
                for r in data.held_out_residuals(&s.pose) {
                    let [az, el] = r.angles_rad();
                    out.points.push(r.point.to_string());
                    out.azimuth_deg.push(az.to_degrees());
                    out.elevation_deg.push(el.to_degrees());
                }
            }
            out.cdf_selected = cdf(&mut mine);
        }
        return out;
    }
    if let Some(i) = selected
        && let Some(report) = doc.report(i)
    {
        let held_out = doc
            .live()
            .data(i)
            .map(|d| d.held_out_residuals(&report.pose))
            .unwrap_or_default();
        out.test_from = report.residuals.len();
        for r in report.residuals.iter().chain(&held_out) {
            let [a, e] = r.angles_rad();
            out.points.push(r.point.to_string());
            out.azimuth_deg.push(a.to_degrees());
            out.elevation_deg.push(e.to_degrees());
        }
        let mut selected: Vec<f64> = report
            .residuals
            .iter()
            .filter(|r| r.used)
            .map(magnitude)
            .collect();
        out.cdf_selected = cdf(&mut selected);
        out.cost_log10 = cost_log10(&report.cost_history);
    }
    out
}

fn cost_log10(history: &[f64]) -> Vec<PlotPoint> {
    history
        .iter()
        .enumerate()
        .map(|(k, c)| PlotPoint::new(k as f64, c.max(1e-300).log10()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::Edit;

    /// The incremental rebuild (reusing unchanged sensors and points) draws exactly what a
    /// fresh cache draws.
    #[test]
    fn incremental_rebuild_equals_a_fresh_one() {
        let mut doc = Document::new(crate::sim::example_project().unwrap(), None);
        let sel = Selection::Sensor("S2".into());
        let mut cache = PlotCache::default();
        assert!(cache.refresh(&doc, &sel));
        assert!(
            !cache.refresh(&doc, &sel),
            "nothing changed: nothing rebuilt"
        );
        let mut s = doc.project().sensors[1].clone();
        s.rough_pose.yaw_rad += 0.1;
        doc.apply(
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(s),
            },
            "yaw",
            None,
        )
        .unwrap();
        let mut p = doc.project().points[2].clone();
        p.point_in_world.x += 0.4;
        doc.apply(Edit::SetPoint { index: 2, point: p }, "move", None)
            .unwrap();
        doc.apply(Edit::RemovePoint { index: 5 }, "delete", None)
            .unwrap();
        assert!(cache.refresh(&doc, &sel));
        let mut fresh = PlotCache::default();
        fresh.refresh(&doc, &sel);
        assert_eq!(cache.sensors, fresh.sensors);
        assert_eq!(cache.points, fresh.points);
        assert_eq!(cache.point_samples, fresh.point_samples);
        assert_eq!(cache.layers, fresh.layers);
        assert_eq!(cache.image, fresh.image);
        assert_eq!(cache.correction, fresh.correction);
        assert_eq!(cache.residuals, fresh.residuals);
        let moved = &cache.points[2];
        assert_eq!(moved.at[0][0], doc.project().points[2].point_in_world.x);
    }

    #[test]
    fn cdf_and_quantile() {
        let mut v = vec![3.0, 1.0, f64::NAN, 2.0, 4.0];
        let c = cdf(&mut v);
        assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(c.first().map(|p| (p.x, p.y)), Some((0.0, 0.0)));
        assert_eq!(c.last().map(|p| (p.x, p.y)), Some((4.0, 1.0)));
        assert_eq!(crate::stats::nearest_rank(&v, 0.5), Some(2.0));
        assert_eq!(crate::stats::nearest_rank(&v, 0.9), Some(4.0));
    }
}
