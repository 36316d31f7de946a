//! Writing a project as the CSV interchange files of CONVENTIONS.md (`points.csv`,
//! `sensors.csv` with the rough poses, `aoa.csv`, and `tdoa.csv` in metres when the project
//! has TDOA), streamed: `aoa.csv` goes out sample by
//! sample, never built as one string. Numbers are written in their shortest form that reads
//! back to the same `f64` (angles in degrees, as the files have them), and the three files are
//! committed together (see [`super::commit_all`]).

use std::path::Path;

use crate::model::Project;

use super::{IoError, commit_all, csv_field, stage_with};

/// Writes `points.csv`, `sensors.csv` and `aoa.csv` of `project` into `dir` (which must exist);
/// `aoa.csv` gets a `time` column when any series has times.
pub fn write_site_csv(project: &Project, dir: &Path) -> Result<(), IoError> {
    let points = stage_with(&dir.join("points.csv"), |w| {
        writeln!(w, "point,x,y,z,sigma,role")?;
        for p in &project.points {
            let v = p.point_in_world;
            if p.surveyed {
                write!(w, "{},{},{},{},", csv_field(&p.id), v.x, v.y, v.z)?;
            } else {
                // CONVENTIONS "Unknown values": a tag position not surveyed.
                write!(w, "{},,,,", csv_field(&p.id))?;
            }
            if let Some(s) = p.sigma_m {
                write!(w, "{s}")?;
            }
            writeln!(w, ",{}", p.role.name())?;
        }
        Ok(())
    })?;
    let sensors = stage_with(&dir.join("sensors.csv"), |w| {
        // The cable offset and fixed columns only when a sensor has one (older files stay
        // byte for byte as they were).
        let extra = project
            .sensors
            .iter()
            .any(|s| s.cable_offset_m.is_some() || s.fixed != crate::model::FixedParams::NONE);
        if extra {
            writeln!(w, "sensor,x,y,z,yaw,pitch,roll,cable_offset_m,fixed")?;
        } else {
            writeln!(w, "sensor,x,y,z,yaw,pitch,roll")?;
        }
        for s in &project.sensors {
            let a = s.rough_pose.to_array();
            // CONVENTIONS "Unknown values": a part not given is written as empty cells.
            let position = if s.rough_known.position {
                format!("{},{},{}", a[0], a[1], a[2])
            } else {
                ",,".to_string()
            };
            let orientation = if s.rough_known.orientation {
                format!(
                    "{},{},{}",
                    a[3].to_degrees(),
                    a[4].to_degrees(),
                    a[5].to_degrees()
                )
            } else {
                ",,".to_string()
            };
            if extra {
                let cable = s.cable_offset_m.map(|c| c.to_string()).unwrap_or_default();
                writeln!(
                    w,
                    "{},{position},{orientation},{cable},{}",
                    csv_field(&s.id),
                    s.fixed
                )?;
            } else {
                writeln!(w, "{},{position},{orientation}", csv_field(&s.id))?;
            }
        }
        Ok(())
    })?;
    let timed = project.samples.iter().any(|s| !s.time_s().is_empty());
    // A TDOA-only site has no AOA file (an empty one would not read back).
    let tdoa_only = project.samples.is_empty() && !project.tdoa.is_empty();
    let aoa = (!tdoa_only)
        .then(|| {
            stage_with(&dir.join("aoa.csv"), |w| {
                if timed {
                    writeln!(w, "sensor,point,azimuth,elevation,time")?;
                } else {
                    writeln!(w, "sensor,point,azimuth,elevation")?;
                }
                for s in &project.samples {
                    let prefix = format!("{},{},", csv_field(&s.sensor), csv_field(&s.point));
                    let times = s.time_s();
                    for (k, (az, el)) in s.azimuth_rad().iter().zip(s.elevation_rad()).enumerate() {
                        w.write_all(prefix.as_bytes())?;
                        write!(w, "{},{}", az.to_degrees(), el.to_degrees())?;
                        match times.get(k) {
                            Some(t) => writeln!(w, ",{t}")?,
                            None if timed => writeln!(w, ",")?,
                            None => writeln!(w)?,
                        }
                    }
                }
                Ok(())
            })
        })
        .transpose()?;
    let mut files = vec![points, sensors];
    files.extend(aoa);
    if !project.tdoa.is_empty() {
        let tdoa_timed = project.tdoa.iter().any(|s| !s.time_s().is_empty());
        files.push(stage_with(&dir.join("tdoa.csv"), |w| {
            if tdoa_timed {
                writeln!(w, "point,sensor,reference,tdoa_m,time")?;
            } else {
                writeln!(w, "point,sensor,reference,tdoa_m")?;
            }
            for s in &project.tdoa {
                let prefix = format!(
                    "{},{},{},",
                    csv_field(&s.point),
                    csv_field(&s.sensor),
                    csv_field(&s.reference)
                );
                for (k, d) in s.tdoa_m().iter().enumerate() {
                    w.write_all(prefix.as_bytes())?;
                    write!(w, "{d}")?;
                    match s.time_s().get(k) {
                        Some(t) => writeln!(w, ",{t}")?,
                        None if tdoa_timed => writeln!(w, ",")?,
                        None => writeln!(w)?,
                    }
                }
            }
            Ok(())
        })?);
    }
    commit_all(files)
}
