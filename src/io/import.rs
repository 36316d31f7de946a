//! Reading the CSV interchange files of CONVENTIONS.md into a [`Project`].
//!
//! Units: lengths in metres, angles in degrees unless a column is named `_rad`. Column order is
//! free; names are case-insensitive; unknown columns are ignored with a warning. Every error
//! names the file, line and column of the offending field; nothing is returned on error.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::geometry::{Pose, wrap_angle_rad};
use crate::model::{FixedParams, Project, Role, RoughKnown, SampleSeries, Sensor, SurveyPoint};

use super::csv::{CsvRecord, CsvTable, read_table};
use super::series_stream::SeriesStream;
use super::{IoError, Located, Progress, VendorOptions, Warning};

fn check_duplicate(
    table: &CsvTable,
    seen: &mut HashMap<String, usize>,
    field: &super::CsvField,
    what: &str,
) -> Result<(), IoError> {
    if field.text.is_empty() {
        return Err(table.error(field, format!("empty {what} id")));
    }
    if let Some(first) = seen.insert(field.text.clone(), field.line) {
        return Err(table.error(
            field,
            format!(
                "duplicate {what} id '{}' (first on line {first})",
                field.text
            ),
        ));
    }
    Ok(())
}

/// Reads `points.csv`: `point,x,y,z[,sigma][,role]`.
pub fn read_points(path: &Path) -> Result<(Vec<SurveyPoint>, Vec<Warning>), IoError> {
    points_from_table(&read_table(path)?)
}

pub(crate) fn points_from_table(t: &CsvTable) -> Result<(Vec<SurveyPoint>, Vec<Warning>), IoError> {
    let warnings = t.unknown_columns(&["point", "x", "y", "z", "sigma", "role"]);
    let (c_id, c_x, c_y, c_z) = (
        t.required("point")?,
        t.required("x")?,
        t.required("y")?,
        t.required("z")?,
    );
    let (c_sigma, c_role) = (t.column("sigma"), t.column("role"));
    let mut seen = HashMap::new();
    let mut points = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let id = t.field(row, c_id);
        check_duplicate(t, &mut seen, &id, "point")?;
        // CONVENTIONS "Unknown values": all three cells empty = a tag position not surveyed.
        let cells = [(c_x, "x"), (c_y, "y"), (c_z, "z")];
        let empty = cells.map(|(c, _)| t.field(row, c).text.trim().is_empty());
        let surveyed = !empty.iter().all(|&e| e);
        if surveyed && let Some(k) = empty.iter().position(|&e| e) {
            return Err(t.error(
                &t.field(row, cells[k].0),
                format!(
                    "'{}' is empty but the other coordinates are given: give all of x,y,z, or leave all three empty for a point that is not surveyed",
                    cells[k].1
                ),
            ));
        }
        let xyz = if surveyed {
            [
                t.number(row, c_x, "x")?,
                t.number(row, c_y, "y")?,
                t.number(row, c_z, "z")?,
            ]
        } else {
            [0.0; 3]
        };
        let sigma_m = t.optional_number(row, c_sigma, "sigma")?;
        if let (Some(s), Some(c)) = (sigma_m, c_sigma)
            && s < 0.0
        {
            return Err(t.error(
                &t.field(row, c),
                format!("'sigma' = {s} must not be negative"),
            ));
        }
        let role = match c_role {
            Some(c) if !t.field(row, c).text.is_empty() => {
                let f = t.field(row, c);
                Role::from_name(&f.text).ok_or_else(|| {
                    t.error(
                        &f,
                        format!("role '{}' is neither 'calibration' nor 'test'", f.text),
                    )
                })?
            }
            _ => Role::Calibration,
        };
        points.push(SurveyPoint {
            id: id.text.clone(),
            point_in_world: Vector3::from(xyz),
            surveyed,
            sigma_m,
            role,
        });
    }
    Ok((points, warnings))
}

/// Columns of the solved-pose CSV that a sensors file may carry (read back silently).
const SOLVED_COLUMNS: [&str; 9] = [
    "status",
    "iterations",
    "rms_deg",
    "sigma_x",
    "sigma_y",
    "sigma_z",
    "sigma_yaw",
    "sigma_pitch",
    "sigma_roll",
];

/// Reads `sensors.csv`: `sensor,x,y,z,yaw,pitch,roll[,cable_offset][,fixed][,label]`.
/// `cable_offset` is in seconds and becomes metres of range (`cable_offset_m` gives metres).
/// Yaw may be given in [−360, 360] and is wrapped to (−180, 180]; pitch must be in [−90, 90],
/// roll in [−180, 180].
pub fn read_sensors(path: &Path) -> Result<(Vec<Sensor>, Vec<Warning>), IoError> {
    sensors_from_table(&read_table(path)?)
}

pub(crate) fn sensors_from_table(t: &CsvTable) -> Result<(Vec<Sensor>, Vec<Warning>), IoError> {
    let mut known = vec![
        "sensor",
        "x",
        "y",
        "z",
        "yaw",
        "pitch",
        "roll",
        "cable_offset",
        "cable_offset_m",
        "fixed",
        "label",
    ];
    known.extend(SOLVED_COLUMNS);
    let warnings = t.unknown_columns(&known);
    let c_id = t.required("sensor")?;
    let cols: Vec<usize> = ["x", "y", "z", "yaw", "pitch", "roll"]
        .iter()
        .map(|n| t.required(n))
        .collect::<Result<_, _>>()?;
    let (c_cable, c_cable_m, c_fixed, c_label) = (
        t.column("cable_offset"),
        t.column("cable_offset_m"),
        t.column("fixed"),
        t.column("label"),
    );
    let mut seen = HashMap::new();
    let mut sensors = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let id = t.field(row, c_id);
        check_duplicate(t, &mut seen, &id, "sensor")?;
        // CONVENTIONS "Unknown values": an empty group (all of x, y, z, or all of yaw, pitch,
        // roll) is not known; the solver initialises it. Half a group is a mistake.
        let position_known = group_known(t, row, &cols[0..3], ["x", "y", "z"])?;
        let orientation_known = group_known(t, row, &cols[3..6], ["yaw", "pitch", "roll"])?;
        let [x, y, z] = if position_known {
            [
                t.number(row, cols[0], "x")?,
                t.number(row, cols[1], "y")?,
                t.number(row, cols[2], "z")?,
            ]
        } else {
            [0.0; 3]
        };
        let [yaw, pitch, roll] = if orientation_known {
            [
                t.number_in(row, cols[3], "yaw", -360.0, 360.0)?,
                t.number_in(row, cols[4], "pitch", -90.0, 90.0)?,
                t.number_in(row, cols[5], "roll", -180.0, 180.0)?,
            ]
        } else {
            [0.0; 3]
        };
        let mut pose = Pose::from_deg([x, y, z], yaw, pitch, roll);
        pose.yaw_rad = wrap_angle_rad(pose.yaw_rad);
        let mut sensor = Sensor::new(id.text.clone(), pose);
        sensor.rough_known = RoughKnown {
            position: position_known,
            orientation: orientation_known,
        };
        // CONVENTIONS: time in seconds in files, metres of range in the core (× c, once, here).
        sensor.cable_offset_m = match t.optional_number(row, c_cable_m, "cable_offset_m")? {
            Some(m) => Some(m),
            None => t
                .optional_number(row, c_cable, "cable_offset")?
                .map(|s| s * crate::model::SPEED_OF_LIGHT_M_PER_S),
        };
        if let Some(c) = c_fixed {
            let f = t.field(row, c);
            sensor.fixed =
                FixedParams::parse(&f.text).map_err(|m| t.error(&f, format!("'fixed': {m}")))?;
            if let Some(p) = sensor.fixed.iter().find(|p| {
                if p.is_angle() {
                    !orientation_known
                } else {
                    !position_known
                }
            }) {
                return Err(t.error(
                    &f,
                    format!(
                        "'fixed' holds {} at its given value, but it is empty: give the value or do not fix it",
                        p.name()
                    ),
                ));
            }
        }
        if let Some(c) = c_label {
            let f = t.field(row, c);
            if !f.text.is_empty() {
                sensor.label = Some(f.text.clone());
            }
        }
        sensors.push(sensor);
    }
    Ok((sensors, warnings))
}

/// Whether a group of pose cells (x, y, z or yaw, pitch, roll) was given: all filled in
/// (true) or all empty (false); anything between is an error at the first empty cell.
fn group_known(
    t: &CsvTable,
    row: &CsvRecord,
    cols: &[usize],
    names: [&str; 3],
) -> Result<bool, IoError> {
    let empty: Vec<bool> = cols
        .iter()
        .map(|&c| t.field(row, c).text.is_empty())
        .collect();
    if empty.iter().all(|&e| e) {
        return Ok(false);
    }
    if let Some(i) = empty.iter().position(|&e| e) {
        let f = t.field(row, cols[i]);
        return Err(t.error(
            &f,
            format!(
                "'{}' is empty but other cells of {} are not: leave all three empty when they are not known",
                names[i],
                names.join(", ")
            ),
        ));
    }
    Ok(true)
}

/// One entry of `visits.csv`: the tag was at `point` from `start_s` to `end_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Visit {
    /// Point id.
    pub point: String,
    /// Start time (s).
    pub start_s: f64,
    /// End time (s).
    pub end_s: f64,
    /// `dwell`, `pass` or whatever the log says.
    pub kind: Option<String>,
}

/// Reads `visits.csv`: `point,start,end[,kind]`; every point must be in `points`.
pub fn read_visits(
    path: &Path,
    points: &[SurveyPoint],
) -> Result<(Vec<Visit>, Vec<Warning>), IoError> {
    visits_from_table(&read_table(path)?, points)
}

pub(crate) fn visits_from_table(
    t: &CsvTable,
    points: &[SurveyPoint],
) -> Result<(Vec<Visit>, Vec<Warning>), IoError> {
    let mut warnings = t.unknown_columns(&["point", "start", "end", "kind"]);
    let (c_id, c_start, c_end) = (
        t.required("point")?,
        t.required("start")?,
        t.required("end")?,
    );
    let c_kind = t.column("kind");
    let mut visits = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let id = t.field(row, c_id);
        if !points.iter().any(|p| p.id == id.text) {
            return Err(t.error(
                &id,
                format!("unknown point '{}' (not in the points file)", id.text),
            ));
        }
        let start_s = t.number(row, c_start, "start")?;
        let end_s = t.number(row, c_end, "end")?;
        if end_s < start_s {
            return Err(t.error(
                &t.field(row, c_end),
                format!("'end' = {end_s} is before 'start' = {start_s}"),
            ));
        }
        let kind = c_kind
            .map(|c| t.field(row, c).text.clone())
            .filter(|k| !k.is_empty());
        visits.push(Visit {
            point: id.text.clone(),
            start_s,
            end_s,
            kind,
        });
    }
    let mut sorted: Vec<(usize, &Visit)> = visits.iter().enumerate().collect();
    sorted.sort_by(|a, b| a.1.start_s.total_cmp(&b.1.start_s));
    // Each visit against the one reaching furthest so far (which may not be its neighbour).
    let mut reach: Option<&Visit> = None;
    for &(row_index, b) in &sorted {
        if let Some(a) = reach
            && b.start_s <= a.end_s
            && a.point != b.point
        {
            let row = &t.rows[row_index];
            warnings.push(Warning {
                at: t.at(&t.field(row, c_start)),
                message: format!(
                    "visit of '{}' overlaps the visit of '{}'; samples in the overlap go to '{}'",
                    b.point, a.point, a.point
                ),
            });
        }
        if reach.is_none_or(|a| b.end_s > a.end_s) {
            reach = Some(b);
        }
    }
    Ok((visits, warnings))
}

/// Reads `aoa.csv`: `sensor,point,azimuth,elevation[,time]` (or `azimuth_rad,elevation_rad`).
/// Without a `point` column, `visits` assigns each sample to a point by its `time`.
/// Returns the samples grouped by (sensor, point) in order of first appearance.
pub fn read_aoa(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    read_aoa_with(path, sensors, points, visits, &Progress::new())
}

/// [`read_aoa`], reporting bytes read to `progress` and stopping with
/// [`IoError::Cancelled`] when it is cancelled. A clean file with a `point` column is parsed in
/// parallel (`aoa_fast`); any other file, or one where the parallel pass finds anything
/// unusual, is read by the exact streaming reader, so the answer is the same either way.
pub fn read_aoa_with(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    progress: &Progress,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    read_aoa_any(
        path,
        sensors,
        points,
        visits,
        &VendorOptions::default(),
        progress,
    )
}

/// The one reader of `--aoa` files: `aoa.csv` ([`read_aoa_with`]'s reading), or a vendor log
/// recognised by its first line (u-blox `+UUDF`, Silicon Labs angle messages; see
/// [`super::read_vendor_log`]) read with `vendor`'s tag and point.
pub fn read_aoa_any(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    vendor: &VendorOptions<'_>,
    progress: &Progress,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    read_aoa_handing(
        path,
        sensors,
        points,
        visits,
        vendor,
        progress,
        super::aoa_fast::Options::default(),
    )
}

/// [`read_aoa_any`] with the fast path of `aoa.csv` run as `fast` says (which may hand
/// series to a stream as they look complete; see [`super::series_stream`]).
fn read_aoa_handing(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    vendor: &VendorOptions<'_>,
    progress: &Progress,
    fast: super::aoa_fast::Options<'_>,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    if let Some(format) = vendor_format_of(path)? {
        return super::read_vendor_log(path, format, sensors, points, visits, vendor);
    }
    if vendor.tag.is_some() || vendor.point.is_some() {
        return Err(IoError::parse(
            path,
            1,
            1,
            "--tag and --at-point are for vendor logs (+UUDF, Silicon Labs); this file is not one",
        ));
    }
    if progress.is_cancelled() {
        return Err(IoError::Cancelled {
            file: path.to_path_buf(),
        });
    }
    read_aoa_tuned(path, sensors, points, visits, progress, fast)
}

/// The vendor format of the file at `path`, read from its first 4 KiB.
fn vendor_format_of(path: &Path) -> Result<Option<super::VendorFormat>, IoError> {
    use std::io::Read as _;
    super::note_file_access("read", path);
    let mut head = Vec::with_capacity(4096);
    std::fs::File::open(path)
        .and_then(|f| f.take(4096).read_to_end(&mut head))
        .map_err(|e| IoError::io(path, e))?;
    Ok(super::sniff_vendor_format(&head))
}

/// [`read_aoa_with`] with the fast path's blocks of `block_size` bytes parsed by `workers`
/// threads (for tests: a small file spans many blocks).
#[doc(hidden)]
pub fn read_aoa_with_block_size(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    progress: &Progress,
    block_size: usize,
    workers: usize,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    let options = super::aoa_fast::Options {
        block_size,
        workers,
        strict: true,
        stream: None,
    };
    read_aoa_tuned(path, sensors, points, visits, progress, options)
}

/// The fast path of [`read_aoa_with`] alone: `Ok(None)` when it gives the file to the exact
/// reader (for tests). `strict: false` leaves out its strict line parser, so that every block
/// goes to its general parser (for tests and the `io_csv` benchmark).
#[doc(hidden)]
pub fn read_aoa_fast_only(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    block_size: usize,
    workers: usize,
    strict: bool,
) -> super::aoa_fast::FastResult {
    let options = super::aoa_fast::Options {
        block_size,
        workers,
        strict,
        stream: None,
    };
    super::aoa_fast::read_aoa_fast(path, sensors, points, visits, &Progress::new(), options)
}

/// The fast path, then (when it gave up) the exact reader from the start.
fn read_aoa_tuned(
    path: &Path,
    sensors: &[Sensor],
    points: &[SurveyPoint],
    visits: Option<&[Visit]>,
    progress: &Progress,
    options: super::aoa_fast::Options<'_>,
) -> Result<(Vec<SampleSeries>, Vec<Warning>), IoError> {
    if let Some(done) =
        super::aoa_fast::read_aoa_fast(path, sensors, points, visits, progress, options)?
    {
        return Ok(done);
    }
    progress.set_done(0);
    super::aoa::read_aoa_stream(path, sensors, points, visits, progress)
}

/// The files of a site given as CSV.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SitePaths {
    /// `points.csv`.
    pub points: PathBuf,
    /// `sensors.csv`.
    pub sensors: PathBuf,
    /// `aoa.csv`.
    pub aoa: PathBuf,
    /// `visits.csv`, when the AOA log has no point column.
    pub visits: Option<PathBuf>,
}

/// `project` with its TDOA samples replaced by those of `tdoa.csv` at `path` (CONVENTIONS
/// "tdoa.csv"; `visits` assigns samples to points by time when the file has no `point` column).
/// `project` itself is never changed: a file that does not read leaves it as it was.
pub fn import_tdoa(
    project: &Project,
    path: &Path,
    visits: Option<&Path>,
) -> Result<Imported, IoError> {
    let mut warnings = Vec::new();
    let visits = match visits {
        Some(v) => {
            let (visits, w) = read_visits(v, &project.points)?;
            warnings.extend(w);
            Some(visits)
        }
        None => None,
    };
    let (tdoa, w) = super::read_tdoa(path, &project.sensors, &project.points, visits.as_deref())?;
    warnings.extend(w);
    let mut out = project.clone();
    out.tdoa = tdoa;
    out.validate().map_err(|e| {
        IoError::parse(path, 1, 1, format!("the project is not valid with it: {e}"))
    })?;
    Ok(Imported {
        project: out,
        warnings,
    })
}

/// An imported project and the warnings met on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The project (default settings, nothing solved).
    pub project: Project,
    /// Non-fatal problems.
    pub warnings: Vec<Warning>,
}

/// Reads a whole site from CSV files into a new project named `name`.
pub fn import_site(paths: &SitePaths, name: &str) -> Result<Imported, IoError> {
    import_site_with(paths, name, &VendorOptions::default())
}

/// [`import_site`] with the tag and point of a vendor log given as `--aoa` ([`read_aoa_any`]).
pub fn import_site_with(
    paths: &SitePaths,
    name: &str,
    vendor: &VendorOptions<'_>,
) -> Result<Imported, IoError> {
    let (mut project, visits, mut warnings) = site_without_samples(paths, name)?;
    let (samples, w) = read_aoa_any(
        &paths.aoa,
        &project.sensors,
        &project.points,
        visits.as_deref(),
        vendor,
        &Progress::new(),
    )?;
    warnings.extend(w);
    project.samples = samples;
    Ok(Imported { project, warnings })
}

/// The site's project without samples (points, sensors, default settings), its visits and
/// the warnings so far.
type SiteStart = (Project, Option<Vec<Visit>>, Vec<Warning>);

/// Reads the site's points, sensors and visits.
fn site_without_samples(paths: &SitePaths, name: &str) -> Result<SiteStart, IoError> {
    let (points, mut warnings) = read_points(&paths.points)?;
    let (sensors, w) = read_sensors(&paths.sensors)?;
    warnings.extend(w);
    let visits = match &paths.visits {
        Some(v) => {
            let (visits, w) = read_visits(v, &points)?;
            warnings.extend(w);
            Some(visits)
        }
        None => None,
    };
    let project = Project {
        name: name.to_string(),
        sensors,
        points,
        samples: Vec::new(),
        tdoa: Vec::new(),
        settings: Default::default(),
        correction_maps: Vec::new(),
    };
    Ok((project, visits, warnings))
}

/// [`import_site_with`], saved as a new project file at `out` (atomically, and refused as
/// [`super::save_project`] refuses), with `prepare` applied to the project before its samples
/// are read (it may change the sensors and points, not add samples): the command line's
/// `import` of a new site.
///
/// When the series of `aoa.csv` come grouped (by point, or by sensor and point), the file is
/// written while the CSV is still being read (see [`super::series_stream`] for how, and why
/// this can never change the file); otherwise it is written once the CSV has been read.
/// Either way the file is the one `save_project` writes for the returned project, byte for
/// byte, and nothing is written when anything fails.
pub fn import_site_to_file(
    paths: &SitePaths,
    name: &str,
    vendor: &VendorOptions<'_>,
    prepare: impl FnOnce(&mut Project),
    out: &Path,
) -> Result<Imported, IoError> {
    import_site_to_file_tuned(
        paths,
        name,
        vendor,
        prepare,
        out,
        super::aoa_fast::BLOCK_SIZE,
    )
    .map(|(imported, _)| imported)
}

/// [`import_site_to_file`] with the fast path's blocks of `block_size` bytes (for tests: a
/// small file spans many blocks), and, when the file was written as the CSV was read, how
/// many series were handed to the writer before the reading ended (`None`: the ordinary
/// save wrote it).
#[doc(hidden)]
pub fn import_site_to_file_tuned(
    paths: &SitePaths,
    name: &str,
    vendor: &VendorOptions<'_>,
    prepare: impl FnOnce(&mut Project),
    out: &Path,
    block_size: usize,
) -> Result<(Imported, Option<usize>), IoError> {
    let (mut project, visits, mut warnings) = site_without_samples(paths, name)?;
    prepare(&mut project);
    project.samples.clear();
    // What saving would refuse in the sensors and points is refused before anything is read
    // or written (the samples are checked again with them at the end).
    super::check_savable(out, &project)?;
    let header = project.clone();
    let (read, written) = std::thread::scope(|scope| {
        // Made here, not outside: should anything here panic, the stream drops and the
        // writer ends before the scope waits for it.
        let (stream, from_reader) = SeriesStream::new();
        let header = &header;
        let writer = scope.spawn(move || {
            super::stage_with(out, |w| {
                super::project_file::write_project_streamed(w, header, &from_reader)
            })
        });
        let read = read_aoa_handing(
            &paths.aoa,
            &project.sensors,
            &project.points,
            visits.as_deref(),
            vendor,
            &Progress::new(),
            super::aoa_fast::Options {
                stream: Some(&stream),
                block_size,
                ..Default::default()
            },
        )
        .map(|(samples, w)| {
            project.samples = samples;
            w
        });
        let early = stream.handed();
        // A failed `finish` abandons the stream; so does dropping it unfinished (a failed read).
        let complete = read.is_ok() && stream.finish(&project.samples);
        drop(stream);
        // What saving refuses is refused here too, while the writer finishes.
        let read = read.and_then(|w| super::check_savable(out, &project).map(|()| w));
        let staged = writer.join().ok().and_then(Result::ok);
        (read, staged.filter(|_| complete).map(|s| (s, early)))
    });
    warnings.extend(read?);
    let streamed = written.as_ref().map(|(_, early)| *early);
    match written {
        Some((staged, _)) => staged.commit()?,
        // The series did not come grouped (or the early write failed): the ordinary save.
        None => super::save_project(out, &project)?,
    }
    Ok((Imported { project, warnings }, streamed))
}

/// Merge into the points there, or replace them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MergeMode {
    /// Points with the same id are updated, the others added.
    #[default]
    Merge,
    /// The file's points replace the project's.
    Replace,
}

/// What [`merge_points`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMerge {
    /// The project with the file's points (samples untouched: in replace mode, samples of
    /// points no longer there are the caller's to drop).
    pub project: Project,
    /// Warnings: the file's, and points that move.
    pub warnings: Vec<Warning>,
    /// Points added.
    pub added: usize,
    /// Points already there, updated.
    pub updated: usize,
    /// Points already there (without samples) whose role changed.
    pub re_roled: usize,
}

/// Reads `points` (points.csv) into a copy of `project` — the one merge the command line's
/// `import --into` and the app's import share. `role` gives every point of the file that role
/// (a test walk). A point already in the project with samples may not change its role (a test
/// walk must not turn calibration data into test data, or back): that is an error at its id; a
/// point that moves more than 1 mm is a warning.
pub fn merge_points(
    project: &Project,
    points: &Path,
    role: Option<Role>,
    mode: MergeMode,
) -> Result<PointMerge, IoError> {
    let table = read_table(points)?;
    let (new_points, mut warnings) = points_from_table(&table)?;
    // Where a point's id stands in the file (by the `point` column, wherever it is).
    let at = |id: &str| table.locate("point", id).unwrap_or((1, 1));
    let mut out = project.clone();
    if mode == MergeMode::Replace {
        out.points.clear();
    }
    let (mut added, mut updated, mut re_roled) = (0, 0, 0);
    for mut p in new_points {
        if let Some(role) = role {
            p.role = role;
        }
        if let Some(old) = project.points.iter().find(|q| q.id == p.id) {
            let has_samples = project
                .samples
                .iter()
                .any(|s| s.point == p.id && !s.is_empty());
            if old.role != p.role {
                if has_samples {
                    let (line, column) = at(&p.id);
                    return Err(IoError::parse(
                        points,
                        line,
                        column,
                        format!(
                            "point '{}' is already in the project as a {} point with samples; \
                             a {} walk needs ids of its own",
                            p.id,
                            old.role.name(),
                            p.role.name()
                        ),
                    ));
                }
                re_roled += 1;
            }
            let moved_m = (old.point_in_world - p.point_in_world).norm();
            if moved_m > 1e-3 {
                let (line, column) = at(&p.id);
                warnings.push(Warning {
                    at: Located {
                        file: points.to_path_buf(),
                        line,
                        column,
                    },
                    message: format!(
                        "point '{}' moves {:.3} m from where the project had it",
                        p.id, moved_m
                    ),
                });
            }
        }
        match out.point_index(&p.id) {
            Some(i) => {
                out.points[i] = p;
                updated += 1;
            }
            None => {
                if project.point_index(&p.id).is_some() {
                    updated += 1;
                } else {
                    added += 1;
                }
                out.points.push(p);
            }
        }
    }
    Ok(PointMerge {
        project: out,
        warnings,
        added,
        updated,
        re_roled,
    })
}

/// Adds one more recording (a "run": its points, AOA log and visits) to `project`: points with
/// an id already there are updated, the rest added, all given `role` if set (e.g. a walk
/// recorded to test the calibration); the samples are added to those there. The project's
/// sensors are used as they are. A point that would change role while it has samples is an
/// error (a test walk must not turn calibration data into test data, or back); one that moves
/// is a warning. `project` itself is never changed: the merged copy is returned,
/// checked as a project file would be.
pub fn import_run(
    project: &Project,
    points: &Path,
    aoa: &Path,
    visits: Option<&Path>,
    role: Option<Role>,
) -> Result<Imported, IoError> {
    import_run_with(
        project,
        points,
        aoa,
        visits,
        role,
        &VendorOptions::default(),
    )
}

/// [`import_run`] with the tag and point of a vendor log given as `aoa` ([`read_aoa_any`]).
pub fn import_run_with(
    project: &Project,
    points: &Path,
    aoa: &Path,
    visits: Option<&Path>,
    role: Option<Role>,
    vendor: &VendorOptions<'_>,
) -> Result<Imported, IoError> {
    let merged = merge_points(project, points, role, MergeMode::Merge)?;
    let mut warnings = merged.warnings;
    let mut out = merged.project;
    let visits = match visits {
        Some(v) => {
            let (visits, w) = read_visits(v, &out.points)?;
            warnings.extend(w);
            Some(visits)
        }
        None => None,
    };
    let (samples, w) = read_aoa_any(
        aoa,
        &out.sensors,
        &out.points,
        visits.as_deref(),
        vendor,
        &Progress::new(),
    )?;
    warnings.extend(w);
    out.samples.extend(samples);
    out.validate().map_err(|e| {
        IoError::parse(
            aoa,
            1,
            1,
            format!(
                "with {} added, the project is not valid: {e}",
                points.display()
            ),
        )
    })?;
    Ok(Imported {
        project: out,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::parse_csv;

    fn table(text: &str) -> CsvTable {
        parse_csv(Path::new("f.csv"), text).unwrap()
    }

    #[test]
    fn points_with_optional_columns() {
        let (p, w) = points_from_table(&table(
            "point,x,y,z,role,extra\nP1,1,2,0.91,test,9\nP2,1,2,3,,\n",
        ))
        .unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].role, Role::Test);
        assert_eq!(p[1].role, Role::Calibration);
        assert_eq!(w.len(), 1);
        assert_eq!(
            w[0].to_string(),
            "f.csv:1:18: warning: unknown column 'extra' ignored"
        );
    }

    #[test]
    fn empty_coordinates_are_a_point_that_is_not_surveyed() {
        let (p, _) = points_from_table(&table("point,x,y,z\nP1,1,2,3\nW1,,,\n")).unwrap();
        assert!(p[0].surveyed);
        assert!(!p[1].surveyed);
        assert_eq!(p[1].surveyed_position(), None);
        let e = points_from_table(&table("point,x,y,z\nP1,1,,3\n")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("f.csv:2:6: 'y' is empty but the other"),
            "{e}"
        );
    }

    #[test]
    fn bad_points_name_their_place() {
        let e = points_from_table(&table("point,x,y,z\nP1,1,2,3\nP1,1,2,3\n")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.csv:3:1: duplicate point id 'P1' (first on line 2)"
        );
        let e = points_from_table(&table("point,x,y\nP1,1,2\n")).unwrap_err();
        assert_eq!(e.to_string(), "f.csv:1:1: missing column 'z'");
        let e = points_from_table(&table("point,x,y,z,role\nP1,1,2,3,survey\n")).unwrap_err();
        assert!(e.to_string().starts_with("f.csv:2:10: role 'survey'"));
        let e = points_from_table(&table("point,x,y,z\nP1,1,inf,3\n")).unwrap_err();
        assert!(e.to_string().starts_with("f.csv:2:6: 'y'"));
    }

    #[test]
    fn cable_offsets_become_metres_of_range_once() {
        let (s, _) = sensors_from_table(&table(
            "sensor,x,y,z,yaw,pitch,roll,cable_offset\nS1,0,0,2,0,0,0,1e-6\nS2,0,0,2,0,0,0,\n",
        ))
        .unwrap();
        assert!((s[0].cable_offset_m.unwrap() - 299.792458).abs() < 1e-9);
        assert_eq!(s[1].cable_offset_m, None);
        let (s, _) = sensors_from_table(&table(
            "sensor,x,y,z,yaw,pitch,roll,cable_offset_m\nS1,0,0,2,0,0,0,337.1\n",
        ))
        .unwrap();
        assert_eq!(s[0].cable_offset_m, Some(337.1));
    }

    #[test]
    fn sensors_ranges_and_fixed() {
        let (s, _) = sensors_from_table(&table(
            "sensor,x,y,z,yaw,pitch,roll,fixed\nS1,0,0,2,270,-10,0,x y z\n",
        ))
        .unwrap();
        assert!((s[0].rough_pose.yaw_rad.to_degrees() + 90.0).abs() < 1e-9);
        assert_eq!(s[0].fixed, FixedParams::POSITION);
        let e = sensors_from_table(&table("sensor,x,y,z,yaw,pitch,roll\nS1,0,0,2,0,-95,0\n"))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.csv:2:12: 'pitch' = -95 is outside [-90, 90]"
        );
        let e = sensors_from_table(&table(
            "sensor,x,y,z,yaw,pitch,roll,fixed\nS1,0,0,2,0,0,0,x q\n",
        ))
        .unwrap_err();
        assert!(e.to_string().starts_with("f.csv:2:16: 'fixed': 'q' is not"));
    }
}
