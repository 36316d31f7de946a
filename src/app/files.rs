//! File actions that take paths: import preview and export. No egui here, so the tests call
//! them directly; the menus only ask a dialog for the path.

use std::path::{Path, PathBuf};

use crate::io::{
    IoError, MergeMode, Progress, merge_points, read_aoa_any, read_mesh, read_sensors, read_visits,
    solved_csv, solved_json,
};
use crate::model::{Project, Role};
use crate::session::Document;
use crate::solve::{SensorCalibration, SiteCalibration, SiteData};

/// What a CSV file holds (CONVENTIONS "CSV interchange").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImportKind {
    /// `points.csv`.
    Points,
    /// `sensors.csv`.
    Sensors,
    /// `aoa.csv` (with `visits.csv` when it has no point column).
    Samples,
    /// `mesh.csv`: an internal-calibration wall mesh, becoming a correction map (named after
    /// the file) used by every sensor, or one map per sensor with a `sensor` column.
    Mesh,
    /// `tdoa.csv`: time-difference samples (with `visits.csv` when it has no point column),
    /// read by [`crate::io::import_tdoa`] as the command line reads them.
    Tdoa,
}

impl ImportKind {
    /// For menus and titles.
    pub fn title(self) -> &'static str {
        match self {
            Self::Points => "surveyed points (points.csv)",
            Self::Sensors => "sensors (sensors.csv)",
            Self::Samples => "AOA samples (aoa.csv, vendor log)",
            Self::Mesh => "correction mesh (mesh.csv)",
            Self::Tdoa => "TDOA (tdoa.csv)",
        }
    }

    /// Every kind, in menu order.
    pub const ALL: [Self; 5] = [
        Self::Points,
        Self::Sensors,
        Self::Samples,
        Self::Tdoa,
        Self::Mesh,
    ];

    /// True for the kinds that may name a `visits.csv` (samples without a point column).
    pub fn takes_visits(self) -> bool {
        matches!(self, Self::Samples | Self::Tdoa)
    }

    /// Guesses the kind from the header line of a CSV file (only its first lines are read).
    pub fn guess(path: &Path) -> Option<Self> {
        // A vendor log (u-blox +UUDF, Silicon Labs angle messages) holds samples; the AOA
        // reader recognises it the same way.
        let head = first_lines(path, 64).join("\n");
        if crate::io::sniff_vendor_format(head.as_bytes()).is_some() {
            return Some(Self::Samples);
        }
        let header = first_lines(path, usize::MAX)
            .into_iter()
            .find(|l| !l.trim().is_empty() && !l.starts_with('#'))?;
        let cols: Vec<String> = header
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect();
        let has = |c: &str| cols.iter().any(|x| x == c);
        if has("azimuth_true") || has("azimuth_true_rad") {
            Some(Self::Mesh)
        } else if has("tdoa") || has("tdoa_m") || has("reference") {
            Some(Self::Tdoa)
        } else if has("azimuth") || has("azimuth_rad") {
            Some(Self::Samples)
        } else if has("yaw") || has("sensor") {
            Some(Self::Sensors)
        } else if has("point") && has("x") {
            Some(Self::Points)
        } else {
            None
        }
    }
}

/// Merge into what is there, or replace it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImportMode {
    /// Points/sensors: update those with the same id and add the rest; samples: add.
    #[default]
    Merge,
    /// Points/sensors/samples: the file's replace the project's (samples that then refer to
    /// nothing are dropped, and the preview says how many).
    Replace,
}

/// What to read from a vendor log (u-blox `+UUDF`, Silicon Labs) imported as samples: the
/// command line's `--tag` and `--at-point`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct VendorChoice {
    /// The tag (`None`: the log must hold one).
    pub tag: Option<String>,
    /// Every sample is at this point (`None`: visits assign them by time).
    pub at_point: Option<String>,
}

impl VendorChoice {
    fn options(&self) -> crate::io::VendorOptions<'_> {
        crate::io::VendorOptions {
            tag: self.tag.as_deref(),
            point: self.at_point.as_deref(),
        }
    }
}

/// What importing a file would do, shown before anything changes.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportPreview {
    /// What the file holds.
    pub kind: ImportKind,
    /// The file.
    pub path: PathBuf,
    /// `visits.csv` for samples without a point column.
    pub visits: Option<PathBuf>,
    /// Merge or replace.
    pub mode: ImportMode,
    /// Points only: give every point of the file this role (e.g. a walk recorded as a test)
    /// instead of the file's.
    pub role: Option<Role>,
    /// Samples only: the tag and point of a vendor log.
    pub vendor: VendorChoice,
    /// The vendor log format the file is, if it is one (samples only).
    pub vendor_format: Option<crate::io::VendorFormat>,
    /// The first lines of the file, as text.
    pub head: Vec<String>,
    /// The project after the import, or the error (file:line:column) that stops it.
    pub outcome: Result<Project, String>,
    /// What will change, one line each.
    pub summary: Vec<String>,
    /// Warnings (unknown columns …) with their line numbers.
    pub warnings: Vec<String>,
}

/// The first lines of a text file, up to `max` and up to the first line that is neither blank
/// nor a comment when `max` is `usize::MAX`; reads only as far as needed (a samples file may be
/// hundreds of megabytes).
fn first_lines(path: &Path, max: usize) -> Vec<String> {
    use std::io::BufRead;
    crate::io::note_file_access("read", path);
    let Ok(file) = std::fs::File::open(path) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for line in std::io::BufReader::new(file).lines().take(max.min(10_000)) {
        let Ok(line) = line else { break };
        let header = max == usize::MAX && !line.trim().is_empty() && !line.starts_with('#');
        out.push(line);
        if header {
            break;
        }
    }
    out
}

impl ImportPreview {
    /// Reads `path` as `kind` against `project` and works out the result; nothing changes.
    pub fn new(
        project: &Project,
        kind: ImportKind,
        path: PathBuf,
        visits: Option<PathBuf>,
        mode: ImportMode,
        role: Option<Role>,
    ) -> Self {
        Self::new_with(
            project,
            (kind, path, visits),
            (mode, role, VendorChoice::default()),
            &Progress::new(),
        )
    }

    /// [`ImportPreview::new`] with a vendor log's tag and point, reporting to `progress`; once
    /// it is cancelled the outcome is the error "cancelled" and nothing else is read.
    pub fn new_with(
        project: &Project,
        (kind, path, visits): (ImportKind, PathBuf, Option<PathBuf>),
        (mode, role, vendor): (ImportMode, Option<Role>, VendorChoice),
        progress: &Progress,
    ) -> Self {
        let mut summary = Vec::new();
        let mut warnings = Vec::new();
        let outcome = build(
            project,
            kind,
            (&path, visits.as_deref()),
            (mode, role, &vendor),
            (&mut summary, &mut warnings),
            progress,
        )
        .map_err(|e| e.to_string())
        .and_then(|p| {
            p.validate()
                .map(|()| p)
                .map_err(|e| format!("{}: {e}", path.display()))
        });
        // The file's first lines, read once: shown (8), and whether it is a vendor log.
        let lines = if progress.is_cancelled() {
            Vec::new()
        } else {
            first_lines(&path, 64)
        };
        let vendor_format = (kind == ImportKind::Samples)
            .then(|| crate::io::sniff_vendor_format(lines.join("\n").as_bytes()))
            .flatten();
        let head = lines
            .iter()
            .take(8)
            .map(|l| l.chars().take(160).collect())
            .collect();
        Self {
            kind,
            head,
            path,
            visits,
            mode,
            role,
            vendor,
            vendor_format,
            outcome,
            summary,
            warnings,
        }
    }

    /// The same file read again with other options.
    pub fn redo(&self, project: &Project) -> Self {
        Self::new_with(
            project,
            (self.kind, self.path.clone(), self.visits.clone()),
            (self.mode, self.role, self.vendor.clone()),
            &Progress::new(),
        )
    }
}

fn build(
    project: &Project,
    kind: ImportKind,
    (path, visits): (&Path, Option<&Path>),
    (mode, role, vendor): (ImportMode, Option<Role>, &VendorChoice),
    (summary, warnings): (&mut Vec<String>, &mut Vec<String>),
    progress: &Progress,
) -> Result<Project, IoError> {
    let cancelled = || IoError::Cancelled {
        file: path.to_path_buf(),
    };
    if progress.is_cancelled() {
        return Err(cancelled());
    }
    let mut out = project.clone();
    match kind {
        ImportKind::Points => {
            // The command line's merge (io::merge_points): the same refusals and warnings.
            let merge_mode = match mode {
                ImportMode::Merge => MergeMode::Merge,
                ImportMode::Replace => MergeMode::Replace,
            };
            let before = out.points.len();
            let merged = merge_points(&out, path, role, merge_mode)?;
            warnings.extend(merged.warnings.iter().map(ToString::to_string));
            if let Some(role) = role {
                summary.push(format!(
                    "every point of the file becomes a {} point",
                    role.name()
                ));
            }
            match mode {
                ImportMode::Merge => {
                    summary.push(format!(
                        "{} points added, {} updated",
                        merged.added, merged.updated
                    ));
                    if merged.re_roled > 0 {
                        summary.push(format!(
                            "{} points already there change role (they have no samples)",
                            merged.re_roled
                        ));
                    }
                }
                ImportMode::Replace => summary.push(format!(
                    "{} points replace the {before} there",
                    merged.added + merged.updated
                )),
            }
            out = merged.project;
        }
        ImportKind::Sensors => {
            let (sensors, w) = read_sensors(path)?;
            warnings.extend(w.iter().map(ToString::to_string));
            match mode {
                ImportMode::Merge => {
                    let (mut added, mut updated) = (0, 0);
                    for s in sensors {
                        match out.sensor_index(&s.id) {
                            Some(i) => {
                                let label = out.sensors[i].label.take();
                                out.sensors[i] = s;
                                if out.sensors[i].label.is_none() {
                                    out.sensors[i].label = label;
                                }
                                updated += 1;
                            }
                            None => {
                                out.sensors.push(s);
                                added += 1;
                            }
                        }
                    }
                    summary.push(format!(
                        "{added} sensors added, {updated} updated (rough poses as in the file)"
                    ));
                }
                ImportMode::Replace => {
                    summary.push(format!(
                        "{} sensors replace the {} there",
                        sensors.len(),
                        out.sensors.len()
                    ));
                    out.sensors = sensors;
                }
            }
        }
        ImportKind::Samples => {
            let visits = match visits {
                Some(v) => {
                    let (visits, w) = read_visits(v, &out.points)?;
                    warnings.extend(w.iter().map(ToString::to_string));
                    Some(visits)
                }
                None => None,
            };
            if progress.is_cancelled() {
                return Err(cancelled());
            }
            let (series, w) = read_aoa_any(
                path,
                &out.sensors,
                &out.points,
                visits.as_deref(),
                &vendor.options(),
                progress,
            )?;
            warnings.extend(w.iter().map(ToString::to_string));
            let n: usize = series.iter().map(|s| s.len()).sum();
            match mode {
                ImportMode::Merge => {
                    summary.push(format!(
                        "{n} samples in {} (sensor, point) pairs added to the {} there",
                        series.len(),
                        out.sample_count()
                    ));
                    out.samples.extend(series);
                }
                ImportMode::Replace => {
                    summary.push(format!(
                        "{n} samples in {} (sensor, point) pairs replace the {} there",
                        series.len(),
                        out.sample_count()
                    ));
                    out.samples = series;
                }
            }
        }
        ImportKind::Tdoa => {
            // The command line's import (io::import_tdoa): the same checks and warnings.
            let imported = crate::io::import_tdoa(&out, path, visits)?;
            warnings.extend(imported.warnings.iter().map(ToString::to_string));
            let series = imported.project.tdoa;
            let n: usize = series.iter().map(|s| s.len()).sum();
            let before: usize = out.tdoa.iter().map(|s| s.len()).sum();
            match mode {
                ImportMode::Merge => {
                    summary.push(format!(
                        "{n} TDOA samples in {} (sensor, reference, point) series added to the {before} there",
                        series.len()
                    ));
                    out.tdoa.extend(series);
                }
                ImportMode::Replace => {
                    summary.push(format!(
                        "{n} TDOA samples in {} (sensor, reference, point) series replace the {before} there",
                        series.len()
                    ));
                    out.tdoa = series;
                }
            }
            let kind = crate::calibrate::resolve(&out);
            summary.push(format!(
                "calibration with it: {} (the solver panel's Calibration choice)",
                super::views::adjustment_title(kind)
            ));
        }
        ImportKind::Mesh => {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "mesh".to_owned());
            let imported = read_mesh(path, &name, &out)?;
            warnings.extend(imported.warnings.iter().map(ToString::to_string));
            mesh_summary(&out, &imported, summary);
            out = imported.applied_to(&out);
        }
    }
    if progress.is_cancelled() {
        return Err(cancelled());
    }
    // Samples whose sensor or point is gone (replace mode) are dropped, and said so.
    let before = out.samples.len();
    let sensors: std::collections::HashSet<&str> =
        out.sensors.iter().map(|s| s.id.as_str()).collect();
    let points: std::collections::HashSet<&str> =
        out.points.iter().map(|p| p.id.as_str()).collect();
    let kept: Vec<_> = out
        .samples
        .iter()
        .filter(|s| sensors.contains(s.sensor.as_str()) && points.contains(s.point.as_str()))
        .cloned()
        .collect();
    if kept.len() != before {
        summary.push(format!(
            "{} sample series dropped: their sensor or point is not in the file",
            before - kept.len()
        ));
        out.samples = kept;
    }
    Ok(out)
}

/// What importing a mesh does, one line each: its maps and nodes, the rows read, which sensors
/// get which map, and whether corrections are switched on.
fn mesh_summary(project: &Project, imported: &crate::io::MeshImport, summary: &mut Vec<String>) {
    let nodes: usize = imported.maps.iter().map(|m| m.nodes.len()).sum();
    summary.push(format!(
        "{} correction map{}, {nodes} nodes from {} rows",
        imported.maps.len(),
        if imported.maps.len() == 1 { "" } else { "s" },
        imported.rows
    ));
    for m in &imported.maps {
        let users: Vec<&str> = if imported.assignments.is_empty() {
            project.sensors.iter().map(|s| s.id.as_str()).collect()
        } else {
            imported
                .assignments
                .iter()
                .filter(|(_, map)| map == &m.name)
                .map(|(s, _)| s.as_str())
                .collect()
        };
        let replaces = if project.correction_map(&m.name).is_some() {
            " (replaces the map of that name)"
        } else {
            ""
        };
        let users = if users.is_empty() {
            "no sensor".to_owned()
        } else {
            users.join(", ")
        };
        summary.push(format!(
            "map '{}': {} nodes{replaces}, used by {users}",
            m.name,
            m.nodes.len()
        ));
    }
    if !project.settings.apply_corrections {
        summary.push(
            "corrections are switched off: tick \"Apply corrections\" in the solver panel to \
             use them"
                .to_owned(),
        );
    }
}

/// Sensor configuration formats (CONVENTIONS "Solved poses").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// `solved.csv`.
    Csv,
    /// JSON with the full reports.
    Json,
    /// The Silicon Labs positioning configuration (`ok` poses only).
    Silabs,
    /// The calibration report: one self-contained HTML file ([`crate::report`]).
    Report,
}

impl ExportFormat {
    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Csv => "csv",
            Self::Json | Self::Silabs => "json",
            Self::Report => "html",
        }
    }
}

/// The document's current calibration as a [`SiteCalibration`] (waits for background work).
pub fn calibration(doc: &mut Document) -> (SiteCalibration, SiteData) {
    doc.finish();
    let project = doc.project();
    let mut sensors = Vec::with_capacity(project.sensors.len());
    let mut data = Vec::with_capacity(project.sensors.len());
    for (i, s) in project.sensors.iter().enumerate() {
        if let (Some(report), Some(d)) = (doc.report(i), doc.live().data(i)) {
            sensors.push(SensorCalibration {
                sensor: s.id.clone(),
                report: report.clone(),
            });
            data.push(d.clone());
        }
    }
    (SiteCalibration { sensors }, SiteData { sensors: data })
}

/// The sensor configuration text of a calibration (see [`calibration`]); with a site
/// adjustment, its poses, cable offsets and estimated points (as `calibrate` writes them).
/// The report ([`ExportFormat::Report`]) is the HTML of the calibration shown, its accuracy
/// evaluated as `evaluate` does (slow on a large site: call this on a worker).
pub fn export_text_of(
    project: &Project,
    cal: &SiteCalibration,
    data: &SiteData,
    adjustment: Option<&crate::calibrate::SiteAdjustment>,
    format: ExportFormat,
    provenance: &crate::report::Provenance,
) -> String {
    match (format, adjustment) {
        (ExportFormat::Report, _) => crate::report::Report::from_parts(
            project.clone(),
            data.clone(),
            cal.clone(),
            adjustment.cloned(),
            Vec::new(),
            true,
            provenance.clone(),
        )
        .to_html(),
        (ExportFormat::Csv, Some(a)) => crate::calibrate::adjusted_csv(project, a),
        (ExportFormat::Json, Some(a)) => {
            let value = crate::calibrate::adjusted_json_value(project, a);
            serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
        }
        (ExportFormat::Csv, None) => solved_csv(project, cal),
        (ExportFormat::Json, None) => solved_json(project, cal, Some(data)),
        (ExportFormat::Silabs, _) => {
            // The poses shown, `ok` ones only (as `export --format silabs` without --all).
            let shown: Vec<(&str, crate::geometry::Pose)> = match adjustment {
                Some(a) => a
                    .sensors
                    .iter()
                    .filter(|s| s.status == crate::model::Status::Ok)
                    .map(|s| (s.id.as_str(), s.pose))
                    .collect(),
                None => cal
                    .sensors
                    .iter()
                    .filter(|c| c.report.status() == crate::model::Status::Ok)
                    .map(|c| (c.sensor.as_str(), c.report.pose))
                    .collect(),
            };
            let value = crate::io::silabs_positioning_config(None, &shown);
            serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
        }
    }
}
