//! Writing a project as the CSV interchange files of CONVENTIONS.md (`points.csv`,
//! `sensors.csv` with the rough poses, `aoa.csv`), streamed: `aoa.csv` goes out sample by
//! sample, never built as one string. Numbers are written in their shortest form that reads
//! back to the same `f64` (angles in degrees, as the files have them), and the three files are
//! committed together (see [`super::commit_all`]).

use std::path::Path;

use crate::model::Project;

use super::{IoError, commit_all, stage_with};

/// Writes `points.csv`, `sensors.csv` and `aoa.csv` of `project` into `dir` (which must exist);
/// `aoa.csv` gets a `time` column when any series has times.
pub fn write_site_csv(project: &Project, dir: &Path) -> Result<(), IoError> {
    let points = stage_with(&dir.join("points.csv"), |w| {
        writeln!(w, "point,x,y,z,sigma,role")?;
        for p in &project.points {
            let v = p.point_in_world;
            write!(w, "{},{},{},{},", field(&p.id), v.x, v.y, v.z)?;
            if let Some(s) = p.sigma_m {
                write!(w, "{s}")?;
            }
            writeln!(w, ",{}", p.role.name())?;
        }
        Ok(())
    })?;
    let sensors = stage_with(&dir.join("sensors.csv"), |w| {
        writeln!(w, "sensor,x,y,z,yaw,pitch,roll")?;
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
            writeln!(w, "{},{position},{orientation}", field(&s.id))?;
        }
        Ok(())
    })?;
    let timed = project.samples.iter().any(|s| !s.time_s().is_empty());
    let aoa = stage_with(&dir.join("aoa.csv"), |w| {
        if timed {
            writeln!(w, "sensor,point,azimuth,elevation,time")?;
        } else {
            writeln!(w, "sensor,point,azimuth,elevation")?;
        }
        for s in &project.samples {
            let prefix = format!("{},{},", field(&s.sensor), field(&s.point));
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
    })?;
    commit_all(vec![points, sensors, aoa])
}

/// An id as a CSV field: quoted when it holds a comma, a quote, a line break, a leading or
/// trailing blank or a leading `#`.
fn field(id: &str) -> std::borrow::Cow<'_, str> {
    let plain = !id.contains([',', '"', '\n', '\r']) && id.trim() == id && !id.starts_with('#');
    if plain {
        id.into()
    } else {
        format!("\"{}\"", id.replace('"', "\"\"")).into()
    }
}
