//! The figures of a run as results.csv has them: the serialised [`Summary`] flattened,
//! nested objects joined with dots (`energy_audit.residual_j`), in summary.json's order
//! (its keys are sorted), so the columns follow the summary and nothing is listed by
//! hand. `model` is a column of its own and
//! `wall_time_s` is left out (it changes from run to run and would make results depend
//! on the machine; the sweep's summary.json reports the cost of the runs).

use serde_json::Value as Json;

use crate::energy::{MultibodyFigures, Summary};
use crate::model::ModelKind;

/// Summary keys that are not figure columns.
pub const NOT_FIGURES: [&str; 2] = ["model", "wall_time_s"];

/// The figure the optimum load maximises.
pub const POWER_FIGURE: &str = "mean_generated_power_w";

/// A summary's figures as (column name, JSON value), flattened in summary.json's order.
pub fn flatten(summary: &Summary) -> Vec<(String, Json)> {
    let mut out = Vec::new();
    if let Ok(v) = serde_json::to_value(summary) {
        walk(&v, "", &mut out);
    }
    out.retain(|(k, _)| !NOT_FIGURES.contains(&k.as_str()));
    out
}

fn walk(v: &Json, prefix: &str, out: &mut Vec<(String, Json)>) {
    match v {
        Json::Object(map) => {
            for (k, sub) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                walk(sub, &key, out);
            }
        }
        other => out.push((prefix.to_string(), other.clone())),
    }
}

/// The figure columns of a sweep of these models: every figure a summary of each has
/// (the multibody model adds `multibody.*`), in summary.json's order.
pub fn columns(models: &[ModelKind]) -> Vec<String> {
    let mut template = Summary::default();
    if models.contains(&ModelKind::Multibody) {
        template.multibody = Some(MultibodyFigures::default());
    }
    flatten(&template).into_iter().map(|(k, _)| k).collect()
}

/// A JSON value as a results.csv cell: numbers in their shortest exact form, null empty,
/// strings quoted when they must be.
pub fn cell(v: &Json) -> String {
    match v {
        Json::Null => String::new(),
        Json::Bool(b) => b.to_string(),
        Json::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.to_string()
            } else if let Some(i) = n.as_i64() {
                i.to_string()
            } else {
                n.as_f64().map(|x| format!("{x}")).unwrap_or_default()
            }
        }
        Json::String(s) => csv_field(s),
        other => csv_field(&other.to_string()),
    }
}

/// A CSV field: as it is, or quoted (quotes doubled) when it holds a comma, a quote or a
/// line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn columns_are_the_flattened_summary() {
        let lumped = columns(&[ModelKind::Lumped]);
        assert_eq!(lumped[0], "amplitude_ratio");
        assert!(lumped.contains(&"mean_generated_power_w".to_string()));
        assert!(lumped.contains(&"amplitude_ratio".to_string()));
        assert!(lumped.contains(&"energy_audit.residual_j".to_string()));
        assert!(lumped.contains(&"window_energy.brake_j".to_string()));
        assert!(!lumped.iter().any(|c| c == "model" || c == "wall_time_s"));
        assert!(!lumped.iter().any(|c| c.starts_with("multibody.")));
        let both = columns(&[ModelKind::Lumped, ModelKind::Multibody]);
        assert!(both.contains(&"multibody.peak_rack_mesh_force_n".to_string()));
        assert!(both.contains(&"multibody.impact_loss_j".to_string()));
        assert_eq!(both.len(), lumped.len() + 10);
        // Every column is unique.
        let mut sorted = both.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), both.len());
    }

    #[test]
    fn a_run_summary_has_exactly_the_columns() {
        let scn = crate::scenario::Scenario::load(
            std::path::Path::new("builtin:scenarios/thesis/ch3-case2.toml"),
            &[
                "simulation.duration_s=3".into(),
                "simulation.window_s=1".into(),
                "simulation.ramp_s=1".into(),
                "hydro.radiation=constant".into(),
            ],
        )
        .unwrap();
        let out = crate::run::run(ModelKind::Lumped, &scn, &mut crate::run::NoObserver).unwrap();
        let names: Vec<String> = flatten(&out.summary).into_iter().map(|(k, _)| k).collect();
        assert_eq!(names, columns(&[ModelKind::Lumped]));
        let cells: Vec<String> = flatten(&out.summary).iter().map(|(_, v)| cell(v)).collect();
        let power = names.iter().position(|n| n == POWER_FIGURE).unwrap();
        assert_eq!(
            cells[power].parse::<f64>().unwrap(),
            out.summary.mean_generated_power_w
        );
    }

    #[test]
    fn cells_round_trip_and_quote() {
        let x = 0.1 + 0.2;
        assert_eq!(cell(&serde_json::json!(x)).parse::<f64>().unwrap(), x);
        assert_eq!(cell(&serde_json::json!(12000u64)), "12000");
        assert_eq!(cell(&Json::Null), "");
        assert_eq!(cell(&serde_json::json!(true)), "true");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
