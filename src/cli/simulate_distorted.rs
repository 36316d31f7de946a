//! `simulate scenario` and `simulate mesh`: distorted data with a known truth.

use crate::correction::Distortion;
use crate::io::IoError;
use crate::sim::{DistortedSite, distorted_site, mesh_csv, simulate_mesh};

use super::SimulateCommand;
use super::commands::{fixed_arg, write_output, write_project_output};

/// Parses `--distortion` (exit 2 with the reason when it is not a model).
pub fn distortion_arg(text: &str) -> Result<Distortion, IoError> {
    Distortion::parse(text).map_err(|e| IoError::parse("<command line>", 1, 1, e))
}

fn usage(message: &str) -> IoError {
    IoError::parse("<command line>", 1, 1, message)
}

/// Runs `simulate scenario` / `simulate mesh` (other commands: nothing to do).
pub fn run(what: SimulateCommand) -> Result<u8, IoError> {
    match what {
        SimulateCommand::Scenario {
            sensors,
            points,
            samples,
            noise,
            distortion,
            fix,
            seed,
            out,
            csv_dir,
        } => {
            if !(1..=4).contains(&sensors) || samples == 0 || !(noise.is_finite() && noise >= 0.0) {
                return Err(usage(
                    "--sensors must be 1 to 4, --samples > 0, --noise finite and not negative",
                ));
            }
            let config = DistortedSite {
                sensors,
                points,
                samples,
                noise_rad: noise,
                distortion: distortion_arg(&distortion)?,
                fixed: fixed_arg(fix.as_deref())?,
                seed,
            };
            let (project, _) = distorted_site(&config);
            match csv_dir {
                Some(dir) => {
                    std::fs::create_dir_all(&dir).map_err(|e| IoError::io(&dir, e))?;
                    crate::io::write_site_csv(&project, &dir)?;
                }
                None => write_project_output(out.as_deref(), &project)?,
            }
            Ok(0)
        }
        SimulateCommand::Mesh {
            distortion,
            azimuth,
            elevation,
            nodes,
            samples,
            noise,
            sensor,
            seed,
            out,
        } => {
            let ok_width = |w: f64| w.is_finite() && w > 0.0 && w < 89.0;
            if !ok_width(azimuth)
                || !ok_width(elevation)
                || nodes.len() != 2
                || nodes.iter().any(|n| *n < 2)
                || samples == 0
                || !(noise.is_finite() && noise >= 0.0)
            {
                return Err(usage(
                    "--azimuth/--elevation in (0, 89) deg, --nodes two counts of at least 2, --samples > 0, --noise not negative",
                ));
            }
            let rows = simulate_mesh(
                &distortion_arg(&distortion)?,
                [azimuth.to_radians(), elevation.to_radians()],
                [nodes[0], nodes[1]],
                samples,
                noise.to_radians(),
                seed,
            );
            write_output(out.as_deref(), &mesh_csv(&rows, sensor.as_deref()))?;
            Ok(0)
        }
        _ => Ok(0),
    }
}
