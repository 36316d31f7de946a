//! Saved pose sets: a solved-pose CSV (CONVENTIONS "Solved poses") read as one more set of
//! poses to compare in an accuracy evaluation.

use std::path::Path;

use crate::geometry::Pose;
use crate::locate::PoseSet;
use crate::model::Project;

use super::{IoError, parse_csv, read_sensors};

/// Reads a solved-pose CSV (CONVENTIONS "Solved poses") as a pose set named by its file stem;
/// sensors whose `status` is not `ok`, or that the file lacks, are not used.
pub fn read_pose_set(path: &Path, project: &Project) -> Result<PoseSet, IoError> {
    let (sensors, _) = read_sensors(path)?;
    let text = super::read_text(path).map_err(|e| IoError::io(path, e))?;
    let table = parse_csv(path, &text)?;
    let status_col = table.column("status");
    let mut ok = std::collections::HashMap::new();
    for row in &table.rows {
        let id = table.field(row, 0).text.trim().to_owned();
        let good = status_col.is_none_or(|c| table.field(row, c).text.trim() == "ok");
        ok.insert(id, good);
    }
    let mut poses: Vec<Option<Pose>> = vec![None; project.sensors.len()];
    for s in sensors {
        let Some(i) = project.sensor_index(&s.id) else {
            return Err(IoError::parse(
                path,
                1,
                1,
                format!("sensor '{}' is not in the project", s.id),
            ));
        };
        if ok.get(&s.id).copied().unwrap_or(true) {
            poses[i] = Some(s.rough_pose);
        }
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "poses".into());
    Ok(PoseSet { name, poses })
}

/// Gives every set a name of its own: a file named like a method (`flexible.csv`) or like an
/// earlier file becomes `flexible (file 2)`, so the report never pools two sets' fixes.
pub fn name_pose_sets(sets: &mut [PoseSet]) {
    let builtin = ["flexible", "single-point", "multi-point-median", "manual"];
    for k in 0..sets.len() {
        let taken = |n: &str, sets: &[PoseSet]| {
            builtin.contains(&n) || sets[..k].iter().any(|s| s.name == n)
        };
        if taken(&sets[k].name, sets) {
            let mut i = 2;
            while taken(&format!("{} (file {i})", sets[k].name), sets) {
                i += 1;
            }
            sets[k].name = format!("{} (file {i})", sets[k].name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colliding_names_are_made_unique() {
        let set = |n: &str| PoseSet {
            name: n.into(),
            poses: Vec::new(),
        };
        let mut sets = [set("manual"), set("mine"), set("mine"), set("manual")];
        name_pose_sets(&mut sets);
        let names: Vec<&str> = sets.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "manual (file 2)",
                "mine",
                "mine (file 2)",
                "manual (file 3)"
            ]
        );
    }
}
