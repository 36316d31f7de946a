//! The plain-text tables and notes that `boresight calibrate` and `boresight evaluate` print,
//! which the calibration report ([`crate::report`]) also embeds verbatim: one source for both,
//! so a number in the report is the very string the command line prints. The tables are
//! fixed-width rows of unpadded cells (`*_cells`, with their `*_COLUMNS` header), so the
//! report can lay out the same cells as HTML.
//!
//! Above the solvers, positioning and the calibration; below the command line and the report.

pub mod accuracy;
pub mod in_situ;
pub mod table;
