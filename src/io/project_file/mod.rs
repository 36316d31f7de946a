//! The project file: RON, human-readable and editable, units in field names.
//!
//! ```text
//! (
//!     format_version: 2,
//!     name: "thesis external experiment",
//!     settings: (method: flexible, aggregator: huber, ...),
//!     sensors: [
//!         (id: "S1", label: None, rough: (position_m: (0.5, 0.4, 2.3), yaw_deg: 25.0, pitch_deg: -15.0, roll_deg: 0.0),
//!          fixed: "", cable_offset_m: None, fov_azimuth_deg: 65.0, fov_elevation_deg: 50.0, solved: None),
//!     ],
//!     points: [(id: "P01", position_m: (1.0, 1.0, 0.91), sigma_m: Some(0.005), role: calibration)],
//!     samples: [(sensor: "S1", point: "P01", count: 30, azimuth_rad: "<base64>", elevation_rad: "<base64>", crc32: 1234)],
//! )
//! ```
//!
//! Everything a person reads or edits (sensors, points, settings, solutions) is plain RON. The
//! raw samples, which on a large site are millions of numbers, are packed binary columns
//! (see [`packed`]): 8 bytes a value plus a third for base64, read and written at memory speed,
//! bit-exact, with a length and a checksum per series.
//!
//! Version 1 (samples as decimal degree tuples, `aoa_deg: [(az, el), …]`) is still read; a
//! project is always written as the current version, so saving upgrades an old file.
//! `//` comments are allowed anywhere. A file of a newer `format_version` is refused with a
//! message saying which version it is; unknown fields are errors (they are usually typos).

mod packed;

use std::io::Read;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::aggregate::{AggregateSettings, Aggregator};
use crate::geometry::{Fov, Pose};
use crate::model::{
    Adjustment, CorrectionMap, FixedParams, InSitu, MeshNode, ModelError, Project, Role,
    RoughKnown, SampleColumns, SampleSeries, Sensor, SolvedPose, SurveyPoint, TdoaSeries,
};
use crate::solve::{Method, Residuals, SolverSettings, Status};

use super::series_stream::SeriesReceiver;
use super::{IoError, Progress, stage_with};
use packed::{PackedList, PackedSeries, PackedTdoa};

/// The format version this build writes (and the newest it reads).
pub const FORMAT_VERSION: u32 = 2;

/// The oldest format version this build still reads.
pub const OLDEST_FORMAT_VERSION: u32 = 1;

/// Reads only `format_version` (0 when missing), ignoring everything else.
#[derive(Deserialize)]
struct VersionProbe {
    #[serde(default)]
    format_version: u32,
}

/// A project file of either version; `S` is how its samples are written.
#[derive(Serialize, Deserialize)]
#[serde(
    deny_unknown_fields,
    bound(
        deserialize = "S: Deserialize<'de> + Default",
        serialize = "S: Serialize"
    )
)]
struct ProjectFile<'a, S> {
    format_version: u32,
    name: String,
    #[serde(default)]
    settings: SettingsFile,
    sensors: Vec<SensorFile>,
    points: Vec<PointFile>,
    /// Named angle-correction maps (absent when there are none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    correction_maps: Vec<MapFile>,
    #[serde(default = "Default::default")]
    samples: S,
    /// TDOA series, packed like the samples (absent when there are none).
    #[serde(default, borrow, skip_serializing_if = "Vec::is_empty")]
    tdoa: Vec<PackedTdoa<'a>>,
}

/// A correction map: an antenna's wall-mesh nodes, in degrees.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    name: String,
    #[serde(default)]
    source: Option<String>,
    nodes: Vec<NodeFile>,
}

/// One mesh node: `(azimuth, elevation)` measured and true, in degrees.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeFile {
    measured_deg: (f64, f64),
    true_deg: (f64, f64),
    #[serde(default = "one")]
    samples: usize,
    #[serde(default)]
    spread_deg: (f64, f64),
}

fn one() -> usize {
    1
}

impl From<&CorrectionMap> for MapFile {
    fn from(m: &CorrectionMap) -> Self {
        Self {
            name: m.name.clone(),
            source: m.source.clone(),
            nodes: m
                .nodes
                .iter()
                .map(|n| NodeFile {
                    measured_deg: (deg(n.measured_rad[0]), deg(n.measured_rad[1])),
                    true_deg: (deg(n.true_rad[0]), deg(n.true_rad[1])),
                    samples: n.samples,
                    spread_deg: (deg(n.spread_rad[0]), deg(n.spread_rad[1])),
                })
                .collect(),
        }
    }
}

impl From<MapFile> for CorrectionMap {
    fn from(m: MapFile) -> Self {
        Self {
            name: m.name,
            source: m.source,
            nodes: m
                .nodes
                .iter()
                .map(|n| MeshNode {
                    measured_rad: [n.measured_deg.0.to_radians(), n.measured_deg.1.to_radians()],
                    true_rad: [n.true_deg.0.to_radians(), n.true_deg.1.to_radians()],
                    samples: n.samples,
                    spread_rad: [n.spread_deg.0.to_radians(), n.spread_deg.1.to_radians()],
                })
                .collect(),
        }
    }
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
    /// Apply the sensors' correction maps (written only when off).
    #[serde(skip_serializing_if = "is_true")]
    apply_corrections: bool,
    /// In-situ correction (written only when on).
    #[serde(skip_serializing_if = "is_off")]
    in_situ: InSitu,
    /// The calibration (written only when not `auto`).
    #[serde(skip_serializing_if = "is_auto")]
    adjustment: Adjustment,
}

fn is_auto(v: &Adjustment) -> bool {
    *v == Adjustment::Auto
}

fn yes() -> bool {
    true
}

fn is_true(v: &bool) -> bool {
    *v
}

fn is_off(v: &InSitu) -> bool {
    *v == InSitu::Off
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
            apply_corrections: s.apply_corrections,
            in_situ: s.in_situ,
            adjustment: s.adjustment,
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
            apply_corrections: s.apply_corrections,
            in_situ: s.in_situ,
            adjustment: s.adjustment,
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
    /// The estimated cable offset (m), when the site adjustment estimated one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cable_offset_m: Option<f64>,
    /// Its 1-σ (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma_cable_offset_m: Option<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    id: String,
    #[serde(default)]
    label: Option<String>,
    rough: PoseFile,
    /// Parts of the rough pose not given (`position`, `orientation`); absent when all were.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    unknown: String,
    #[serde(default)]
    fixed: String,
    #[serde(default)]
    cable_offset_m: Option<f64>,
    #[serde(default = "default_fov_az")]
    fov_azimuth_deg: f64,
    #[serde(default = "default_fov_el")]
    fov_elevation_deg: f64,
    /// The name of the correction map of the sensor's antenna (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    correction: Option<String>,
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
    /// For a point that is not surveyed, its start value or latest estimate.
    position_m: (f64, f64, f64),
    /// `false` for a tag position that was not surveyed (absent = surveyed).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    surveyed: bool,
    #[serde(default)]
    sigma_m: Option<f64>,
    #[serde(default)]
    role: Role,
}

/// A series in a version-1 file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SeriesFileV1 {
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

/// The project as the file has it, with the sample list left empty (written apart:
/// [`write_file`]).
fn to_file(project: &Project) -> ProjectFile<'static, Vec<PackedSeries<'static>>> {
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
                unknown: s.rough_known.unknown_words(),
                fixed: s.fixed.to_string(),
                cable_offset_m: s.cable_offset_m,
                fov_azimuth_deg: deg(s.fov.azimuth_rad),
                fov_elevation_deg: deg(s.fov.elevation_rad),
                correction: s.correction.clone(),
                solved: s.solved.as_ref().map(|v| {
                    let g = v.sigma;
                    SolvedFile {
                        pose: PoseFile::from(&v.pose),
                        status: v.status,
                        method: v.method,
                        sigma_m_deg: (g[0], g[1], g[2], deg(g[3]), deg(g[4]), deg(g[5])),
                        rms_deg: deg(v.rms_rad),
                        iterations: v.iterations,
                        cable_offset_m: v.cable_offset_m,
                        sigma_cable_offset_m: v.sigma_cable_offset_m,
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
                surveyed: p.surveyed,
                sigma_m: p.sigma_m,
                role: p.role,
            })
            .collect(),
        correction_maps: project.correction_maps.iter().map(MapFile::from).collect(),
        samples: Vec::new(),
        tdoa: {
            let mut scratch = Vec::new();
            project
                .tdoa
                .iter()
                .map(|t| packed::pack_tdoa(t, &mut scratch))
                .collect()
        },
    }
}

/// The project of a parsed file whose samples are already decoded (`samples`); checked.
fn from_file<S>(
    file: ProjectFile<'_, S>,
    samples: Vec<SampleSeries>,
    tdoa: Vec<TdoaSeries>,
) -> Result<Project, ModelError> {
    let mut sensors = Vec::with_capacity(file.sensors.len());
    for s in file.sensors {
        let fixed = FixedParams::parse(&s.fixed).map_err(|message| ModelError::BadFixed {
            sensor: s.id.clone(),
            message,
        })?;
        let rough_known = RoughKnown::from_unknown_words(&s.unknown).map_err(|message| {
            ModelError::BadUnknown {
                sensor: s.id.clone(),
                message,
            }
        })?;
        sensors.push(Sensor {
            label: s.label,
            rough_pose: Pose::from(&s.rough),
            rough_known,
            fixed,
            cable_offset_m: s.cable_offset_m,
            fov: Fov {
                azimuth_rad: s.fov_azimuth_deg.to_radians(),
                elevation_rad: s.fov_elevation_deg.to_radians(),
            },
            correction: s.correction,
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
                    cable_offset_m: v.cable_offset_m,
                    sigma_cable_offset_m: v.sigma_cable_offset_m,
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
            surveyed: p.surveyed,
            sigma_m: p.sigma_m,
            role: p.role,
        })
        .collect();
    let project = Project {
        name: file.name,
        sensors,
        points,
        samples,
        tdoa,
        settings: SolverSettings::from(&file.settings),
        correction_maps: file
            .correction_maps
            .into_iter()
            .map(CorrectionMap::from)
            .collect(),
    };
    project.validate()?;
    crate::correction::Corrections::check_maps(&project).map_err(|bad| ModelError::BadMap {
        map: bad.map,
        message: bad.error.to_string(),
    })?;
    Ok(project)
}

/// The samples of a version-1 file (decimal degrees).
fn samples_v1(samples: Vec<SeriesFileV1>) -> Vec<SampleSeries> {
    samples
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
        .collect()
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
        ModelError::BadUnknown { sensor, .. } => find_nth(&id_field(sensor), 0)
            .and_then(|at| text[at..].find("unknown:").map(|f| at + f)),
        ModelError::BadSetting(_) => text.find("settings:"),
        ModelError::NonFinite { what } | ModelError::OutOfRange { what, .. } => {
            subject(what).and_then(|(_, id)| find_nth(&id_field(id), 0))
        }
        ModelError::EmptyId(_) => text.find("id: \"\""),
        ModelError::BadMap { map: name, .. } => find_nth(&format!("name: \"{name}\""), 0),
        ModelError::DuplicateMap(name) => find_nth(&format!("name: \"{name}\""), 1),
        ModelError::UnknownMap { sensor, .. } => find_nth(&id_field(sensor), 0)
            .and_then(|at| text[at..].find("correction:").map(|f| at + f)),
        ModelError::BadTdoa {
            sensor, reference, ..
        } => {
            let (s, r) = (
                format!("sensor: \"{sensor}\""),
                format!("reference: \"{reference}\""),
            );
            text.find("tdoa: [").and_then(|t| {
                text[t..]
                    .match_indices(&s)
                    .map(|(i, _)| t + i)
                    .find(|&i| text[i..].get(..120).is_some_and(|w| w.contains(&r)))
            })
        }
    };
    offset.map_or((1, 1), |o| line_col(text, o))
}

/// The `format_version` of a file written the usual way (a header comment, `(`, then
/// `format_version: N` as the first field), read without parsing the rest; `None` when the
/// file starts otherwise (then the full parse finds it, or says why not).
fn quick_version(text: &str) -> Option<u32> {
    let mut rest = text.strip_prefix('\u{feff}').unwrap_or(text);
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, after)| after);
        } else {
            break;
        }
    }
    let rest = rest.strip_prefix('(')?.trim_start();
    let rest = rest.strip_prefix("format_version")?.trim_start();
    let rest = rest.strip_prefix(':')?.trim_start();
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    let after = rest[digits..].trim_start();
    if !(after.starts_with(',') || after.starts_with(')')) {
        return None;
    }
    rest[..digits].parse().ok()
}

/// Parses project text; `file` is used in messages.
pub fn parse_project(file: &Path, text: &str) -> Result<Project, IoError> {
    parse_project_with(file, text, &Progress::new())
}

fn parse_project_with(file: &Path, text: &str, progress: &Progress) -> Result<Project, IoError> {
    let spanned = |e: ron::error::SpannedError| {
        IoError::parse(
            file,
            e.span.start.line.max(1),
            e.span.start.col.max(1),
            e.code.to_string(),
        )
    };
    let version = match quick_version(text) {
        Some(v) => v,
        None => {
            ron::from_str::<VersionProbe>(text)
                .map_err(spanned)?
                .format_version
        }
    };
    match version {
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
        v if v < OLDEST_FORMAT_VERSION => {
            return Err(IoError::Version {
                file: file.to_path_buf(),
                found: v,
                supported: FORMAT_VERSION,
                hint: ": this version is no longer read",
            });
        }
        _ => {}
    }
    let semantic = |e: ModelError| {
        let (line, column) = locate(text, &e);
        IoError::parse(file, line, column, e.to_string())
    };
    let cancelled = || IoError::Cancelled {
        file: file.to_path_buf(),
    };
    if version == 1 {
        let mut parsed: ProjectFile<'_, Vec<SeriesFileV1>> =
            ron::from_str(text).map_err(spanned)?;
        if progress.is_cancelled() {
            return Err(cancelled());
        }
        let samples = samples_v1(std::mem::take(&mut parsed.samples));
        let tdoa = tdoa_series(file, text, &parsed.tdoa)?;
        return from_file(parsed, samples, tdoa).map_err(semantic);
    }
    let mut parsed: ProjectFile<'_, Vec<PackedSeries<'_>>> =
        ron::from_str(text).map_err(spanned)?;
    let packed = std::mem::take(&mut parsed.samples);
    let mut samples = Vec::with_capacity(packed.len());
    let mut scratch = Vec::new();
    for p in &packed {
        if progress.is_cancelled() {
            return Err(cancelled());
        }
        let series = packed::unpack(p, &mut scratch).map_err(|e| {
            // A checksum error is placed at the series' `crc32:` (found after its columns).
            let crc_address = (e.field == "crc32")
                .then(|| {
                    let start = (p.elevation_rad.as_ptr() as usize)
                        .checked_sub(text.as_ptr() as usize)
                        .filter(|&o| o <= text.len())?;
                    text.get(start..)?
                        .find("crc32:")
                        .map(|at| text.as_ptr() as usize + start + at)
                })
                .flatten();
            let place = e
                .address
                .or(crc_address)
                .and_then(|addr| addr.checked_sub(text.as_ptr() as usize))
                .filter(|&offset| offset <= text.len() && text.is_char_boundary(offset))
                .map(|offset| line_col(text, offset))
                .unwrap_or_else(|| {
                    locate(
                        text,
                        &ModelError::BadSeries {
                            sensor: p.sensor.clone(),
                            point: p.point.clone(),
                            detail: String::new(),
                        },
                    )
                });
            IoError::parse(
                file,
                place.0,
                place.1,
                format!(
                    "samples of sensor '{}' at point '{}': {}: {}",
                    p.sensor, p.point, e.field, e.detail
                ),
            )
        })?;
        progress.advance((p.azimuth_rad.len() + p.elevation_rad.len() + p.time_s.len()) as u64);
        samples.push(series);
    }
    let tdoa = tdoa_series(file, text, &parsed.tdoa)?;
    from_file(parsed, samples, tdoa).map_err(semantic)
}

/// Decodes the TDOA block; a damaged series is named with its place in the file.
fn tdoa_series(
    file: &Path,
    text: &str,
    packed: &[PackedTdoa<'_>],
) -> Result<Vec<TdoaSeries>, IoError> {
    let mut scratch = Vec::new();
    packed
        .iter()
        .map(|p| {
            packed::unpack_tdoa(p, &mut scratch).map_err(|e| {
                let place = e
                    .address
                    .and_then(|addr| addr.checked_sub(text.as_ptr() as usize))
                    .filter(|&o| o <= text.len() && text.is_char_boundary(o))
                    .map(|o| line_col(text, o))
                    .unwrap_or_else(|| {
                        locate(
                            text,
                            &ModelError::BadTdoa {
                                sensor: p.sensor.clone(),
                                reference: p.reference.clone(),
                                point: p.point.clone(),
                                detail: String::new(),
                            },
                        )
                    });
                IoError::parse(
                    file,
                    place.0,
                    place.1,
                    format!(
                        "TDOA of sensor '{}' against '{}' at point '{}': {}: {}",
                        p.sensor, p.reference, p.point, e.field, e.detail
                    ),
                )
            })
        })
        .collect()
}

/// Reads a project file.
pub fn load_project(path: &Path) -> Result<Project, IoError> {
    load_project_with(path, &Progress::new())
}

/// [`load_project`], reporting progress (bytes read, then bytes of samples decoded: the total
/// is twice the file's size) and stopping with [`IoError::Cancelled`] when it is cancelled.
pub fn load_project_with(path: &Path, progress: &Progress) -> Result<Project, IoError> {
    let cancelled = || IoError::Cancelled {
        file: path.to_path_buf(),
    };
    if progress.is_cancelled() {
        return Err(cancelled());
    }
    super::note_file_access("read", path);
    let io = |e| IoError::io(path, e);
    let mut f = std::fs::File::open(path).map_err(io)?;
    let size = f.metadata().map(|m| m.len()).unwrap_or(0);
    progress.set_total(2 * size);
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0).saturating_add(1));
    const CHUNK: u64 = 8 << 20;
    loop {
        if progress.is_cancelled() {
            return Err(cancelled());
        }
        let n = (&mut f).take(CHUNK).read_to_end(&mut bytes).map_err(io)?;
        if n == 0 {
            break;
        }
        progress.advance(n as u64);
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let text = String::from_utf8_lossy(valid);
        let (line, column) = line_col(&text, text.len());
        IoError::parse(path, line, column, "the file is not UTF-8 text")
    })?;
    let project = parse_project_with(path, &text, progress)?;
    progress.set_done(2 * size);
    Ok(project)
}

/// The header comment of a project file.
const HEADER: &str = "\
// Boresight project. Lengths in metres, angles in degrees, time in seconds.
// Pose: R = Rz(yaw) * Ry(-pitch) * Rx(roll), pitch < 0 points down (see CONVENTIONS.md).
// `fixed` lists parameters held while solving. Samples: per (sensor, point) series, `count`
// values per column, each column little-endian f64 in base64 (azimuth and elevation in radians,
// time in seconds) and a CRC-32 of the column bytes (docs/file-formats.md).
";

/// Writes the project as RON text into `out`, streaming: samples are packed one series at a
/// time, so the file's text is never held in memory (see [`project_to_string`] for a string).
pub fn write_project(out: &mut dyn std::io::Write, project: &Project) -> std::io::Result<()> {
    write_file(
        out,
        &project.name,
        to_file(project),
        &PackedList::Slice(&project.samples),
    )
}

/// [`write_project`] of `header` with the sample series `from_reader` hands over in place of
/// its own (it has none), each written as it arrives: the text is `write_project`'s for the
/// project that has those series. Fails (and the caller discards the output) when the reader
/// abandons the stream.
pub(crate) fn write_project_streamed(
    out: &mut dyn std::io::Write,
    header: &Project,
    from_reader: &SeriesReceiver,
) -> std::io::Result<()> {
    write_file(
        out,
        &header.name,
        to_file(header),
        &PackedList::Stream(from_reader),
    )
}

/// The part of the file after the sample list, when there are TDOA series.
#[derive(Serialize)]
struct TdoaTail<'a> {
    tdoa: Vec<PackedTdoa<'a>>,
}

/// How the file's RON is laid out.
fn ron_config() -> ron::ser::PrettyConfig {
    ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .struct_names(false)
        .separate_tuple_members(false)
        // Strings are written as they are: the base64 columns are most of a large file, and
        // escaping them character by character is what made saving slow. A name holding a
        // quote or backslash becomes a raw string (`r#"…"#`), which RON reads back the same.
        .escape_strings(false)
}

/// Writes the header comment, then `file` as RON with `samples` as its sample list.
///
/// The text is RON's for the whole file (tested against it), but the sample list, most of a
/// large file, is written by [`PackedList::write`] rather than through the serializer, which
/// would scan and copy every column string again: RON writes everything before it (`file`
/// with an empty list and no TDOA, which ends `samples: [],` then `)`), then the list, then
/// the TDOA series (RON's text of a struct holding just them, which is the same at that
/// depth) and the closing parenthesis.
fn write_file(
    out: &mut dyn std::io::Write,
    name: &str,
    mut file: ProjectFile<'_, Vec<PackedSeries<'_>>>,
    samples: &PackedList<'_>,
) -> std::io::Result<()> {
    super::note_file_access("serialise", std::path::Path::new(name));
    out.write_all(HEADER.as_bytes())?;
    let tdoa = std::mem::take(&mut file.tdoa);
    // `to_file` leaves the sample list empty, as the head needs it.
    debug_assert!(file.samples.is_empty());
    let head = ron_text(&file)?;
    let unexpected = || std::io::Error::other("the project's RON text is not laid out as expected");
    let head = head
        .strip_suffix(b"[],\n)")
        .filter(|h| h.ends_with(b"\n    samples: "))
        .ok_or_else(unexpected)?;
    out.write_all(head)?;
    samples.write(out)?;
    out.write_all(b",\n")?;
    if tdoa.is_empty() {
        out.write_all(b")")?;
    } else {
        let tail = ron_text(&TdoaTail { tdoa })?;
        out.write_all(tail.strip_prefix(b"(\n").ok_or_else(unexpected)?)?;
    }
    out.write_all(b"\n")
}

/// `value` as RON text with the project file's layout.
fn ron_text<T: Serialize>(value: &T) -> std::io::Result<Vec<u8>> {
    let mut text = Vec::new();
    ron::Options::default()
        .to_io_writer_pretty(&mut text, value, ron_config())
        .map_err(std::io::Error::other)?;
    Ok(text)
}

/// The project as RON text, with a header comment.
pub fn project_to_string(project: &Project) -> Result<String, IoError> {
    let mut out = Vec::with_capacity(4096 + project.sample_count() * 24);
    write_project(&mut out, project).map_err(|e| {
        IoError::parse(
            "<project>",
            1,
            1,
            format!("cannot serialise the project: {e}"),
        )
    })?;
    String::from_utf8(out).map_err(|e| {
        IoError::parse(
            "<project>",
            1,
            1,
            format!("cannot serialise the project: {e}"),
        )
    })
}

/// What [`save_project`] refuses before writing anything: a project that does not validate
/// (the error is placed at `path`).
pub fn check_savable(path: &Path, project: &Project) -> Result<(), IoError> {
    project.validate().map_err(|e| {
        IoError::parse(
            path,
            1,
            1,
            format!("refusing to save an invalid project: {e}"),
        )
    })
}

/// Writes a project file atomically.
pub fn save_project(path: &Path, project: &Project) -> Result<(), IoError> {
    save_project_with(path, project, &Progress::new())
}

/// [`save_project`], streaming into the temporary file and reporting bytes written to
/// `progress`; a cancelled or failed save leaves the file as it was.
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
    check_savable(path, project)?;
    // About 4/3 · 8 bytes per value, two or three columns per sample.
    progress.set_total((project.sample_count() as u64) * 22 + 4096);
    let staged = stage_with(path, |w: &mut dyn std::io::Write| {
        let mut counted = ProgressWriter {
            inner: w,
            progress,
            since: 0,
        };
        write_project(&mut counted, project)?;
        counted.flush_progress();
        Ok(())
    })
    .map_err(|e| {
        if progress.is_cancelled() {
            IoError::Cancelled {
                file: path.to_path_buf(),
            }
        } else {
            e
        }
    })?;
    if progress.is_cancelled() {
        return Err(IoError::Cancelled {
            file: path.to_path_buf(),
        });
    }
    staged.commit()
}

/// Counts bytes into a [`Progress`] (every MiB) and stops the write when it is cancelled.
struct ProgressWriter<'a> {
    inner: &'a mut dyn std::io::Write,
    progress: &'a Progress,
    since: u64,
}

impl ProgressWriter<'_> {
    fn flush_progress(&mut self) {
        self.progress.advance(self.since);
        self.since = 0;
    }
}

impl std::io::Write for ProgressWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.since += n as u64;
        if self.since >= 1 << 20 {
            self.flush_progress();
            if self.progress.is_cancelled() {
                return Err(std::io::Error::other("cancelled"));
            }
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TdoaSeries;

    /// The file's text as RON's serializer writes it alone, every series packed first (the
    /// text the file had before the sample list was written apart).
    fn ron_reference(project: &Project) -> Vec<u8> {
        let mut file = to_file(project);
        let mut scratch = Vec::new();
        file.samples = project
            .samples
            .iter()
            .map(|s| packed::pack(s, &mut scratch))
            .collect();
        let mut out = HEADER.as_bytes().to_vec();
        out.extend(ron_text(&file).unwrap());
        out.push(b'\n');
        out
    }

    fn written(project: &Project) -> Vec<u8> {
        let mut out = Vec::new();
        write_project(&mut out, project).unwrap();
        out
    }

    #[test]
    fn the_file_is_rons_text_for_the_whole_project() {
        let mut projects = vec![crate::sim::example_project().unwrap(), Project::default()];
        // Many long series: rendered on helper threads.
        let mut big = crate::sim::large_site(20, 6, 600, 3);
        assert!(big.samples.len() >= packed::PACK_IN_PARALLEL_FROM);
        // Times in some series, none in others.
        for (k, s) in big
            .samples
            .iter_mut()
            .enumerate()
            .filter(|(k, _)| k % 3 == 0)
        {
            let n = s.len();
            s.columns_mut().time_s = (0..n).map(|j| (k * 1000 + j) as f64 * 0.01).collect();
        }
        projects.push(big.clone());
        // Ids RON must write as raw strings, with `#` runs, a newline and non-ASCII text.
        let mut odd = crate::sim::large_site(3, 2, 5, 4);
        let names = [
            "S\"1",
            "back\\slash",
            "r#\"x\"#",
            "line\nbreak",
            "Ünïcode ##",
        ];
        for (k, s) in odd.samples.iter_mut().enumerate() {
            s.sensor = names[k % names.len()].to_string();
            s.point = names[(k + 2) % names.len()].to_string();
        }
        odd.sensors[0].id = names[0].to_string();
        odd.name = names[2].to_string();
        // TDOA after the samples.
        odd.tdoa.push(TdoaSeries::with_columns(
            "S000",
            "S001",
            "S000-P00",
            crate::model::TdoaColumns {
                tdoa_m: vec![0.25, -0.5],
                time_s: vec![1.0, 2.0],
            },
        ));
        projects.push(odd.clone());
        // TDOA and no samples.
        odd.samples.clear();
        projects.push(odd);
        for project in &projects {
            let ours = written(project);
            let reference = ron_reference(project);
            assert!(
                ours == reference,
                "project '{}': {}\nvs\n{}",
                project.name,
                String::from_utf8_lossy(&ours[..ours.len().min(3000)]),
                String::from_utf8_lossy(&reference[..reference.len().min(3000)])
            );
            // And its samples read back bit for bit (poses are written in degrees, so they
            // need not).
            let back = parse_project(Path::new("t.ron"), std::str::from_utf8(&ours).unwrap());
            if project.validate().is_ok() {
                let back = back.unwrap();
                assert_eq!(back.samples, project.samples);
                assert_eq!(back.tdoa, project.tdoa);
            }
        }
    }
}
