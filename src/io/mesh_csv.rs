//! Reading `mesh.csv` (CONVENTIONS "mesh.csv"): an internal-calibration wall mesh, the true
//! directions a total station surveyed and what the sensor measured there,
//!
//! ```text
//! azimuth_true,elevation_true,azimuth,elevation[,sensor]
//! ```
//!
//! in degrees (or `_rad` columns). Rows with the same true direction (and sensor) are samples
//! of one node: the node's measured direction is their median, its spread `1.4826 · MAD`.
//! Without a `sensor` column the file describes the antenna of every sensor and becomes one map
//! named after the file; with one, each sensor's rows become that sensor's own map
//! (`<name>/<sensor>`). The map is built ([`crate::correction::MeshMap`]) while reading, so a
//! mesh that cannot correct anything — fewer than three non-collinear nodes, two nodes measured
//! at one direction but surveyed at two, a map that folds over — is refused here with the
//! file and line of the nodes at fault, and nothing is returned.

use std::collections::HashMap;
use std::path::Path;

use crate::correction::{MapError, MeshMap};
use crate::model::{CorrectionMap, MeshNode, Project};

use super::csv::{CsvTable, read_table};
use super::{IoError, Warning};

/// A mesh file read and checked: its maps and which sensor uses which.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshImport {
    /// The maps (one without a `sensor` column, else one per sensor).
    pub maps: Vec<CorrectionMap>,
    /// `(sensor id, map name)`; empty when the map is for every sensor.
    pub assignments: Vec<(String, String)>,
    /// Rows read.
    pub rows: usize,
    /// Ignored columns and the like.
    pub warnings: Vec<Warning>,
}

impl MeshImport {
    /// The project with these maps added (replacing maps of the same name) and assigned: to
    /// every sensor when the mesh had no `sensor` column, else to the sensors it names.
    pub fn applied_to(&self, project: &Project) -> Project {
        let mut p = project.clone();
        for m in &self.maps {
            p.correction_maps.retain(|old| old.name != m.name);
            p.correction_maps.push(m.clone());
        }
        if self.assignments.is_empty() {
            if let Some(m) = self.maps.first() {
                for s in &mut p.sensors {
                    s.correction = Some(m.name.clone());
                }
            }
        } else {
            for (sensor, map) in &self.assignments {
                if let Some(s) = p.sensors.iter_mut().find(|s| &s.id == sensor) {
                    s.correction = Some(map.clone());
                }
            }
        }
        p
    }
}

/// One sensor's nodes ("" without a sensor column), keyed by their exact true direction.
type SensorRows = (String, Vec<NodeRows>, HashMap<[u64; 2], usize>);

/// One node as read: its samples and the line of its first row.
struct NodeRows {
    true_deg: [f64; 2],
    first_line: usize,
    azimuth_deg: Vec<f64>,
    elevation_deg: Vec<f64>,
}

/// Reads and checks `path`; `name` names the map(s); sensor ids are checked against
/// `project` when the file has a `sensor` column.
pub fn read_mesh(path: &Path, name: &str, project: &Project) -> Result<MeshImport, IoError> {
    mesh_from_table(&read_table(path)?, name, project)
}

fn mesh_from_table(t: &CsvTable, name: &str, project: &Project) -> Result<MeshImport, IoError> {
    let radians = t.column("azimuth_rad").is_some() || t.column("azimuth_true_rad").is_some();
    let names: [&str; 4] = if radians {
        [
            "azimuth_true_rad",
            "elevation_true_rad",
            "azimuth_rad",
            "elevation_rad",
        ]
    } else {
        ["azimuth_true", "elevation_true", "azimuth", "elevation"]
    };
    let mut known: Vec<&str> = names.to_vec();
    known.push("sensor");
    let warnings = t.unknown_columns(&known);
    let cols = [
        t.required(names[0])?,
        t.required(names[1])?,
        t.required(names[2])?,
        t.required(names[3])?,
    ];
    let c_sensor = t.column("sensor");
    let to_deg = |v: f64| if radians { v.to_degrees() } else { v };
    // Per sensor ("" without a sensor column), nodes keyed by their exact true direction.
    let mut groups: Vec<SensorRows> = Vec::new();
    for row in &t.rows {
        let mut v = [0.0; 4];
        for k in 0..4 {
            let (lo, hi): (f64, f64) = if k % 2 == 0 {
                (-180.0, 180.0)
            } else {
                (-90.0, 90.0)
            };
            let (lo, hi) = if radians {
                (lo.to_radians(), hi.to_radians())
            } else {
                (lo, hi)
            };
            v[k] = to_deg(t.number_in(row, cols[k], names[k], lo, hi)?);
        }
        let sensor = match c_sensor {
            Some(c) => {
                let f = t.field(row, c);
                if f.text.trim().is_empty() {
                    return Err(t.error(&f, "empty sensor id"));
                }
                if project.sensor_index(f.text.trim()).is_none() {
                    return Err(t.error(
                        &f,
                        format!("unknown sensor '{}' (not in the project)", f.text.trim()),
                    ));
                }
                f.text.trim().to_owned()
            }
            None => String::new(),
        };
        let g = match groups.iter().position(|(s, _, _)| *s == sensor) {
            Some(g) => g,
            None => {
                groups.push((sensor, Vec::new(), HashMap::new()));
                groups.len() - 1
            }
        };
        let (_, nodes, index) = &mut groups[g];
        let key = [v[0].to_bits(), v[1].to_bits()];
        let k = *index.entry(key).or_insert_with(|| {
            nodes.push(NodeRows {
                true_deg: [v[0], v[1]],
                first_line: row.line,
                azimuth_deg: Vec::new(),
                elevation_deg: Vec::new(),
            });
            nodes.len() - 1
        });
        nodes[k].azimuth_deg.push(v[2]);
        nodes[k].elevation_deg.push(v[3]);
    }
    let header_line = t.header.line;
    if groups.is_empty() {
        return Err(IoError::parse(
            &t.file,
            header_line,
            1,
            "the mesh has no rows",
        ));
    }
    let mut maps = Vec::new();
    let mut assignments = Vec::new();
    for (sensor, nodes, _) in &groups {
        let map_name = if sensor.is_empty() {
            name.to_owned()
        } else {
            format!("{name}/{sensor}")
        };
        let map = CorrectionMap {
            name: map_name.clone(),
            nodes: nodes.iter().map(node_of).collect(),
            source: Some(t.file.display().to_string()),
        };
        if let Err(e) = MeshMap::build(&map) {
            let lines: Vec<usize> = match &e {
                MapError::DuplicateNode { first, second } => vec![*first, *second],
                MapError::Folds { nodes: n } => n.to_vec(),
                _ => Vec::new(),
            }
            .iter()
            .map(|&i| nodes[i].first_line)
            .collect();
            let line = lines.first().copied().unwrap_or(header_line);
            let whose = if sensor.is_empty() {
                String::new()
            } else {
                format!("sensor '{sensor}': ")
            };
            let at = if lines.len() > 1 {
                format!(
                    " (nodes first seen on lines {})",
                    lines
                        .iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            } else {
                String::new()
            };
            return Err(IoError::parse(&t.file, line, 1, format!("{whose}{e}{at}")));
        }
        if !sensor.is_empty() {
            assignments.push((sensor.clone(), map_name));
        }
        maps.push(map);
    }
    Ok(MeshImport {
        maps,
        assignments,
        rows: t.rows.len(),
        warnings,
    })
}

fn node_of(n: &NodeRows) -> MeshNode {
    let centre = |v: &[f64]| {
        let mut sorted = v.to_vec();
        crate::stats::median(&mut sorted).unwrap_or(f64::NAN)
    };
    let spread = |v: &[f64], m: f64| {
        if v.len() < 2 {
            return 0.0;
        }
        let mut dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
        1.4826 * crate::stats::median(&mut dev).unwrap_or(0.0)
    };
    let (ma, me) = (centre(&n.azimuth_deg), centre(&n.elevation_deg));
    MeshNode {
        measured_rad: [ma.to_radians(), me.to_radians()],
        true_rad: [n.true_deg[0].to_radians(), n.true_deg[1].to_radians()],
        samples: n.azimuth_deg.len(),
        spread_rad: [
            spread(&n.azimuth_deg, ma).to_radians(),
            spread(&n.elevation_deg, me).to_radians(),
        ],
    }
}
