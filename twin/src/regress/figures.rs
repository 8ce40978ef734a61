//! Figures of summary.json against their expected values.

use serde_json::Value as Json;

use super::case::{Case, ModelCase, Tolerance};
use super::{RegressError, Result};
use crate::scenario::edit_distance;

/// A number of summary.json.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureValue {
    /// The value.
    pub value: f64,
    /// Whether summary.json writes it as an integer (a count).
    pub integer: bool,
}

/// The numbers of a summary document by dotted name.
fn numeric_names(doc: &Json, prefix: &str, out: &mut Vec<String>) {
    if let Json::Object(map) = doc {
        for (k, v) in map {
            let name = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                Json::Object(_) => numeric_names(v, &name, out),
                Json::Number(_) | Json::Null => out.push(name),
                _ => {}
            }
        }
    }
}

/// The figure `name` (dotted) of a summary document: `Ok(None)` when it is null (a
/// figure the run does not define, e.g. an efficiency without a wave); an error that
/// suggests a close name when there is no such number.
pub fn lookup_figure(
    summary: &Json,
    name: &str,
) -> std::result::Result<Option<FigureValue>, String> {
    let mut cur = summary;
    for part in name.split('.') {
        match cur.get(part) {
            Some(next) => cur = next,
            None => {
                let mut names = Vec::new();
                numeric_names(summary, "", &mut names);
                let leaf = name.rsplit('.').next().unwrap_or(name);
                let hint = names
                    .iter()
                    .filter(|n| n.rsplit('.').next() == Some(leaf))
                    .min_by_key(|n| edit_distance(n, name))
                    .or_else(|| {
                        names
                            .iter()
                            .filter(|n| edit_distance(n, name) <= 3)
                            .min_by_key(|n| edit_distance(n, name))
                    })
                    .map(|n| format!(" (did you mean {n}?)"))
                    .unwrap_or_default();
                return Err(format!(
                    "summary.json has no figure {name}{hint}; figures are its numbers by dotted \
                     name, e.g. generated_energy_j, energy_audit.residual_j, multibody.mesh_impacts"
                ));
            }
        }
    }
    match cur {
        Json::Null => Ok(None),
        Json::Number(n) => Ok(n.as_f64().map(|value| FigureValue {
            value,
            integer: n.is_i64() || n.is_u64(),
        })),
        Json::Object(_) => Err(format!(
            "{name} in summary.json is a group of figures, not a number; name one of its members \
             ({name}.…)"
        )),
        other => Err(format!("{name} in summary.json is {other}, not a number")),
    }
}

/// One figure checked.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureResult {
    /// Dotted name.
    pub name: String,
    /// Expected value.
    pub expected: f64,
    /// The run's value (`None`: null in the run's summary).
    pub got: Option<f64>,
    /// got − expected (NaN without a value).
    pub difference: f64,
    /// The tolerance.
    pub tolerance: Tolerance,
    /// The largest |difference| allowed.
    pub allowed: f64,
    /// Whether it is within.
    pub pass: bool,
}

impl FigureResult {
    /// (got − expected) / |expected|, when expected is not 0.
    pub fn relative_difference(&self) -> Option<f64> {
        (self.expected != 0.0).then(|| self.difference / self.expected.abs())
    }
}

/// Compares a model's figures with a run's summary document. An unknown figure or one
/// without an expected value is an error (bad input); a drifted one a failed result.
pub fn compare_figures(case: &Case, run: &ModelCase, summary: &Json) -> Result<Vec<FigureResult>> {
    let mut out = Vec::with_capacity(run.figures.len());
    for f in &run.figures {
        let got = lookup_figure(summary, &f.name)
            .map_err(|m| RegressError::new(&case.path, f.line, format!("[{}] {m}", run.model)))?;
        let Some(expected) = f.expected else {
            return Err(RegressError::new(
                &case.path,
                f.line,
                format!(
                    "{} ({}) has no expected value; record it with `wec regress --update {}`",
                    f.name,
                    run.model,
                    case.path.display()
                ),
            ));
        };
        let got = got.map(|g| g.value);
        let difference = got.map(|g| g - expected).unwrap_or(f64::NAN);
        let allowed = f.tolerance.allowed(expected);
        // A NaN difference fails: the comparison is false.
        let pass = difference.abs() <= allowed;
        out.push(FigureResult {
            name: f.name.clone(),
            expected,
            got,
            difference,
            tolerance: f.tolerance,
            allowed,
            pass,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn summary() -> Json {
        serde_json::json!({
            "generated_energy_j": 80.0,
            "clutch_engagements": 4,
            "capture_width_ratio": null,
            "model": "multibody",
            "energy_audit": { "residual_j": -1.0, "brake_j": 10.0 },
        })
    }

    #[test]
    fn figures_are_found_by_dotted_name() {
        let s = summary();
        assert_eq!(
            lookup_figure(&s, "energy_audit.residual_j"),
            Ok(Some(FigureValue {
                value: -1.0,
                integer: false
            }))
        );
        assert_eq!(
            lookup_figure(&s, "clutch_engagements"),
            Ok(Some(FigureValue {
                value: 4.0,
                integer: true
            }))
        );
        assert_eq!(lookup_figure(&s, "capture_width_ratio"), Ok(None));
        let e = lookup_figure(&s, "audit.residual_j").unwrap_err();
        assert!(
            e.contains("no figure audit.residual_j (did you mean energy_audit.residual_j?)"),
            "{e}"
        );
        assert!(lookup_figure(&s, "model")
            .unwrap_err()
            .contains("not a number"));
        assert!(lookup_figure(&s, "energy_audit")
            .unwrap_err()
            .contains("group"));
    }

    fn case(figures: &str) -> Case {
        let text = format!(
            "format = 1\nscenario = \"s.toml\"\nmodels = [\"multibody\"]\n[multibody.figures]\n{figures}"
        );
        Case::parse(&text, Path::new("c.toml"), "c").unwrap()
    }

    #[test]
    fn a_figure_passes_within_its_tolerance_and_fails_beyond() {
        let c = case(
            "generated_energy_j = { value = 80.00008, rel = 1e-6 }\n\
             energy_audit.residual_j = { value = -1.0001, abs = 1e-4 }\n\
             clutch_engagements = { value = 5, abs = 0 }\n\
             capture_width_ratio = { value = 0.2, abs = 1 }\n",
        );
        let r = compare_figures(&c, &c.models[0], &summary()).unwrap();
        // 80 against 80.00008: |8e-5| ≤ 1e-6 × 80.00008 = 8.000008e-5, a pass.
        assert!(r[0].pass, "{:?}", r[0]);
        assert!((r[0].difference + 8e-5).abs() < 1e-12);
        assert!(r[1].pass, "{:?}", r[1]);
        assert!(!r[2].pass);
        assert_eq!(r[2].difference, -1.0);
        assert_eq!(r[2].relative_difference(), Some(-0.2));
        assert!(!r[3].pass, "a null figure fails");
        assert_eq!(r[3].got, None);

        let tight = case("generated_energy_j = { value = 80.0001, rel = 1e-6 }\n");
        let r = compare_figures(&tight, &tight.models[0], &summary()).unwrap();
        assert!(!r[0].pass);
    }

    #[test]
    fn unknown_or_unrecorded_figures_are_bad_input() {
        let c = case("generated_energy = { value = 1, rel = 1 }\n");
        let e = compare_figures(&c, &c.models[0], &summary()).unwrap_err();
        assert_eq!(e.line, Some(5));
        assert!(
            e.message.contains("did you mean generated_energy_j?"),
            "{e}"
        );
        let c = case("generated_energy_j = { rel = 1 }\n");
        let e = compare_figures(&c, &c.models[0], &summary()).unwrap_err();
        assert!(e.message.contains("--update"), "{e}");
    }
}
