//! Files: the CSV interchange formats of CONVENTIONS.md, the RON project file, and the solved
//! pose outputs. Every parse error names the file, line and column; nothing is written unless
//! everything was read, and every write is atomic (a temporary file renamed over the target).

mod aoa;
mod aoa_fast;
mod atomic;
mod csv;
mod decimal;
mod error;
mod file_access;
mod import;
mod mesh_csv;
mod output;
mod pose_set;
mod progress;
mod project_file;
pub mod reference;
mod series_stream;
mod site_csv;
mod tdoa_csv;
mod vendor_config;
mod vendor_log;
mod writeback;

pub use atomic::{Staged, commit_all, stage, stage_with, write_atomic};
pub use csv::{CsvField, CsvRecord, CsvTable, csv_field, parse_csv, parse_csv_bytes};
/// The sample reader's number parser, for the `io_csv` benchmark.
#[doc(hidden)]
pub use decimal::parse_plain;
pub use error::{IoError, Located, Warning};
pub use file_access::{
    mark_ui_thread, note as note_file_access, read_text, take_ui_thread_accesses,
};
pub use import::{
    Imported, MergeMode, PointMerge, SitePaths, Visit, import_run, import_run_with, import_site,
    import_site_to_file, import_site_to_file_tuned, import_site_with, import_tdoa, merge_points,
    read_aoa, read_aoa_any, read_aoa_fast_only, read_aoa_with, read_aoa_with_block_size,
    read_points, read_sensors, read_visits,
};
pub use mesh_csv::{MeshImport, read_mesh};
pub use output::{
    SOLVED_CSV_HEADER, SolvedRow, push_solved_row, solved_csv, solved_json, solved_json_value,
};
pub use pose_set::{name_pose_sets, read_pose_set};
pub use progress::Progress;
pub use project_file::{
    FORMAT_VERSION, OLDEST_FORMAT_VERSION, check_savable, load_project, load_project_with,
    parse_project, project_to_string, save_project, save_project_with, write_project,
};
pub use site_csv::write_site_csv;
pub use tdoa_csv::read_tdoa;
pub use vendor_config::{
    pose_from_silabs, silabs_locator, silabs_orientation_deg, silabs_positioning_config,
};
pub(crate) use vendor_log::stream_log;
pub use vendor_log::{
    MessageError, MessagePlace, SILABS_ANGLE_TOPIC, VendorFormat, VendorMessage, VendorOptions,
    VendorSample, boresight_to_silabs, boresight_to_ublox, parse_silabs_message, parse_ublox_line,
    read_vendor_log, silabs_to_boresight, sniff_vendor_format, ublox_to_boresight,
};
