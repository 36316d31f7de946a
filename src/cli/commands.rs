use std::io::Write;
use std::path::{Path, PathBuf};

#[cfg(not(feature = "gui"))]
use clap::CommandFactory;

use crate::aggregate::Aggregator;
use crate::io::{
    IoError, SitePaths, Warning, commit_all, import_run, import_site, load_project, read_mesh,
    save_project, solved_csv, solved_json, stage, stage_with, write_atomic, write_project,
};
use crate::model::{FixedParams, Project};
use crate::sim::{
    McConfig, example_project, format_table, generate_example_project, run_monte_carlo,
};
use crate::solve::{Method, SiteCalibration, SiteData};

use super::table::calibration_table;
use super::{
    AggregatorArg, CalibrateArgs, Cli, Command, EvaluateArgs, ExportArgs, FormatArg, ImportArgs,
    MethodArg, SimulateCommand, SiteArgs,
};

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
        Some(Command::Simulate(args)) => simulate(args.what),
        None => return open_app(cli.project, cli.frame_log),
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
fn open_app(project: Option<std::path::PathBuf>, frame_log: Option<std::path::PathBuf>) -> u8 {
    crate::app::run(project, frame_log)
}

#[cfg(not(feature = "gui"))]
fn open_app(project: Option<std::path::PathBuf>, _frame_log: Option<std::path::PathBuf>) -> u8 {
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
            let imported = import_site(&paths, &name)?;
            print_warnings(&imported.warnings);
            Ok((imported.project, None))
        }
        _ => Err(IoError::parse(
            "<command line>",
            1,
            1,
            "give a project file, --example, or --points, --sensors and --aoa",
        )),
    }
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
        super::evaluate::evaluation_table(&project, &e)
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
    super::in_situ::configure(&args.in_situ, &mut project);
    let data = SiteData::aggregate(&project);
    let mut cal = SiteCalibration::from_data(&project, &data);
    let in_situ = super::in_situ::run(&args.in_situ, &project, &data, &mut cal);
    // Everything that can fail on input has been read. Write every output to its temporary
    // file first and rename them only when all were written: on any failure (exit 2) nothing
    // on disk has changed. `--save` stores the solution with the settings it was solved with
    // (including --fix / --method / --aggregator).
    let stdout_text = if args.json {
        super::in_situ::json_text(&project, &cal, &data, &in_situ)
    } else {
        calibration_table(&project, &cal)
            + &super::table::correction_lines(&data)
            + &super::in_situ::table(&in_situ)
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

fn import(args: &ImportArgs) -> Result<u8, IoError> {
    let role = args.role.map(Into::into);
    let (out, imported) = match (&args.into, &args.sensors) {
        (Some(into), _) => {
            let project = load_project(into)?;
            let imported = import_run(
                &project,
                &args.points,
                &args.aoa,
                args.visits.as_deref(),
                role,
            )?;
            (args.out.clone().unwrap_or_else(|| into.clone()), imported)
        }
        (None, Some(sensors)) => {
            let Some(out) = args.out.clone() else {
                return Err(IoError::parse("<command line>", 1, 1, "--out is required"));
            };
            let paths = SitePaths {
                points: args.points.clone(),
                sensors: sensors.clone(),
                aoa: args.aoa.clone(),
                visits: args.visits.clone(),
            };
            let fix = fixed_arg(args.fix.as_deref())?;
            let name = args.name.clone().unwrap_or_else(|| {
                out.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let mut imported = import_site(&paths, &name)?;
            for s in &mut imported.project.sensors {
                s.fixed = s.fixed.union(fix);
            }
            if let Some(role) = role {
                for p in &mut imported.project.points {
                    p.role = role;
                }
            }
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
    save_project(&out, &imported.project)?;
    let p = &imported.project;
    eprintln!(
        "boresight: wrote {}: {} sensors, {} points ({} test), {} samples in {} (sensor, point) pairs",
        out.display(),
        p.sensors.len(),
        p.points.len(),
        p.points
            .iter()
            .filter(|p| p.role == crate::model::Role::Test)
            .count(),
        p.sample_count(),
        p.samples.len()
    );
    Ok(OK)
}

fn export(args: &ExportArgs) -> Result<u8, IoError> {
    let project = match &args.project {
        Some(path) if !args.example => load_project(path)?,
        _ => example_project()?,
    };
    let data = SiteData::aggregate(&project);
    let cal = SiteCalibration::from_data(&project, &data);
    let text = match args.format {
        FormatArg::Csv => solved_csv(&project, &cal),
        FormatArg::Json => solved_json(&project, &cal, Some(&data)) + "\n",
    };
    write_output(args.out.as_deref(), &text)?;
    Ok(report_untrustworthy(&cal))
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
        } => {
            let distortion = super::simulate_distorted::distortion_arg(&distortion)?;
            let project = if shared {
                crate::sim::large_site_shared_distorted(sensors, points, samples, seed, &distortion)
            } else {
                crate::sim::large_site_distorted(sensors, points, samples, seed, &distortion)
            };
            match csv_dir {
                Some(dir) => {
                    std::fs::create_dir_all(&dir).map_err(|e| IoError::io(&dir, e))?;
                    crate::io::write_site_csv(&project, &dir)?;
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
