//! Angle corrections applied to raw samples before aggregation (thesis ch. 5.2.4).
//!
//! AOA sensors have systematic angle errors like a camera lens: radial, strongest at the edge
//! of the field of view (thesis Fig. 5.10/5.11). A **correction map** removes them: an
//! antenna's wall mesh was surveyed (true directions) and measured (what the sensor reported);
//! the correction `true − measured` is interpolated linearly between the mesh's nodes
//! ([`MeshMap`], triangulated by [`delaunay`]). A map belongs to an antenna model, not to one
//! installation: the project holds named maps ([`crate::model::CorrectionMap`]) and each
//! sensor names the one it uses. [`Corrections`] applies them — one place, used by the
//! aggregation behind every calibration, by the positioning epochs and by the app's views — so
//! everything downstream sees corrected angles.
//!
//! The in-situ correction (a smooth model fitted with the poses) is a solve; it lives in
//! [`crate::solve`] and uses the same image-plane conventions; its model,
//! [`RadialCorrection`], is here. [`Distortion`] is the forward
//! model simulations use to make distorted data with a known truth.

mod corrections;
pub mod delaunay;
mod distortion;
mod error;
mod mesh_map;
mod radial;

pub use corrections::{BadMap, CorrectedColumns, Corrections};
pub use distortion::Distortion;
pub use error::MapError;
pub use mesh_map::{Corrected, MeshMap};
pub use radial::{MAX_RADIAL_TERMS, RadialCorrection};
