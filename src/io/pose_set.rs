//! Saved pose sets: a solved-pose CSV (CONVENTIONS "Solved poses") read as one more set of
//! poses to compare in an accuracy evaluation.

use std::path::Path;

use crate::geometry::Pose;
use crate::model::{PoseSet, Project};

use super::{IoError, read_sensors};

/// Reads a solved-pose CSV (CONVENTIONS "Solved poses") as a pose set named by its file stem;
/// sensors whose `status` is not `ok`, or that the file lacks, are not used.
pub fn read_pose_set(path: &Path, project: &Project) -> Result<PoseSet, IoError> {
    let (sensors, _) = read_sensors(path)?;
    let table = super::csv::read_table(path)?;
    // Columns by name, in any order (CONVENTIONS): the id is the `sensor` column's.
    let id_col = table.required("sensor")?;
    let status_col = table.column("status");
    let mut ok = std::collections::HashMap::new();
    for row in &table.rows {
        let id = table.field(row, id_col).text.trim().to_owned();
        let good = status_col.is_none_or(|c| table.field(row, c).text.trim() == "ok");
        ok.insert(id, good);
    }
    let mut poses: Vec<Option<Pose>> = vec![None; project.sensors.len()];
    for s in sensors {
        let Some(i) = project.sensor_index(&s.id) else {
            let (line, column) = table.locate("sensor", &s.id).unwrap_or((1, 1));
            return Err(IoError::parse(
                path,
                line,
                column,
                format!("sensor '{}' is not in the project", s.id),
            ));
        };
        // A sensor whose status the file does not give as `ok` is not used.
        if ok.get(&s.id).copied().unwrap_or(false) {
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

    fn temp(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// The column order is free (CONVENTIONS): with `sensor` not first, an untrusted sensor is
    /// still left out, and an unknown one is reported at its own field.
    #[test]
    fn columns_are_read_by_name() {
        let project = crate::sim::example_project().unwrap();
        // Removed at the end of the test.
        let dir = tempfile::tempdir().unwrap();
        let text = "status,x,y,z,yaw,pitch,roll,sensor\n\
                    ok,0.4,0.3,2.0,26,-13,3,S1\n\
                    not_converged,0.3,4.4,2.3,-25,-20,-2,S2\n";
        let set = read_pose_set(&temp(&dir, "reordered.csv", text), &project).unwrap();
        assert!(set.poses[0].is_some());
        assert!(set.poses[1].is_none(), "S2 is not ok");
        assert!(set.poses[2].is_none(), "S3 is not in the file");
        let bad = "x,y,z,yaw,pitch,roll,status,sensor\n0,0,2,0,0,0,ok,S1\n0,0,2,0,0,0,ok,Z9\n";
        let e = read_pose_set(&temp(&dir, "unknown.csv", bad), &project).unwrap_err();
        let e = e.to_string();
        assert!(e.contains(":3:16") && e.contains("Z9"), "{e}");
    }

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
