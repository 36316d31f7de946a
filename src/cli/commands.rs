use std::io::Write;
use std::path::{Path, PathBuf};

#[cfg(not(feature = "gui"))]
use clap::CommandFactory;

use crate::aggregate::Aggregator;
use crate::io::{
    IoError, SitePaths, Warning, commit_all, import_run_with, import_site_to_file,
    import_site_with, load_project, read_mesh, save_project, solved_csv, solved_json, stage,
    stage_with, write_atomic, write_project,
};
use crate::model::{FixedParams, Project};
use crate::sim::{
    McConfig, example_project, format_table, generate_example_project, run_monte_carlo,
};
use crate::solve::{Method, SiteCalibration, SiteData};

use super::{
    AggregatorArg, CalibrateArgs, Cli, Command, EvaluateArgs, ExportArgs, FormatArg, ImportArgs,
    MethodArg, ReportArgs, SimulateCommand, SiteArgs,
};
use crate::text::table::calibration_table;

const OK: u8 = 0;
const UNTRUSTWORTHY: u8 = 1;
const BAD_INPUT: u8 = 2;

/// Runs a parsed command line; returns the exit code.
pub fn run(cli: Cli) -> u8 {
    let result = match cli.command {
        Some(Command::Calibrate(args)) => calibrate(&args),
        Some(Command::Import(args)) => import(&args),
        Some(Command::Export(args)) => export(&args),
        Some(Command::Evaluate(args)) => evaluate_command(&args),
        Some(Command::Report(args)) => report(&args),
        Some(Command::Simulate(args)) => simulate(args.what),
        Some(Command::Capture(args)) => super::capture::capture(&args),
        None => {
            let capture = match cli
                .capture
                .as_deref()
                .map(crate::capture::CaptureSource::parse)
            {
                None => None,
                Some(Ok(source)) => Some(source),
                Some(Err(e)) => {
                    eprintln!("boresight: --capture: {e}");
                    return BAD_INPUT;
                }
            };
            return open_app(cli.project, cli.frame_log, capture);
        }
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("boresight: {e}");
            BAD_INPUT
        }
    }
}

/// `boresight [PROJECT]` with no subcommand: the desktop app, or help when it is not built.
#[cfg(feature = "gui")]
fn open_app(
    project: Option<std::path::PathBuf>,
    frame_log: Option<std::path::PathBuf>,
    capture: Option<crate::capture::CaptureSource>,
) -> u8 {
    crate::app::run(project, frame_log, capture)
}

#[cfg(not(feature = "gui"))]
fn open_app(
    project: Option<std::path::PathBuf>,
    _frame_log: Option<std::path::PathBuf>,
    _capture: Option<crate::capture::CaptureSource>,
) -> u8 {
    if let Some(path) = project {
        eprintln!(
            "boresight: built without the desktop app (feature `gui`); to solve {} run: boresight calibrate {}",
            path.display(),
            path.display()
        );
        return BAD_INPUT;
    }
    let _ = Cli::command().print_help();
    println!();
    OK
}

fn print_warnings(warnings: &[Warning]) {
    for w in warnings {
        eprintln!("{w}");
    }
}

pub(super) fn fixed_arg(fix: Option<&str>) -> Result<FixedParams, IoError> {
    FixedParams::parse(fix.unwrap_or("")).map_err(|m| IoError::parse("--fix", 1, 1, m))
}

/// Loads the site named by the arguments; the path is that of a project file, if one was given.
fn load_site(site: &SiteArgs) -> Result<(Project, Option<PathBuf>), IoError> {
    let (mut project, path) = load_site_data(site)?;
    if site.no_correction {
        project.settings.apply_corrections = false;
    }
    if let Some(tdoa) = &site.tdoa {
        // With a visits file, TDOA rows without a point column are assigned by time too.
        let imported = crate::io::import_tdoa(&project, tdoa, site.visits.as_deref())?;
        print_warnings(&imported.warnings);
        project = imported.project;
    }
    if let Some(mesh) = &site.correction_mesh {
        let name = mesh
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "mesh".into());
        let imported = read_mesh(mesh, &name, &project)?;
        print_warnings(&imported.warnings);
        project = imported.applied_to(&project);
        project.settings.apply_corrections = true;
        project
            .validate()
            .map_err(|e| IoError::parse(mesh, 1, 1, e.to_string()))?;
    }
    Ok((project, path))
}

fn load_site_data(site: &SiteArgs) -> Result<(Project, Option<PathBuf>), IoError> {
    if site.example {
        return Ok((example_project()?, None));
    }
    if let Some(path) = &site.project {
        return Ok((load_project(path)?, Some(path.clone())));
    }
    match (&site.points, &site.sensors, &site.aoa) {
        (Some(points), Some(sensors), None) if site.tdoa.is_some() => {
            // A TDOA-only site: points and sensors, the TDOA is read by `load_site`.
            let name = sensors
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let (project, warnings) = points_and_sensors(points, sensors, &name)?;
            print_warnings(&warnings);
            Ok((project, None))
        }
        (Some(points), Some(sensors), Some(aoa)) => {
            let paths = SitePaths {
                points: points.clone(),
                sensors: sensors.clone(),
                aoa: aoa.clone(),
                visits: site.visits.clone(),
            };
            let name = sensors
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let imported = import_site_with(&paths, &name, &site.vendor.options())?;
            print_warnings(&imported.warnings);
            Ok((imported.project, None))
        }
        _ => Err(IoError::parse(
            "<command line>",
            1,
            1,
            "give a project file, --example, or --points, --sensors and --aoa (and/or --tdoa)",
        )),
    }
}

/// The TDOA noise of `--tdoa-noise` / `--nlos`, checked.
fn tdoa_noise_arg(
    sigma_m: f64,
    samples: usize,
    nlos: f64,
) -> Result<crate::sim::TdoaNoise, IoError> {
    if !(sigma_m.is_finite() && sigma_m >= 0.0 && (0.0..=1.0).contains(&nlos)) || samples == 0 {
        return Err(IoError::parse(
            "<command line>",
            1,
            1,
            "--tdoa-noise must be a non-negative number of metres, --nlos a share in 0–1 and the TDOA samples at least 1",
        ));
    }
    Ok(crate::sim::TdoaNoise {
        sigma_m,
        samples,
        nlos_share: nlos,
        ..crate::sim::TdoaNoise::default()
    })
}

/// A project of `points.csv` and `sensors.csv` alone (a TDOA-only site before its TDOA).
fn points_and_sensors(
    points: &Path,
    sensors: &Path,
    name: &str,
) -> Result<(Project, Vec<Warning>), IoError> {
    let (points, mut warnings) = crate::io::read_points(points)?;
    let (sensors_list, w) = crate::io::read_sensors(sensors)?;
    warnings.extend(w);
    let project = Project {
        name: name.to_string(),
        sensors: sensors_list,
        points,
        ..Project::default()
    };
    project
        .validate()
        .map_err(|e| IoError::parse(sensors, 1, 1, e.to_string()))?;
    Ok((project, warnings))
}

pub(super) fn write_output(out: Option<&Path>, text: &str) -> Result<(), IoError> {
    match out {
        Some(path) => write_atomic(path, text.as_bytes()),
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .map_err(|e| IoError::io("<stdout>", e))
        }
    }
}

/// Writes a project file to `out` (atomically) or stdout, streaming (a large site is never
/// held as text).
pub(super) fn write_project_output(out: Option<&Path>, project: &Project) -> Result<(), IoError> {
    match out {
        Some(path) => stage_with(path, |w: &mut dyn Write| write_project(w, project))?.commit(),
        None => {
            let mut stdout = std::io::BufWriter::new(std::io::stdout().lock());
            write_project(&mut stdout, project)
                .and_then(|()| stdout.flush())
                .map_err(|e| IoError::io("<stdout>", e))
        }
    }
}

/// Says on stderr which sensors of a site adjustment are not `ok` (and its notes): exit 1 if
/// any, else 0.
fn report_adjustment(adjustment: &crate::calibrate::SiteAdjustment) -> u8 {
    let mut code = OK;
    for s in &adjustment.sensors {
        if s.status != crate::model::Status::Ok {
            eprintln!(
                "boresight: sensor {}: {}: {}",
                s.id,
                s.status,
                s.reason.as_deref().unwrap_or("")
            );
            code = UNTRUSTWORTHY;
        }
    }
    for n in &adjustment.notes {
        eprintln!("boresight: note: {n}");
    }
    code
}

fn report_untrustworthy(cal: &SiteCalibration) -> u8 {
    let mut code = OK;
    for c in &cal.sensors {
        let status = c.report.status();
        if status != crate::solve::Status::Ok {
            eprintln!(
                "boresight: sensor {}: {status}: {}",
                c.sensor,
                c.report.termination.explain()
            );
            code = UNTRUSTWORTHY;
        }
    }
    code
}

fn evaluate_command(args: &EvaluateArgs) -> Result<u8, IoError> {
    let (mut project, _) = load_site(&args.site)?;
    let fix = fixed_arg(args.fix.as_deref())?;
    for s in &mut project.sensors {
        s.fixed = s.fixed.union(fix);
    }
    if let Some(z) = args.height
        && !z.is_finite()
    {
        return Err(IoError::parse(
            "<command line>",
            1,
            1,
            "--height must be a finite number of metres",
        ));
    }
    let e = super::evaluate::run(&project, &args.poses, args.height, &args.windows)?;
    let text = if args.json {
        serde_json::to_string_pretty(&super::evaluate::evaluation_json(&e)).unwrap_or_default()
            + "\n"
    } else {
        crate::text::accuracy::evaluation_table(&project, &e)
    };
    write_output(None, &text)?;
    // Exit 1 when the flexible calibration located nothing (from any terms, with TDOA): the
    // result is not usable.
    let located = e
        .methods
        .iter()
        .filter(|m| m.granularity == e.primary() && m.name == "flexible")
        .any(|m| m.fixes > m.failed);
    if located {
        Ok(OK)
    } else {
        eprintln!("boresight: no fix succeeded with the flexible calibration");
        Ok(UNTRUSTWORTHY)
    }
}

/// `report`: the HTML calibration report of a project (the calibration `calibrate` makes with
/// the project's settings); exit 1 when a pose is not trustworthy, as `calibrate`.
fn report(args: &ReportArgs) -> Result<u8, IoError> {
    let (project, path) = if args.example {
        (example_project()?, None)
    } else if let Some(path) = &args.project {
        (load_project(path)?, Some(path.clone()))
    } else {
        return Err(IoError::parse(
            "<command line>",
            1,
            1,
            "give a project file or --example",
        ));
    };
    let provenance = crate::report::Provenance::now(path.as_deref());
    let source = path
        .as_deref()
        .map_or_else(|| PathBuf::from("<example>"), Path::to_path_buf);
    let report = crate::report::Report::compute(project, provenance, !args.no_accuracy)
        .map_err(|e| IoError::parse(&source, 1, 1, e.to_string()))?;
    write_atomic(&args.out, report.to_html().as_bytes())?;
    Ok(match &report.adjustment {
        Some(a) => report_adjustment(a),
        None => report_untrustworthy(&report.calibration),
    })
}

fn calibrate(args: &CalibrateArgs) -> Result<u8, IoError> {
    let (mut project, path) = load_site(&args.site)?;
    let fix = fixed_arg(args.fix.as_deref())?;
    for s in &mut project.sensors {
        s.fixed = s.fixed.union(fix);
    }
    if let Some(m) = args.method {
        project.settings.method = match m {
            MethodArg::Flexible => Method::Flexible,
            MethodArg::SinglePoint => Method::SinglePoint,
            MethodArg::MultiPointMedian => Method::MultiPointMedian,
        };
    }
    if let Some(a) = args.aggregator {
        project.settings.aggregation.aggregator = match a {
            AggregatorArg::Median => Aggregator::Median,
            AggregatorArg::Huber => Aggregator::Huber,
        };
    }
    if let Some(a) = args.adjust {
        project.settings.adjustment = a.into();
    }
    super::in_situ::configure(&args.in_situ, &mut project);
    let data = SiteData::aggregate(&project);
    let mut cal = SiteCalibration::from_data(&project, &data);
    if crate::calibrate::resolve(&project) != crate::model::Adjustment::PerSensor {
        return calibrate_site(args, project, path, &data, &cal);
    }
    let in_situ = super::in_situ::run(&args.in_situ, &project, &data, &mut cal);
    // Everything that can fail on input has been read. Write every output to its temporary
    // file first and rename them only when all were written: on any failure (exit 2) nothing
    // on disk has changed. `--save` stores the solution with the settings it was solved with
    // (including --fix / --method / --aggregator).
    let stdout_text = if args.json {
        super::in_situ::json_text(&project, &cal, &data, &in_situ)
    } else {
        calibration_table(&project, &cal)
            + &crate::text::table::correction_lines(&data)
            + &crate::text::in_situ::table(&in_situ)
    };
    let mut staged = Vec::new();
    if let Some(out) = &args.out {
        staged.push(stage(out, solved_csv(&project, &cal).as_bytes())?);
    }
    if args.save
        && let Some(path) = &path
    {
        cal.store_in(&mut project);
        project
            .validate()
            .map_err(|e| IoError::parse(path, 1, 1, format!("refusing to save: {e}")))?;
        staged.push(stage_with(path, |w: &mut dyn std::io::Write| {
            write_project(w, &project)
        })?);
    }
    // Both files or neither: a failed rename puts back what was there.
    commit_all(staged)?;
    write_output(None, &stdout_text)?;
    Ok(report_untrustworthy(&cal))
}

/// `calibrate` through the site adjustment (TDOA, the hybrid, a joint adjustment).
fn calibrate_site(
    args: &CalibrateArgs,
    mut project: Project,
    path: Option<PathBuf>,
    data: &SiteData,
    per_sensor: &SiteCalibration,
) -> Result<u8, IoError> {
    let adjustment = match crate::calibrate::adjust_site(&project, data, per_sensor) {
        Ok(Some(a)) => a,
        Ok(None) => return Err(IoError::parse("<command line>", 1, 1, "nothing to adjust")),
        Err(e) => {
            // Bad input for this calibration (no TDOA, a point or sensor nothing determines):
            // exit 2, nothing written.
            return Err(IoError::parse("<site adjustment>", 1, 1, e.to_string()));
        }
    };
    let stdout_text = if args.json {
        let value = crate::calibrate::adjusted_json_value(&project, &adjustment);
        serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
    } else {
        crate::text::table::adjustment_table(&project, &adjustment)
    };
    let mut staged = Vec::new();
    if let Some(out) = &args.out {
        staged.push(stage(
            out,
            crate::calibrate::adjusted_csv(&project, &adjustment).as_bytes(),
        )?);
    }
    if args.save
        && let Some(path) = &path
    {
        adjustment.store_in(&mut project);
        project
            .validate()
            .map_err(|e| IoError::parse(path, 1, 1, format!("refusing to save: {e}")))?;
        staged.push(stage_with(path, |w: &mut dyn std::io::Write| {
            write_project(w, &project)
        })?);
    }
    commit_all(staged)?;
    write_output(None, &stdout_text)?;
    Ok(report_adjustment(&adjustment))
}

fn import(args: &ImportArgs) -> Result<u8, IoError> {
    let role = args.role.map(Into::into);
    // Whether the project file was already written (while the CSV was read).
    let mut saved = false;
    let (out, imported) = match (&args.into, &args.sensors) {
        (Some(into), _) => {
            let project = load_project(into)?;
            let Some(aoa) = &args.aoa else {
                return Err(IoError::parse(
                    "<command line>",
                    1,
                    1,
                    "--into adds a recording: give its --aoa (a TDOA log alone: calibrate --tdoa)",
                ));
            };
            let imported = import_run_with(
                &project,
                &args.points,
                aoa,
                args.visits.as_deref(),
                role,
                &args.vendor.options(),
            )?;
            (args.out.clone().unwrap_or_else(|| into.clone()), imported)
        }
        (None, Some(sensors)) => {
            let out = match (&args.out, args.dry_run) {
                (Some(out), _) => out.clone(),
                (None, true) => PathBuf::from("<dry run>"),
                (None, false) => {
                    return Err(IoError::parse("<command line>", 1, 1, "--out is required"));
                }
            };
            let fix = fixed_arg(args.fix.as_deref())?;
            let name = args.name.clone().unwrap_or_else(|| {
                out.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let prepare = |project: &mut Project| {
                for s in &mut project.sensors {
                    s.fixed = s.fixed.union(fix);
                }
                if let Some(role) = role {
                    for p in &mut project.points {
                        p.role = role;
                    }
                }
            };
            let imported = match &args.aoa {
                Some(aoa) => {
                    let paths = SitePaths {
                        points: args.points.clone(),
                        sensors: sensors.clone(),
                        aoa: aoa.clone(),
                        visits: args.visits.clone(),
                    };
                    if args.dry_run || args.tdoa.is_some() {
                        let mut imported = import_site_with(&paths, &name, &args.vendor.options())?;
                        prepare(&mut imported.project);
                        imported
                    } else {
                        // Nothing to add: the file is written as the CSV is read.
                        saved = true;
                        import_site_to_file(&paths, &name, &args.vendor.options(), prepare, &out)?
                    }
                }
                None => {
                    // A TDOA-only site: the TDOA is added below.
                    let (mut project, warnings) = points_and_sensors(&args.points, sensors, &name)?;
                    prepare(&mut project);
                    crate::io::Imported { project, warnings }
                }
            };
            (out, imported)
        }
        (None, None) => {
            return Err(IoError::parse(
                "<command line>",
                1,
                1,
                "--sensors (a new project) or --into (an existing one) is required",
            ));
        }
    };
    print_warnings(&imported.warnings);
    let imported = match &args.tdoa {
        Some(tdoa) => {
            let with = crate::io::import_tdoa(&imported.project, tdoa, args.visits.as_deref())?;
            print_warnings(&with.warnings);
            with
        }
        None => imported,
    };
    let wrote = if args.dry_run {
        // What saving would refuse is refused here too.
        crate::io::check_savable(&out, &imported.project)?;
        "checked (dry run, nothing written)".to_string()
    } else {
        if !saved {
            save_project(&out, &imported.project)?;
        }
        format!("wrote {}", out.display())
    };
    let p = &imported.project;
    eprintln!(
        "boresight: {wrote}: {} sensors, {} points ({} test), {} samples in {} (sensor, point) pairs",
        p.sensors.len(),
        p.points.len(),
        p.points
            .iter()
            .filter(|p| p.role == crate::model::Role::Test)
            .count(),
        p.sample_count(),
        p.samples.len()
    );
    if !p.tdoa.is_empty() {
        eprintln!(
            "boresight: and {} TDOA samples in {} (sensor, reference, point) series",
            p.tdoa_count(),
            p.tdoa.len()
        );
    }
    Ok(OK)
}

fn export(args: &ExportArgs) -> Result<u8, IoError> {
    let project = match &args.project {
        Some(path) if !args.example => load_project(path)?,
        _ => example_project()?,
    };
    let data = SiteData::aggregate(&project);
    let cal = SiteCalibration::from_data(&project, &data);
    // The poses `calibrate` (and the app) show: the site adjustment's when the project's
    // calibration is one (TDOA, hybrid, joint), else the per-sensor solve's.
    if crate::calibrate::resolve(&project) != crate::model::Adjustment::PerSensor {
        let adjustment = match crate::calibrate::adjust_site(&project, &data, &cal) {
            Ok(Some(a)) => a,
            Ok(None) => return Err(IoError::parse("<command line>", 1, 1, "nothing to adjust")),
            Err(e) => return Err(IoError::parse("<site adjustment>", 1, 1, e.to_string())),
        };
        let shown: Vec<(&str, crate::geometry::Pose, crate::model::Status)> = adjustment
            .sensors
            .iter()
            .map(|s| (s.id.as_str(), s.pose, s.status))
            .collect();
        let text = match args.format {
            FormatArg::Csv => crate::calibrate::adjusted_csv(&project, &adjustment),
            FormatArg::Json => {
                let value = crate::calibrate::adjusted_json_value(&project, &adjustment);
                serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"
            }
            FormatArg::Silabs => silabs_config(args, &shown)?,
        };
        write_output(args.out.as_deref(), &text)?;
        return Ok(report_adjustment(&adjustment));
    }
    let shown: Vec<(&str, crate::geometry::Pose, crate::model::Status)> = cal
        .sensors
        .iter()
        .map(|c| (c.sensor.as_str(), c.report.pose, c.report.status()))
        .collect();
    let text = match args.format {
        FormatArg::Csv => solved_csv(&project, &cal),
        FormatArg::Json => solved_json(&project, &cal, Some(&data)) + "\n",
        FormatArg::Silabs => silabs_config(args, &shown)?,
    };
    write_output(args.out.as_deref(), &text)?;
    Ok(report_untrustworthy(&cal))
}

/// The Silicon Labs positioning configuration of the poses shown: `ok` ones only unless
/// `--all`, updating `--base` when given.
fn silabs_config(
    args: &ExportArgs,
    shown: &[(&str, crate::geometry::Pose, crate::model::Status)],
) -> Result<String, IoError> {
    let base = match &args.base {
        Some(path) => {
            let text = crate::io::read_text(path).map_err(|e| IoError::io(path, e))?;
            let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                IoError::parse(path, e.line(), e.column(), format!("not JSON: {e}"))
            })?;
            Some(value)
        }
        None => None,
    };
    let mut locators = Vec::new();
    for (id, pose, status) in shown {
        if *status == crate::model::Status::Ok || args.all {
            locators.push((*id, *pose));
        } else {
            eprintln!("boresight: sensor {id} is {status}: not exported (--all exports it)");
        }
    }
    let value = crate::io::silabs_positioning_config(base.as_ref(), &locators);
    Ok(serde_json::to_string_pretty(&value).unwrap_or_default() + "\n")
}

fn simulate(what: SimulateCommand) -> Result<u8, IoError> {
    match what {
        SimulateCommand::Convergence {
            runs,
            seed,
            points,
            noise,
        } => {
            if runs == 0 || points < 3 || !(noise.is_finite() && noise > 0.0) {
                return Err(IoError::parse(
                    "<command line>",
                    1,
                    1,
                    "--runs must be > 0, --points at least 3, --noise positive",
                ));
            }
            let config = crate::sim::ConvergenceConfig {
                runs,
                seed,
                points,
                noise_rad: noise,
                ..Default::default()
            };
            let rows = crate::sim::run_convergence(&config);
            print!("{}", crate::sim::format_convergence(&config, &rows));
            Ok(OK)
        }
        SimulateCommand::MonteCarlo {
            runs,
            seed,
            points,
            noise,
            outliers,
            residuals,
            json,
        } => {
            if runs == 0
                || !(0.0..1.0).contains(&outliers)
                || noise.iter().any(|n| !(n.is_finite() && *n > 0.0))
            {
                return Err(IoError::parse(
                    "<command line>",
                    1,
                    1,
                    "--runs must be > 0, --outliers in [0, 1), --noise positive",
                ));
            }
            let config = McConfig {
                runs,
                seed,
                point_counts: points,
                noise_rad: noise,
                outlier_fraction: outliers,
                residuals: match residuals {
                    super::ResidualsArg::Angle => crate::solve::Residuals::Angle,
                    super::ResidualsArg::ImagePlane => crate::solve::Residuals::ImagePlane,
                },
                ..McConfig::default()
            };
            let rows = run_monte_carlo(&config);
            if json {
                let v: Vec<serde_json::Value> = rows
                    .iter()
                    .map(|r| {
                        serde_json::json!({
                            "points": r.points, "noise_rad": r.noise_rad,
                            "thesis_position_mm": r.thesis_position_m.map(|v| v * 1000.0),
                            "thesis_orientation_deg": r.thesis_orientation_rad.map(f64::to_degrees),
                            "crlb_position_mm": r.crlb_position_m * 1000.0,
                            "crlb_orientation_deg": r.crlb_orientation_rad.to_degrees(),
                            "median": {"position_mm": r.median.position_p95_m * 1000.0, "orientation_deg": r.median.orientation_p95_rad.to_degrees(), "failures": r.median.failures},
                            "huber": {"position_mm": r.huber.position_p95_m * 1000.0, "orientation_deg": r.huber.orientation_p95_rad.to_degrees(), "failures": r.huber.failures},
                        })
                    })
                    .collect();
                let text = serde_json::to_string_pretty(
                    &serde_json::json!({"runs": runs, "seed": seed, "rows": v}),
                )
                .unwrap_or_default();
                write_output(None, &(text + "\n"))?;
            } else {
                write_output(None, &format_table(&config, &rows))?;
            }
            Ok(OK)
        }
        SimulateCommand::Site {
            sensors,
            points,
            samples,
            seed,
            shared,
            out,
            csv_dir,
            distortion,
            tdoa_noise,
            nlos,
        } => {
            let distortion = super::simulate_distorted::distortion_arg(&distortion)?;
            let mut project = if shared {
                crate::sim::large_site_shared_distorted(sensors, points, samples, seed, &distortion)
            } else {
                crate::sim::large_site_distorted(sensors, points, samples, seed, &distortion)
            };
            if let Some(sigma_m) = tdoa_noise {
                let noise = tdoa_noise_arg(sigma_m, samples.min(10), nlos)?;
                let truth: Vec<_> = crate::sim::large_site_poses(sensors)
                    .iter()
                    .map(|p| p.position_m)
                    .collect();
                crate::sim::add_tdoa(&mut project, &truth, 5.0, &noise, seed ^ 0x7d0a);
            }
            match csv_dir {
                Some(dir) => {
                    std::fs::create_dir_all(&dir).map_err(|e| IoError::io(&dir, e))?;
                    crate::io::write_site_csv(&project, &dir)?;
                }
                None => write_project_output(out.as_deref(), &project)?,
            }
            Ok(OK)
        }
        SimulateCommand::Hall {
            sensors,
            walk,
            surveyed,
            aoa_samples,
            aoa_noise,
            tdoa_noise,
            tdoa_samples,
            nlos,
            rough_offset,
            no_rough,
            seed,
            out,
            csv_dir,
        } => {
            if !(1..=6).contains(&sensors) || surveyed > 6 {
                return Err(IoError::parse(
                    "<command line>",
                    1,
                    1,
                    "the hall has 1–6 sensors and 0–6 surveyed points",
                ));
            }
            let tdoa = if tdoa_noise > 0.0 {
                Some(tdoa_noise_arg(tdoa_noise, tdoa_samples, nlos)?)
            } else {
                None
            };
            let config = crate::sim::HallConfig {
                sensors,
                walk_points: walk,
                surveyed_points: surveyed,
                aoa_samples,
                aoa_noise_rad: aoa_noise,
                tdoa,
                rough_offset_m: rough_offset,
                no_rough_pose: no_rough,
                seed,
                ..crate::sim::HallConfig::default()
            };
            let (project, truth) = crate::sim::hall_site(&config);
            match csv_dir {
                Some(dir) => {
                    std::fs::create_dir_all(&dir).map_err(|e| IoError::io(&dir, e))?;
                    crate::io::write_site_csv(&project, &dir)?;
                    let mut text = String::from("sensor,x,y,z,yaw,pitch,roll,cable_offset_m\n");
                    for (s, (pose, c)) in project
                        .sensors
                        .iter()
                        .zip(truth.poses.iter().zip(&truth.cable_offsets_m))
                    {
                        let a = pose.to_array();
                        text += &format!(
                            "{},{},{},{},{},{},{},{c}\n",
                            s.id,
                            a[0],
                            a[1],
                            a[2],
                            a[3].to_degrees(),
                            a[4].to_degrees(),
                            a[5].to_degrees()
                        );
                    }
                    write_atomic(&dir.join("truth.csv"), text.as_bytes())?;
                }
                None => write_project_output(out.as_deref(), &project)?,
            }
            Ok(OK)
        }
        what @ (SimulateCommand::Scenario { .. } | SimulateCommand::Mesh { .. }) => {
            super::simulate_distorted::run(what)
        }
        SimulateCommand::Example { seed, out } => {
            let project = generate_example_project(seed);
            write_project_output(out.as_deref(), &project)?;
            Ok(OK)
        }
    }
}
