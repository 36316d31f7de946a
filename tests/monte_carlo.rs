//! The accuracy claims of `boresight simulate`: on the thesis's scenario (ch. 5.2.3) the flexible
//! calibration with the Huber aggregator sits on the Cramér-Rao bound, the median filter costs
//! ~25 % more error, errors scale with the noise, and the reported σ matches the spread.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::sim::{McConfig, run_monte_carlo};

#[test]
fn flexible_calibration_sits_on_the_cramer_rao_bound() {
    let config = McConfig {
        runs: 2000,
        point_counts: vec![15, 4],
        noise_rad: vec![0.01, 0.02],
        ..McConfig::default()
    };
    let rows = run_monte_carlo(&config);
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let label = format!("{} points, {} rad", r.points, r.noise_rad);
        assert_eq!((r.huber.failures, r.median.failures), (0, 0), "{label}");
        let pos = r.huber.position_p95_m / r.crlb_position_m;
        let ori = r.huber.orientation_p95_rad / r.crlb_orientation_rad;
        // Huber is 95 % efficient (σ ratio 1.026); 2000 runs give a 95th percentile to ~±3 %.
        assert!(
            (0.95..1.09).contains(&pos),
            "{label}: position {pos:.3} × CRLB"
        );
        assert!(
            (0.95..1.09).contains(&ori),
            "{label}: orientation {ori:.3} × CRLB"
        );
        let median_cost = r.median.position_p95_m / r.huber.position_p95_m;
        assert!(
            (1.12..1.40).contains(&median_cost),
            "{label}: median/huber {median_cost:.3}"
        );
        // The reported σ of x agrees with the spread of the x errors.
        let sigma_ratio = r.huber.mean_reported_sigma_x_m / r.huber.std_x_error_m;
        assert!(
            (0.8..1.2).contains(&sigma_ratio),
            "{label}: reported/observed σx {sigma_ratio:.3}"
        );
        // The thesis's numbers are there for reference.
        assert!(r.thesis_position_m.is_some() && r.thesis_orientation_rad.is_some());
    }
    // Small-noise regime: doubling the noise doubles the bound and the errors.
    for pair in rows.chunks(2) {
        let crlb = pair[1].crlb_position_m / pair[0].crlb_position_m;
        assert!((crlb - 2.0).abs() < 0.02, "CRLB ratio {crlb}");
        let ours = pair[1].huber.position_p95_m / pair[0].huber.position_p95_m;
        assert!((1.85..2.15).contains(&ours), "error ratio {ours}");
    }
}

#[test]
fn bound_matches_the_reference_values_for_fifteen_points() {
    // shared/reference/README.md: 15 points spread over the whole area at 0.01 rad give a
    // 6-DOF bound of about 12 mm / 0.15° (95 %). Our layout (stated in sim::scenario) is of that
    // kind; the bound depends on the exact layout, so only the order of magnitude is checked.
    let rows = run_monte_carlo(&McConfig {
        runs: 1,
        point_counts: vec![15],
        noise_rad: vec![0.01],
        ..McConfig::default()
    });
    let r = &rows[0];
    assert!(
        (0.006..0.016).contains(&r.crlb_position_m),
        "{}",
        r.crlb_position_m
    );
    assert!(
        (0.08..0.2).contains(&r.crlb_orientation_rad.to_degrees()),
        "{}",
        r.crlb_orientation_rad.to_degrees()
    );
}
