//! The project file: RON, human-readable and editable, units in field names.
//!
//! ```text
//! (
//!     format_version: 1,
//!     name: "thesis external experiment",
//!     settings: (method: "flexible", aggregator: "huber", ...),
//!     sensors: [
//!         (id: "S1", label: None, rough: (position_m: (0.5, 0.4, 2.3), yaw_deg: 25.0, pitch_deg: -15.0, roll_deg: 0.0),
//!          fixed: "", cable_offset_m: None, fov_azimuth_deg: 65.0, fov_elevation_deg: 50.0, solved: None),
//!     ],
//!     points: [(id: "P01", position_m: (1.0, 1.0, 0.91), sigma_m: Some(0.005), role: calibration)],
//!     samples: [(sensor: "S1", point: "P01", aoa_deg: [(12.31, -21.07), ...], time_s: [])],
//! )
//! ```
//!
//! `//` comments are allowed anywhere. A file of another `format_version` is refused with a
//! message saying which version it is; unknown fields are errors (they are usually typos).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::aggregate::{AggregateSettings, Aggregator};
use crate::geometry::{Fov, Pose};
use crate::model::{
    FixedParams, ModelError, Project, Role, SampleColumns, SampleSeries, Sensor, SolvedPose,
    SurveyPoint,
};
use crate::solve::{Method, Residuals, SolverSettings, Status};

use super::{IoError, Progress, write_atomic};

/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// Reads only `format_version` (0 when missing), ignoring everything else.
#[derive(Deserialize)]
struct VersionProbe {
    #[serde(default)]
    format_version: u32,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectFile {
    format_version: u32,
    name: String,
    #[serde(default)]
    settings: SettingsFile,
    sensors: Vec<SensorFile>,
    points: Vec<PointFile>,
    #[serde(default)]
    samples: Vec<SeriesFile>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SettingsFile {
    method: Method,
    residuals: Residuals,
    aggregator: Aggregator,
    outlier_cutoff_sigma: f64,
    huber_k_sigma: f64,
    max_iterations: usize,
    step_tolerance_m: f64,
    step_tolerance_rad: f64,
    max_condition: f64,
}

impl Default for SettingsFile {
    fn default() -> Self {
        Self::from(&SolverSettings::default())
    }
}

impl From<&SolverSettings> for SettingsFile {
    fn from(s: &SolverSettings) -> Self {
        Self {
            method: s.method,
            residuals: s.residuals,
            aggregator: s.aggregation.aggregator,
            outlier_cutoff_sigma: s.aggregation.outlier_cutoff,
            huber_k_sigma: s.aggregation.huber_k,
            max_iterations: s.max_iterations,
            step_tolerance_m: s.step_tolerance_m,
            step_tolerance_rad: s.step_tolerance_rad,
            max_condition: s.max_condition,
        }
    }
}

impl From<&SettingsFile> for SolverSettings {
    fn from(s: &SettingsFile) -> Self {
        Self {
            method: s.method,
            residuals: s.residuals,
            aggregation: AggregateSettings {
                aggregator: s.aggregator,
                outlier_cutoff: s.outlier_cutoff_sigma,
                huber_k: s.huber_k_sigma,
            },
            max_iterations: s.max_iterations,
            step_tolerance_m: s.step_tolerance_m,
            step_tolerance_rad: s.step_tolerance_rad,
            max_condition: s.max_condition,
        }
    }
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct PoseFile {
    position_m: (f64, f64, f64),
    yaw_deg: f64,
    pitch_deg: f64,
    roll_deg: f64,
}

impl From<&Pose> for PoseFile {
    fn from(p: &Pose) -> Self {
        Self {
            position_m: (p.position_m.x, p.position_m.y, p.position_m.z),
            yaw_deg: deg(p.yaw_rad),
            pitch_deg: deg(p.pitch_rad),
            roll_deg: deg(p.roll_rad),
        }
    }
}

impl From<&PoseFile> for Pose {
    fn from(p: &PoseFile) -> Self {
        let (x, y, z) = p.position_m;
        Pose::from_deg([x, y, z], p.yaw_deg, p.pitch_deg, p.roll_deg)
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SolvedFile {
    pose: PoseFile,
    status: Status,
    method: Method,
    /// x, y, z in metres; yaw, pitch, roll in degrees.
    sigma_m_deg: (f64, f64, f64, f64, f64, f64),
    rms_deg: f64,
    iterations: usize,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    id: String,
    #[serde(default)]
    label: Option<String>,
    rough: PoseFile,
    #[serde(default)]
    fixed: String,
    #[serde(default)]
    cable_offset_m: Option<f64>,
    #[serde(default = "default_fov_az")]
    fov_azimuth_deg: f64,
    #[serde(default = "default_fov_el")]
    fov_elevation_deg: f64,
    #[serde(default)]
    solved: Option<SolvedFile>,
}

fn default_fov_az() -> f64 {
    Fov::default().azimuth_rad.to_degrees()
}

fn default_fov_el() -> f64 {
    Fov::default().elevation_rad.to_degrees()
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointFile {
    id: String,
    position_m: (f64, f64, f64),
    #[serde(default)]
    sigma_m: Option<f64>,
    #[serde(default)]
    role: Role,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesFile {
    sensor: String,
    point: String,
    /// (azimuth, elevation) in degrees, one pair per sample.
    aoa_deg: Vec<(f64, f64)>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    time_s: Vec<f64>,
}

/// The shortest decimal degrees value that converts back to exactly `rad`, so files stay
/// readable (`12.345`, not `12.345000000000001`) and loading gives back the same radians. Not
/// every double is `x.to_radians()` of some `x`; then the closest one is taken (1 ulp off), and
/// saving the loaded project again gives the same file.
fn deg(rad: f64) -> f64 {
    if !rad.is_finite() {
        return rad.to_degrees();
    }
    let d = rad.to_degrees();
    let mut best = d;
    let mut best_err = (d.to_radians() - rad).abs();
    let mut consider = |v: f64| -> bool {
        let err = (v.to_radians() - rad).abs();
        if err < best_err {
            best = v;
            best_err = err;
        }
        err == 0.0
    };
    for precision in 0..=17 {
        if let Ok(v) = format!("{d:.precision$}").parse::<f64>()
            && consider(v)
        {
            return v;
        }
    }
    let (mut up, mut down) = (d, d);
    for _ in 0..4 {
        up = up.next_up();
        down = down.next_down();
        if consider(up) || consider(down) {
            break;
        }
    }
    best
}

fn to_file(project: &Project) -> ProjectFile {
    ProjectFile {
        format_version: FORMAT_VERSION,
        name: project.name.clone(),
        settings: SettingsFile::from(&project.settings),
        sensors: project
            .sensors
            .iter()
            .map(|s| SensorFile {
                id: s.id.clone(),
                label: s.label.clone(),
                rough: PoseFile::from(&s.rough_pose),
                fixed: s.fixed.to_string(),
                cable_offset_m: s.cable_offset_m,
                fov_azimuth_deg: deg(s.fov.azimuth_rad),
                fov_elevation_deg: deg(s.fov.elevation_rad),
                solved: s.solved.as_ref().map(|v| {
                    let g = v.sigma;
                    SolvedFile {
                        pose: PoseFile::from(&v.pose),
                        status: v.status,
                        method: v.method,
                        sigma_m_deg: (g[0], g[1], g[2], deg(g[3]), deg(g[4]), deg(g[5])),
                        rms_deg: deg(v.rms_rad),
                        iterations: v.iterations,
                    }
                }),
            })
            .collect(),
        points: project
            .points
            .iter()
            .map(|p| PointFile {
                id: p.id.clone(),
                position_m: (p.point_in_world.x, p.point_in_world.y, p.point_in_world.z),
                sigma_m: p.sigma_m,
                role: p.role,
            })
            .collect(),
        samples: project
            .samples
            .iter()
            .map(|s| SeriesFile {
                sensor: s.sensor.clone(),
                point: s.point.clone(),
                aoa_deg: s
                    .azimuth_rad()
                    .iter()
                    .zip(s.elevation_rad())
                    .map(|(a, e)| (deg(*a), deg(*e)))
                    .collect(),
                time_s: s.time_s().to_vec(),
            })
            .collect(),
    }
}

fn from_file(file: ProjectFile) -> Result<Project, ModelError> {
    let mut sensors = Vec::with_capacity(file.sensors.len());
    for s in file.sensors {
        let fixed = FixedParams::parse(&s.fixed).map_err(|message| ModelError::BadFixed {
            sensor: s.id.clone(),
            message,
        })?;
        sensors.push(Sensor {
            label: s.label,
            rough_pose: Pose::from(&s.rough),
            fixed,
            cable_offset_m: s.cable_offset_m,
            fov: Fov {
                azimuth_rad: s.fov_azimuth_deg.to_radians(),
                elevation_rad: s.fov_elevation_deg.to_radians(),
            },
            solved: s.solved.map(|v| {
                let g = v.sigma_m_deg;
                SolvedPose {
                    pose: Pose::from(&v.pose),
                    status: v.status,
                    method: v.method,
                    sigma: [
                        g.0,
                        g.1,
                        g.2,
                        g.3.to_radians(),
                        g.4.to_radians(),
                        g.5.to_radians(),
                    ],
                    rms_rad: v.rms_deg.to_radians(),
                    iterations: v.iterations,
                }
            }),
            id: s.id,
        });
    }
    let points = file
        .points
        .into_iter()
        .map(|p| SurveyPoint {
            id: p.id,
            point_in_world: nalgebra::Vector3::new(p.position_m.0, p.position_m.1, p.position_m.2),
            sigma_m: p.sigma_m,
            role: p.role,
        })
        .collect();
    let samples = file
        .samples
        .into_iter()
        .map(|s| {
            SampleSeries::with_columns(
                s.sensor,
                s.point,
                SampleColumns {
                    azimuth_rad: s.aoa_deg.iter().map(|(a, _)| a.to_radians()).collect(),
                    elevation_rad: s.aoa_deg.iter().map(|(_, e)| e.to_radians()).collect(),
                    time_s: s.time_s,
                },
            )
        })
        .collect();
    let project = Project {
        name: file.name,
        sensors,
        points,
        samples,
        settings: SolverSettings::from(&file.settings),
    };
    project.validate()?;
    Ok(project)
}

/// The 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The id quoted in a "sensor 'S1' …" / "point 'P1' …" message, with its kind.
fn subject(what: &str) -> Option<(&'static str, &str)> {
    for kind in ["sensor", "point"] {
        if let Some(rest) = what.strip_prefix(kind).and_then(|r| r.strip_prefix(" '")) {
            return rest.split('\'').next().map(|id| (kind, id));
        }
    }
    None
}

/// Best-effort place of a semantic error: the entry (or field) it is about.
fn locate(text: &str, error: &ModelError) -> (usize, usize) {
    let id_field = |id: &str| format!("id: \"{id}\"");
    let find_nth = |pattern: &str, nth: usize| text.match_indices(pattern).map(|(i, _)| i).nth(nth);
    let offset = match error {
        ModelError::DuplicateSensor(id) | ModelError::DuplicatePoint(id) => {
            find_nth(&id_field(id), 1)
        }
        ModelError::UnknownSensor(id) => find_nth(&format!("sensor: \"{id}\""), 0),
        ModelError::UnknownPoint(id) => find_nth(&format!("point: \"{id}\""), 0),
        ModelError::BadSeries { sensor, point, .. } => {
            let (s, p) = (
                format!("sensor: \"{sensor}\""),
                format!("point: \"{point}\""),
            );
            text.match_indices(&s)
                .map(|(i, _)| i)
                .find(|&i| text[i..].get(..200).is_some_and(|w| w.contains(&p)))
        }
        ModelError::BadFixed { sensor, .. } => {
            find_nth(&id_field(sensor), 0).and_then(|at| text[at..].find("fixed:").map(|f| at + f))
        }
        ModelError::BadSetting(_) => text.find("settings:"),
        ModelError::NonFinite { what } | ModelError::OutOfRange { what, .. } => {
            subject(what).and_then(|(_, id)| find_nth(&id_field(id), 0))
        }
        ModelError::EmptyId(_) => text.find("id: \"\""),
    };
    offset.map_or((1, 1), |o| line_col(text, o))
}

/// Parses project text; `file` is used in messages.
pub fn parse_project(file: &Path, text: &str) -> Result<Project, IoError> {
    let spanned = |e: ron::error::SpannedError| {
        IoError::parse(
            file,
            e.span.start.line.max(1),
            e.span.start.col.max(1),
            e.code.to_string(),
        )
    };
    let probe: VersionProbe = ron::from_str(text).map_err(spanned)?;
    match probe.format_version {
        0 => {
            return Err(IoError::parse(
                file,
                1,
                1,
                "not a Boresight project: no 'format_version' field",
            ));
        }
        v if v > FORMAT_VERSION => {
            return Err(IoError::Version {
                file: file.to_path_buf(),
                found: v,
                supported: FORMAT_VERSION,
                hint: ": it was written by a newer Boresight; update Boresight to open it",
            });
        }
        v if v < FORMAT_VERSION => {
            return Err(IoError::Version {
                file: file.to_path_buf(),
                found: v,
                supported: FORMAT_VERSION,
                hint: ": this version is no longer read",
            });
        }
        _ => {}
    }
    let parsed: ProjectFile = ron::from_str(text).map_err(spanned)?;
    from_file(parsed).map_err(|e| {
        let (line, column) = locate(text, &e);
        IoError::parse(file, line, column, e.to_string())
    })
}

/// Reads a project file.
pub fn load_project(path: &Path) -> Result<Project, IoError> {
    load_project_with(path, &Progress::new())
}

/// [`load_project`], reporting bytes to `progress` and stopping with [`IoError::Cancelled`]
/// when it is cancelled.
pub fn load_project_with(path: &Path, progress: &Progress) -> Result<Project, IoError> {
    if progress.is_cancelled() {
        return Err(IoError::Cancelled {
            file: path.to_path_buf(),
        });
    }
    let text = super::read_text(path).map_err(|e| IoError::io(path, e))?;
    parse_project(path, &text)
}

/// The project as RON text, with a header comment.
pub fn project_to_string(project: &Project) -> Result<String, IoError> {
    super::note_file_access("serialise", std::path::Path::new(&project.name));
    let config = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .struct_names(false)
        .separate_tuple_members(false);
    let body = ron::ser::to_string_pretty(&to_file(project), config).map_err(|e| {
        IoError::parse(
            "<project>",
            1,
            1,
            format!("cannot serialise the project: {e}"),
        )
    })?;
    let mut out = String::with_capacity(body.len() + 400);
    out.push_str("// Boresight project. Lengths in metres, angles in degrees, time in seconds.\n");
    out.push_str("// Pose: R = Rz(yaw) * Ry(-pitch) * Rx(roll), pitch < 0 points down (see CONVENTIONS.md).\n");
    out.push_str("// aoa_deg lists one (azimuth, elevation) pair per raw sample; `fixed` lists parameters held while solving.\n");
    out.push_str(&body);
    out.push('\n');
    Ok(out)
}

/// Writes a project file atomically.
pub fn save_project(path: &Path, project: &Project) -> Result<(), IoError> {
    save_project_with(path, project, &Progress::new())
}

/// [`save_project`], reporting bytes written to `progress`; a cancelled save leaves the file
/// as it was.
pub fn save_project_with(
    path: &Path,
    project: &Project,
    progress: &Progress,
) -> Result<(), IoError> {
    if progress.is_cancelled() {
        return Err(IoError::Cancelled {
            file: path.to_path_buf(),
        });
    }
    project.validate().map_err(|e| {
        IoError::parse(
            path,
            1,
            1,
            format!("refusing to save an invalid project: {e}"),
        )
    })?;
    write_atomic(path, project_to_string(project)?.as_bytes())
}
