//! The lines of `calibrate --correction in-situ`: per correction group, the parameters with
//! their σ, the condition, the held-out residuals with and without, and the verdict.

use crate::solve::in_situ::InSituGroup;

fn deg(v: Option<f64>) -> String {
    v.map_or_else(|| "?".into(), |v| format!("{v:.3}°"))
}

/// One line per group: parameters ± σ, condition, held-out RMS with / without, verdict.
pub fn table(groups: &[InSituGroup]) -> String {
    let mut out = String::new();
    for g in groups {
        let who = g.sensors.join(" ");
        match &g.outcome {
            Ok(r) => out.push_str(&format!(
                "in-situ [{who}]: {}, condition {:.2}{}, LOO over {} predictions {} with / {} without — {}\n",
                r.parameters_text(),
                r.condition,
                if r.determined { "" } else { " (not determined)" },
                r.loo_predictions,
                deg(r.loo_with_deg()),
                deg(r.loo_without_deg()),
                r.reason
            )),
            Err(e) => out.push_str(&format!("in-situ [{who}]: not fitted — {e}\n")),
        }
    }
    out
}
