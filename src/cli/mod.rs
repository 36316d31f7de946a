//! The `boresight` command line. Exit codes (CONVENTIONS): 0 done; 1 the work ran but a result
//! is not trustworthy (reason on stderr); 2 bad input or usage (file:line:column on stderr), and
//! then nothing on disk has changed.

mod capture;
mod commands;
pub(crate) mod evaluate;
pub(crate) mod in_situ;
mod simulate_distorted;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Calibrate the poses of angle-of-arrival sensors from a tag at surveyed points.
#[derive(Debug, Parser)]
#[command(name = "boresight", version, about, long_about = None, after_help = AFTER_HELP)]
pub struct Cli {
    /// A project file to open in the desktop app (without one, and without a subcommand, the
    /// app opens the embedded example).
    pub project: Option<PathBuf>,
    /// The desktop app: write how long each frame's app code took to this CSV file at exit
    /// (frame,start_s,duration_ms,busy).
    #[arg(long, value_name = "FILE")]
    pub frame_log: Option<PathBuf>,
    /// The desktop app: connect to this live-capture source at start (mqtt://HOST[:PORT],
    /// serial:PATH[@BAUD], replay:LOG[@SPEED]; docs/live-capture.md).
    #[arg(long, value_name = "SOURCE")]
    pub capture: Option<String>,
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
}

const AFTER_HELP: &str = "Examples:
  boresight                       (the desktop app on the embedded example)
  boresight site.ron              (the desktop app on a project)
  boresight calibrate --example
  boresight calibrate --points points.csv --sensors sensors.csv --aoa aoa.csv --out solved.csv
  boresight calibrate --points p.csv --sensors s.csv --aoa a.csv --visits v.csv --fix \"x y z\" --json
  boresight import --points p.csv --sensors s.csv --aoa a.csv --out site.ron
  boresight import --into site.ron --points p2.csv --aoa a2.csv --visits v2.csv --role test
  boresight export site.ron --format json --out sensors.json
  boresight evaluate site.ron --poses solved.csv
  boresight report site.ron --out report.html
  boresight simulate monte-carlo --runs 1000
  boresight site.ron --capture mqtt://gateway.local   (the app, connected to the locators' broker)
  boresight capture site.ron --source serial:/dev/ttyACM0 --at-point P03 --seconds 30

Exit codes: 0 done, 1 a pose is not trustworthy, 2 bad input (nothing written).";

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve every sensor's pose and print the result (or write it with --out / --json).
    Calibrate(CalibrateArgs),
    /// Read CSV files into a project file.
    Import(ImportArgs),
    /// Write the sensor configuration (solved poses) of a project as CSV or JSON.
    Export(ExportArgs),
    /// Positioning accuracy per calibration method: locate the tag at test points (or leave
    /// each calibration point out) and print XY/3D error percentiles.
    Evaluate(EvaluateArgs),
    /// Write the calibration report: one self-contained HTML file (site plan, per-sensor fits
    /// and residuals, CDFs, accuracy and verdict, poses with σ, provenance) to hand over.
    Report(ReportArgs),
    /// Simulations: the Monte Carlo accuracy study, or regenerate the example project.
    Simulate(SimulateArgs),
    /// Record live samples of the tag standing at one point into a project (MQTT, serial, or
    /// a replayed log), then save it.
    Capture(CaptureArgs),
}

/// `capture` options.
#[derive(Debug, Args)]
pub struct CaptureArgs {
    /// The project file to record into (saved atomically afterwards, or to --out).
    pub project: PathBuf,
    /// Where the samples come from: mqtt://HOST[:PORT][/TOPIC], serial:PATH[@BAUD] or
    /// replay:LOG[@SPEED] (docs/live-capture.md).
    #[arg(long, value_name = "SOURCE")]
    pub source: String,
    /// The point the tag stands on.
    #[arg(long, value_name = "POINT")]
    pub at_point: String,
    /// Record for this many seconds (counted from the first sample); a replayed log also
    /// ends at its end.
    #[arg(long, value_name = "S")]
    pub seconds: f64,
    /// The tag to record (required when several are heard).
    #[arg(long, value_name = "ID")]
    pub tag: Option<String>,
    /// Save to this file instead of the project file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `report` options.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The project file (.ron).
    #[arg(required_unless_present = "example")]
    pub project: Option<PathBuf>,
    /// Report on the embedded example project.
    #[arg(long, conflicts_with = "project")]
    pub example: bool,
    /// The HTML file to write (atomically).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Leave out the positioning-accuracy evaluation (it locates the tag at every held-out
    /// point with every pose set: the slow part on a large site).
    #[arg(long)]
    pub no_accuracy: bool,
}

/// What to read from a vendor log given as --aoa.
#[derive(Debug, Args, Default)]
pub struct VendorArgs {
    /// The tag whose angles to read from a vendor log (required when it holds several).
    #[arg(long, value_name = "ID")]
    pub tag: Option<String>,
    /// Every sample of the vendor log is at this point (a log recorded with the tag standing
    /// at one point; otherwise --visits assigns u-blox samples by time).
    #[arg(long, value_name = "POINT")]
    pub at_point: Option<String>,
}

impl VendorArgs {
    /// As the reader takes them.
    pub fn options(&self) -> crate::io::VendorOptions<'_> {
        crate::io::VendorOptions {
            tag: self.tag.as_deref(),
            point: self.at_point.as_deref(),
        }
    }
}

/// Where a site comes from: a project file, the embedded example, or CSV files.
#[derive(Debug, Args)]
pub struct SiteArgs {
    /// A project file (.ron).
    pub project: Option<PathBuf>,
    /// Use the embedded example project (the thesis's four-sensor experiment).
    #[arg(long, conflicts_with_all = ["project", "points"])]
    pub example: bool,
    /// Surveyed points (points.csv).
    #[arg(long, requires = "sensors", conflicts_with = "project")]
    pub points: Option<PathBuf>,
    /// Rough sensor poses (sensors.csv).
    #[arg(long, requires = "points")]
    pub sensors: Option<PathBuf>,
    /// Raw AOA samples: aoa.csv, or a vendor log recognised by its content (u-blox +UUDF
    /// events, Silicon Labs angle messages as `mosquitto_sub -v` prints them).
    #[arg(long, requires = "points")]
    pub aoa: Option<PathBuf>,
    /// Visits (visits.csv): assigns samples to points by time when aoa.csv (or tdoa.csv) has
    /// no point column.
    #[arg(long)]
    pub visits: Option<PathBuf>,
    #[command(flatten)]
    pub vendor: VendorArgs,
    /// Raw TDOA samples (tdoa.csv, CONVENTIONS): replaces the project's TDOA; with
    /// --points/--sensors it may stand alone (a TDOA-only site) or join --aoa.
    #[arg(long, value_name = "FILE")]
    pub tdoa: Option<PathBuf>,
    /// An internal-calibration wall mesh (mesh.csv): its correction map, named after the file,
    /// is added to the project and used by every sensor (or, with a `sensor` column, by the
    /// sensors it names) before aggregation.
    #[arg(long, value_name = "FILE")]
    pub correction_mesh: Option<PathBuf>,
    /// Use raw angles: ignore the project's correction maps.
    #[arg(long, conflicts_with = "correction_mesh")]
    pub no_correction: bool,
}

/// `evaluate` options.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    #[command(flatten)]
    pub site: SiteArgs,
    /// Parameters to hold fixed for every sensor when calibrating (e.g. "x y z").
    #[arg(long, value_name = "PARAMS")]
    pub fix: Option<String>,
    /// Saved pose sets (solved-pose CSV files) to compare, each named by its file stem.
    #[arg(long, value_name = "FILE")]
    pub poses: Vec<PathBuf>,
    /// Known tag height (m): fixes solve x and y only.
    #[arg(long, value_name = "M")]
    pub height: Option<f64>,
    /// Granularities to locate at, comma-separated or repeated: 0 (or "sample") one sample
    /// per sensor, a number of seconds a time window (robust aggregate of each sensor's samples
    /// in it; needs times), "dwell" all of a sensor's samples of one visit. The first one is
    /// the recommendation's.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "0,1,dwell",
        value_parser = crate::locate::Granularity::parse
    )]
    pub windows: Vec<crate::locate::Granularity>,
    /// Print the JSON report (with every fix) instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `calibrate` options.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub site: SiteArgs,
    /// Calibration method (default: the project's, else flexible).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Sample aggregator (default: the project's, else huber).
    #[arg(long, value_enum)]
    pub aggregator: Option<AggregatorArg>,
    /// Parameters to hold fixed for every sensor, added to each sensor's own (e.g. "x y z").
    #[arg(long, value_name = "PARAMS")]
    pub fix: Option<String>,
    /// Write the solved poses as CSV (CONVENTIONS "Solved poses").
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the full reports as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// The calibration: per-sensor AOA, or a configuration of the joint site adjustment
    /// (default: the project's, else chosen from the data).
    #[arg(long, value_enum, value_name = "KIND")]
    pub adjust: Option<AdjustArg>,
    /// Store the solved poses in the project file (project input only), with the settings they
    /// were solved with (including --fix, --method and --aggregator).
    #[arg(long, requires = "project")]
    pub save: bool,
    /// The in-situ correction (`--correction in-situ`).
    #[command(flatten)]
    pub in_situ: in_situ::InSituArgs,
}

/// `import` options.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// Add this recording to an existing project (its sensors are kept; points with the same
    /// id are updated, samples added) instead of starting a new one.
    #[arg(long, value_name = "PROJECT", conflicts_with_all = ["sensors", "fix", "name"])]
    pub into: Option<PathBuf>,
    /// Surveyed points (points.csv).
    #[arg(long)]
    pub points: PathBuf,
    /// Rough sensor poses (sensors.csv).
    #[arg(long, required_unless_present = "into")]
    pub sensors: Option<PathBuf>,
    /// Give every imported point this role (e.g. `test` for a walk recorded to check the
    /// calibration) instead of the file's.
    #[arg(long, value_enum)]
    pub role: Option<RoleArg>,
    /// Raw AOA samples (aoa.csv, or a u-blox / Silicon Labs log); a new project may have only
    /// --tdoa instead.
    #[arg(long, required_unless_present = "tdoa")]
    pub aoa: Option<PathBuf>,
    /// Visits (visits.csv), when aoa.csv has no point column.
    #[arg(long)]
    pub visits: Option<PathBuf>,
    #[command(flatten)]
    pub vendor: VendorArgs,
    /// Raw TDOA samples (tdoa.csv), stored with the AOA (replacing the project's TDOA).
    #[arg(long, value_name = "FILE")]
    pub tdoa: Option<PathBuf>,
    /// Parameters to hold fixed for every sensor (e.g. "x y z").
    #[arg(long, value_name = "PARAMS")]
    pub fix: Option<String>,
    /// Project name (default: the output file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// The project file to write (default with --into: that file).
    #[arg(long, value_name = "FILE", required_unless_present_any = ["into", "dry_run"])]
    pub out: Option<PathBuf>,
    /// Read and check everything, print what the project would hold and the warnings, and
    /// write nothing (a recording checked before it goes into a project; exit codes as usual).
    #[arg(long)]
    pub dry_run: bool,
}

/// Point roles on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RoleArg {
    /// Used to calibrate.
    Calibration,
    /// Used only to evaluate positioning accuracy.
    Test,
}

impl From<RoleArg> for crate::model::Role {
    fn from(r: RoleArg) -> Self {
        match r {
            RoleArg::Calibration => Self::Calibration,
            RoleArg::Test => Self::Test,
        }
    }
}

/// `export` options.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The project file.
    #[arg(required_unless_present = "example")]
    pub project: Option<PathBuf>,
    /// Use the embedded example project.
    #[arg(long, conflicts_with = "project")]
    pub example: bool,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: FormatArg,
    /// Output file (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// `--format silabs`: the site's positioning_config.json to update (its locators'
    /// coordinate and orientation; everything else kept).
    #[arg(long, value_name = "FILE")]
    pub base: Option<PathBuf>,
    /// `--format silabs`: export poses that are not `ok` too (they are left out otherwise).
    #[arg(long)]
    pub all: bool,
}

/// `simulate` subcommands.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Which simulation.
    #[command(subcommand)]
    pub what: SimulateCommand,
}

/// The simulations.
#[derive(Debug, Subcommand)]
pub enum SimulateCommand {
    /// Monte Carlo of the thesis scenario: 95 % errors vs thesis Tables 5.1/5.2 and the CRLB.
    MonteCarlo {
        /// Runs per cell.
        #[arg(long, default_value_t = 1000)]
        runs: usize,
        /// Seed.
        #[arg(long, default_value_t = 2010)]
        seed: u64,
        /// Point counts (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "15,7,4,3")]
        points: Vec<usize>,
        /// Noise levels in radians (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "0.01,0.02")]
        noise: Vec<f64>,
        /// Share of gross outliers among the samples (0–1).
        #[arg(long, default_value_t = 0.0)]
        outliers: f64,
        /// Residuals to minimise: angle (default) or the thesis's image-plane ones.
        #[arg(long, value_enum, default_value = "angle")]
        residuals: ResidualsArg,
        /// Print JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Convergence from rough starts far off, with and without the automatic initialisation
    /// (thesis scenario; cells 1 m/30°, 2 m/60°, 2 m/90°, 3 m/120°, 3 m/180° and no rough pose).
    Convergence {
        /// Runs per cell.
        #[arg(long, default_value_t = 1000)]
        runs: usize,
        /// Seed.
        #[arg(long, default_value_t = 2010)]
        seed: u64,
        /// Points of the thesis scenario (15, 7, 4 or 3).
        #[arg(long, default_value_t = 15)]
        points: usize,
        /// Angle noise (rad).
        #[arg(long, default_value_t = 0.01)]
        noise: f64,
    },
    /// Generate a large synthetic site (the benchmark site; a load test for the app).
    Site {
        /// Sensors.
        #[arg(long, default_value_t = 200)]
        sensors: usize,
        /// Points per sensor.
        #[arg(long, default_value_t = 30)]
        points: usize,
        /// Samples per (sensor, point).
        #[arg(long, default_value_t = 100)]
        samples: usize,
        /// Seed.
        #[arg(long, default_value_t = 2)]
        seed: u64,
        /// Every sensor that sees a point observes it (points shared by several sensors, so
        /// that tag fixes and `evaluate` are possible); default: each point seen by one sensor.
        #[arg(long)]
        shared: bool,
        /// Output file (default: stdout).
        #[arg(long, value_name = "FILE", conflicts_with = "csv_dir")]
        out: Option<PathBuf>,
        /// Write the site as CONVENTIONS CSV files instead (`points.csv`, `sensors.csv` with
        /// the rough poses, `aoa.csv` in degrees) into this directory (created if missing).
        #[arg(long, value_name = "DIR")]
        csv_dir: Option<PathBuf>,
        /// Every sensor's systematic angle error, applied to the true AOA before the noise:
        /// `none`, `radial:K1[,K2]` (image plane) or `wave:DEG` (non-radial).
        #[arg(long, default_value = "none", value_name = "MODEL")]
        distortion: String,
        /// Also simulate TDOA with this noise (m of range) between the sensors that see each
        /// point (cable offsets uniform in ±5 m, the first sensor's held at 0).
        #[arg(long, value_name = "M")]
        tdoa_noise: Option<f64>,
        /// Share of non-line-of-sight arrivals in the TDOA (0–1; each late by 0.5–3 m).
        #[arg(long, default_value_t = 0.0, requires = "tdoa_noise")]
        nlos: f64,
    },
    /// The 6-sensor hall of the pseudorange and hybrid calibrations: a tag walked through a
    /// 20 × 12 m hall (positions not surveyed) plus a few surveyed points; AOA and TDOA.
    Hall {
        /// Sensors (1–6).
        #[arg(long, default_value_t = 6)]
        sensors: usize,
        /// Walked tag positions (not surveyed).
        #[arg(long, default_value_t = 40)]
        walk: usize,
        /// Surveyed points (the gauge; 0–6).
        #[arg(long, default_value_t = 4)]
        surveyed: usize,
        /// AOA samples per (sensor, point); 0 for a TDOA-only site.
        #[arg(long, default_value_t = 10)]
        aoa_samples: usize,
        /// AOA noise per angle (rad).
        #[arg(long, default_value_t = 0.01)]
        aoa_noise: f64,
        /// TDOA noise (m of range); 0 for an AOA-only site.
        #[arg(long, default_value_t = 0.05)]
        tdoa_noise: f64,
        /// TDOA samples per (sensor, reference, point).
        #[arg(long, default_value_t = 10)]
        tdoa_samples: usize,
        /// Share of non-line-of-sight TDOA arrivals (0–1; each late by 0.5–3 m).
        #[arg(long, default_value_t = 0.0)]
        nlos: f64,
        /// Distance of each rough position from the truth (m).
        #[arg(long, default_value_t = 0.5)]
        rough_offset: f64,
        /// No rough poses at all (empty pose cells).
        #[arg(long)]
        no_rough: bool,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output project file (default: stdout).
        #[arg(long, value_name = "FILE", conflicts_with = "csv_dir")]
        out: Option<PathBuf>,
        /// Write CONVENTIONS CSV files (points, sensors, aoa, tdoa) and `truth.csv` (the true
        /// poses and cable offsets) into this directory instead.
        #[arg(long, value_name = "DIR")]
        csv_dir: Option<PathBuf>,
    },
    /// The thesis-like scenario (corner sensors over the 11 × 5 m area, 15 / 7 / 4 / 3 points)
    /// with distorted sensors: a site to try `calibrate --correction in-situ` on.
    Scenario {
        /// Sensors (1–4: the thesis's corner sensor, then the other corners).
        #[arg(long, default_value_t = 1)]
        sensors: usize,
        /// Points of the thesis scenario (15, 7, 4 or 3).
        #[arg(long, default_value_t = 15)]
        points: usize,
        /// Samples per (sensor, point).
        #[arg(long, default_value_t = 20)]
        samples: usize,
        /// Angle noise per sample (rad).
        #[arg(long, default_value_t = 0.01)]
        noise: f64,
        /// `none`, `radial:K1[,K2]` or `wave:DEG`.
        #[arg(long, default_value = "none", value_name = "MODEL")]
        distortion: String,
        /// Parameters every sensor holds fixed at the true value (e.g. "x y z").
        #[arg(long, value_name = "PARAMS")]
        fix: Option<String>,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output project file (default: stdout).
        #[arg(long, value_name = "FILE", conflicts_with = "csv_dir")]
        out: Option<PathBuf>,
        /// Write CONVENTIONS CSV files into this directory instead.
        #[arg(long, value_name = "DIR")]
        csv_dir: Option<PathBuf>,
    },
    /// An internal-calibration mesh (CONVENTIONS `mesh.csv`, degrees): a grid of true
    /// directions measured through a distortion, several noisy samples per node.
    Mesh {
        /// `none`, `radial:K1[,K2]` or `wave:DEG`.
        #[arg(long, default_value = "radial:0.05", value_name = "MODEL")]
        distortion: String,
        /// Half-width of the mesh in azimuth (deg; the thesis's mesh spans 85°).
        #[arg(long, default_value_t = 42.5)]
        azimuth: f64,
        /// Half-width of the mesh in elevation (deg; the thesis's spans 45°).
        #[arg(long, default_value_t = 22.5)]
        elevation: f64,
        /// Nodes per row (azimuth) and per column (elevation), e.g. "18,10".
        #[arg(long, value_delimiter = ',', default_value = "18,10")]
        nodes: Vec<usize>,
        /// Samples per node.
        #[arg(long, default_value_t = 10)]
        samples: usize,
        /// Angle noise per sample (deg).
        #[arg(long, default_value_t = 0.2)]
        noise: f64,
        /// Write a `sensor` column with this id (default: none, the mesh of every sensor).
        #[arg(long, value_name = "ID")]
        sensor: Option<String>,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file (default: stdout).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// Generate the example project (the thesis's external experiment).
    Example {
        /// Seed (the shipped example uses the default).
        #[arg(long, default_value_t = crate::sim::EXAMPLE_SEED)]
        seed: u64,
        /// Output file (default: stdout).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

/// `--method`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// The flexible calibration (thesis ch. 5.2).
    Flexible,
    /// Ubisense single point.
    SinglePoint,
    /// Ubisense multi-point median.
    MultiPointMedian,
}

/// `--adjust`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AdjustArg {
    /// hybrid with TDOA and AOA, tdoa with TDOA only, joint with AOA and unsurveyed points,
    /// else per-sensor.
    Auto,
    /// Each sensor from its own AOA at surveyed points (the thesis's flexible calibration).
    PerSensor,
    /// Pseudorange self-calibration (thesis 5.1): positions, cable offsets, tag positions.
    Tdoa,
    /// Cable offsets only, positions known (Ubisense's method).
    CableOffsets,
    /// TDOA, then AOA orientations, then one joint adjustment (thesis ch. 6).
    Hybrid,
    /// One joint adjustment of all terms from the rough poses.
    Joint,
}

impl From<AdjustArg> for crate::model::Adjustment {
    fn from(a: AdjustArg) -> Self {
        match a {
            AdjustArg::Auto => Self::Auto,
            AdjustArg::PerSensor => Self::PerSensor,
            AdjustArg::Tdoa => Self::Tdoa,
            AdjustArg::CableOffsets => Self::CableOffsets,
            AdjustArg::Hybrid => Self::Hybrid,
            AdjustArg::Joint => Self::Joint,
        }
    }
}

/// `--aggregator`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AggregatorArg {
    /// Median filter (the thesis).
    Median,
    /// Huber M-estimate.
    Huber,
}

/// `--residuals`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ResidualsArg {
    /// Angle-weighted image-plane residuals (maximum likelihood).
    Angle,
    /// Plain image-plane residuals (thesis eq. 5.19).
    ImagePlane,
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// CONVENTIONS solved-pose CSV.
    Csv,
    /// CONVENTIONS solved-pose JSON.
    Json,
    /// The Silicon Labs positioning configuration (locators' coordinate and orientation).
    Silabs,
}

/// Parses the arguments and runs; the exit code follows CONVENTIONS.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    ExitCode::from(commands::run(cli))
}
