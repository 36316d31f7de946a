//! What the app remembers between sessions (eframe persistence): the recent files and the
//! user's view choices that belong to the app, not to a project.
//!
//! eframe keeps a key–value store (on Linux `~/.local/share/boresight/app.ron`, see
//! docs/file-formats.md); the app's settings are one RON value under [`AppSettings::KEY`], next to
//! eframe's own window size and egui's memory (panel sizes, window positions). The project
//! itself is never stored here: unsaved work is the recovery file's ([`super::Recovery`]).
//!
//! Every field has a default (`#[serde(default)]`) and unknown fields are ignored, so settings
//! written by an older or newer Boresight load; the choices are stored by name (not as Rust
//! enums), and a name this version does not know reads as the default. A value that does not
//! parse at all gives the defaults: stored settings can never stop the app from starting.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::views::{SensorSort, SiteProjection, TableTab};

/// The app's remembered settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AppSettings {
    /// Project files opened or saved, most recent first.
    pub recent_projects: Vec<PathBuf>,
    /// Data files (CSV, vendor logs) imported, most recent first.
    pub recent_data: Vec<PathBuf>,
    /// The bottom panel's tab: "sensors", "points" or "accuracy".
    pub tab: String,
    /// The site view: "plan" or "elevation".
    pub site_projection: String,
    /// The site view hides its key.
    pub site_hide_key: bool,
    /// The site view hides the Accuracy tab's fixes.
    pub site_hide_fixes: bool,
    /// The image plane draws residual vectors this many times their length (1, 10 or 100).
    pub residual_scale: f64,
    /// The image plane shows the test points.
    pub show_test_points: bool,
    /// The image plane shows its key.
    pub show_image_key: bool,
    /// The lower right shows the cost per step rather than the TDOA residuals.
    pub show_cost: bool,
    /// The sensors table's order: "project", "status", "id" or "rms".
    pub sensor_sort: String,
}

impl Default for AppSettings {
    fn default() -> Self {
        Self {
            recent_projects: Vec::new(),
            recent_data: Vec::new(),
            tab: tab_name(TableTab::default()).into(),
            site_projection: projection_name(SiteProjection::default()).into(),
            site_hide_key: false,
            site_hide_fixes: false,
            residual_scale: 1.0,
            show_test_points: true,
            show_image_key: true,
            show_cost: false,
            sensor_sort: sort_name(SensorSort::default()).into(),
        }
    }
}

/// The residual magnifications the image plane offers.
pub const RESIDUAL_SCALES: [f64; 3] = [1.0, 10.0, 100.0];

impl AppSettings {
    /// The storage key.
    pub const KEY: &'static str = "boresight";

    /// The settings in `storage`; the defaults when there are none or they do not parse.
    pub fn load(storage: &dyn eframe::Storage) -> Self {
        storage
            .get_string(Self::KEY)
            .map_or_else(Self::default, |text| Self::from_ron(&text))
    }

    /// Writes the settings to `storage` (eframe flushes it to disk).
    pub fn store(&self, storage: &mut dyn eframe::Storage) {
        if let Ok(text) = ron::to_string(self) {
            storage.set_string(Self::KEY, text);
        }
    }

    /// Parses stored settings; the defaults when the text does not parse.
    pub fn from_ron(text: &str) -> Self {
        ron::from_str::<Self>(text).unwrap_or_default().sanitised()
    }

    /// Values out of range (a hand-edited file) back to their defaults.
    fn sanitised(mut self) -> Self {
        if !RESIDUAL_SCALES.contains(&self.residual_scale) {
            self.residual_scale = 1.0;
        }
        self
    }

    /// The tab (the default for a name not known).
    pub fn table_tab(&self) -> TableTab {
        [TableTab::Sensors, TableTab::Points, TableTab::Accuracy]
            .into_iter()
            .find(|t| tab_name(*t) == self.tab)
            .unwrap_or_default()
    }

    /// The site view's projection (the default for a name not known).
    pub fn projection(&self) -> SiteProjection {
        [SiteProjection::Plan, SiteProjection::Elevation]
            .into_iter()
            .find(|p| projection_name(*p) == self.site_projection)
            .unwrap_or_default()
    }

    /// The sensors table's order (the default for a name not known).
    pub fn sort(&self) -> SensorSort {
        [
            SensorSort::Project,
            SensorSort::Status,
            SensorSort::Id,
            SensorSort::Rms,
        ]
        .into_iter()
        .find(|s| sort_name(*s) == self.sensor_sort)
        .unwrap_or_default()
    }
}

/// The stored name of a tab.
pub fn tab_name(tab: TableTab) -> &'static str {
    match tab {
        TableTab::Sensors => "sensors",
        TableTab::Points => "points",
        TableTab::Accuracy => "accuracy",
    }
}

/// The stored name of a projection.
pub fn projection_name(p: SiteProjection) -> &'static str {
    match p {
        SiteProjection::Plan => "plan",
        SiteProjection::Elevation => "elevation",
    }
}

/// The stored name of a sensor order.
pub fn sort_name(s: SensorSort) -> &'static str {
    match s {
        SensorSort::Project => "project",
        SensorSort::Status => "status",
        SensorSort::Id => "id",
        SensorSort::Rms => "rms",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_ron() {
        let s = AppSettings {
            recent_projects: vec![PathBuf::from("/a/site.ron")],
            tab: "points".into(),
            site_projection: "elevation".into(),
            residual_scale: 100.0,
            show_test_points: false,
            sensor_sort: "rms".into(),
            ..AppSettings::default()
        };
        let text = ron::to_string(&s).unwrap_or_default();
        assert_eq!(AppSettings::from_ron(&text), s);
        assert_eq!(s.table_tab(), TableTab::Points);
        assert_eq!(s.projection(), SiteProjection::Elevation);
        assert_eq!(s.sort(), SensorSort::Rms);
    }

    #[test]
    fn older_newer_and_broken_settings_load() {
        // A field this version does not know, and the rest missing: defaults for the rest.
        let newer = AppSettings::from_ron("(tab: \"accuracy\", theme: \"dark\", zoom: 3)");
        assert_eq!(newer.table_tab(), TableTab::Accuracy);
        assert_eq!(newer.residual_scale, 1.0);
        assert!(newer.show_test_points);
        // A name not known, a value out of range: their defaults.
        let odd = AppSettings::from_ron("(tab: \"plots\", residual_scale: 7.0)");
        assert_eq!(odd.table_tab(), TableTab::Sensors);
        assert_eq!(odd.residual_scale, 1.0);
        // Not RON, or the wrong type: all defaults.
        assert_eq!(AppSettings::from_ron("{not ron"), AppSettings::default());
        assert_eq!(
            AppSettings::from_ron("(show_cost: \"yes\")"),
            AppSettings::default()
        );
    }
}
