//! The calibration report: one self-contained HTML file to hand over with a site's calibration
//! (`boresight report site.ron --out report.html`, the app's File → Export report…).
//!
//! It holds what an installer or a reviewer needs to judge the poses without Boresight: the
//! data's provenance and the settings, the site plan, per sensor the image-plane fit and the
//! residuals, the residual CDFs, the positioning accuracy and its verdict, every pose with the
//! 1-σ of each parameter, what was held fixed, and each sensor's status with its reason.
//!
//! Nothing is computed differently from the command line: the calibration is that of
//! `calibrate` (per sensor, or the site adjustment the project resolves to), the tables are
//! made of the very cells `calibrate` and `evaluate` print ([`crate::text`]: its
//! `calibration_cells`, `adjustment_cells`, `accuracy_cells`, `evaluation_notes`, which also
//! print the command line's tables), the accuracy is [`crate::locate::evaluate`] with
//! `evaluate`'s default options, and the CDFs are [`crate::stats::cdf_steps`], as the app draws
//! them. The report sits just below the command line and the app, which name it; it names
//! neither.
//!
//! The file needs nothing else: the CSS is inline, the plots are inline SVG written here
//! ([`svg`]), there is no script; a print style sheet puts sections on their own pages, on
//! white. On a large site the per-sensor plots are limited to [`PLOTTED_SENSORS_MAX`] sensors
//! (the ones not `ok` first, then the largest RMS residual), while every table lists every
//! sensor.
//!
//! Elements carrying numbers have stable ids and `data-` attributes so that tests (and other
//! tools) can read them back: `tr[data-sensor]` rows of `#poses` with `td[data-col]` cells
//! named by the `calibrate` table's header, `tr[data-method]` rows of `#accuracy`, `#verdict`,
//! `#calibrate-table` (the `calibrate` text verbatim).

mod html;
mod plots;
pub mod svg;

use std::path::{Path, PathBuf};

use crate::calibrate::SiteAdjustment;
use crate::locate::Evaluation;
use crate::model::{Adjustment, Project};
use crate::solve::in_situ::InSituGroup;
use crate::solve::{SiteCalibration, SiteData};

/// Per-sensor plots are drawn for at most this many sensors.
pub const PLOTTED_SENSORS_MAX: usize = 40;

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The site adjustment the project asks for cannot run on its data.
    #[error("the site adjustment cannot run: {0}")]
    Adjustment(String),
    /// The project has no sensor.
    #[error("the project has no sensor: nothing to report")]
    NoSensors,
}

/// Where the report's data came from.
#[derive(Debug, Clone, Default)]
pub struct Provenance {
    /// The project file, when the project came from one.
    pub project_file: Option<PathBuf>,
    /// When the report was made, as shown (UTC).
    pub generated_utc: String,
    /// Which program made it (`boresight 0.1.0`).
    pub generator: String,
}

impl Provenance {
    /// The provenance of a project read from `file` (none: the embedded example or CSV
    /// files), made now.
    pub fn now(file: Option<&Path>) -> Self {
        Self {
            project_file: file.map(Path::to_path_buf),
            generated_utc: utc_now(),
            generator: format!("boresight {}", env!("CARGO_PKG_VERSION")),
        }
    }
}

/// Everything a report shows, computed.
#[derive(Debug, Clone)]
pub struct Report {
    /// The project as calibrated.
    pub project: Project,
    /// Its aggregated measurements.
    pub data: SiteData,
    /// The per-sensor calibration (with a site adjustment: the per-sensor start it used).
    pub calibration: SiteCalibration,
    /// The site adjustment, when the project resolves to one (its poses are those reported).
    pub adjustment: Option<SiteAdjustment>,
    /// The in-situ correction groups, when the project fits one.
    pub in_situ: Vec<InSituGroup>,
    /// The positioning accuracy (`evaluate` with its default options), unless skipped.
    pub evaluation: Option<Evaluation>,
    /// Where it came from.
    pub provenance: Provenance,
}

impl Report {
    /// Calibrates `project` as `calibrate` does with the project's own settings (per sensor
    /// with the in-situ correction it asks for, or the site adjustment it resolves to) and,
    /// with `accuracy`, evaluates the positioning accuracy as `evaluate` does.
    pub fn compute(
        project: Project,
        provenance: Provenance,
        accuracy: bool,
    ) -> Result<Self, ReportError> {
        if project.sensors.is_empty() {
            return Err(ReportError::NoSensors);
        }
        let data = SiteData::aggregate(&project);
        let mut calibration = SiteCalibration::from_data(&project, &data);
        let mut adjustment = None;
        let mut in_situ = Vec::new();
        if crate::calibrate::resolve(&project) != Adjustment::PerSensor {
            match crate::calibrate::adjust_site(&project, &data, &calibration) {
                Ok(a) => adjustment = a,
                Err(e) => return Err(ReportError::Adjustment(e.to_string())),
            }
        } else {
            // As `calibrate` (its default of one radial term).
            in_situ =
                crate::solve::in_situ::calibrate_in_situ(&project, &data, &mut calibration, 1);
        }
        Ok(Self::from_parts(
            project,
            data,
            calibration,
            adjustment,
            in_situ,
            accuracy,
            provenance,
        ))
    }

    /// A report of a calibration already made (the app's): evaluates the accuracy with
    /// `accuracy` as `evaluate` does.
    pub fn from_parts(
        project: Project,
        data: SiteData,
        calibration: SiteCalibration,
        adjustment: Option<SiteAdjustment>,
        in_situ: Vec<InSituGroup>,
        accuracy: bool,
        provenance: Provenance,
    ) -> Self {
        let evaluation = accuracy.then(|| {
            crate::locate::evaluate(&project, &data, &[], &crate::locate::EvalOptions::default())
        });
        Self {
            project,
            data,
            calibration,
            adjustment,
            in_situ,
            evaluation,
            provenance,
        }
    }

    /// The report as one self-contained HTML document.
    pub fn to_html(&self) -> String {
        html::render(self)
    }
}

/// The current time as `YYYY-MM-DD HH:MM UTC` (from the system clock; no time zone data).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_text(secs)
}

/// `secs` since 1970 as `YYYY-MM-DD HH:MM UTC` (proleptic Gregorian calendar, H. Hinnant's
/// days-from-civil inverse).
pub fn utc_text(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_text_is_the_calendar_date() {
        assert_eq!(utc_text(0), "1970-01-01 00:00 UTC");
        // 2026-12-18 02:49 UTC.
        assert_eq!(utc_text(1_797_562_140), "2026-12-18 02:49 UTC");
        assert_eq!(utc_text(951_782_400), "2000-02-29 00:00 UTC");
    }
}
