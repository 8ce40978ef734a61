//! What `wec regress` prints and writes: the table of every check, the failure report of
//! what drifted (by how much, when, the plot), and the JUnit XML.

use std::path::PathBuf;

use twin::regress::{FigureResult, SignalResult};
use twin::ModelKind;

/// One run of a case (one model) and what came of it.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The case's name.
    pub case: String,
    /// The case file.
    pub case_path: PathBuf,
    /// The model.
    pub model: ModelKind,
    /// The checks, or why the run failed.
    pub outcome: Outcome,
}

/// What came of a run.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// It ran: its figures and signals compared.
    Checked {
        /// The figures.
        figures: Vec<FigureResult>,
        /// The signals.
        signals: Vec<SignalResult>,
        /// The overlay plot (PNG) of each drifted signal, by signal name.
        plots: Vec<(String, PathBuf)>,
    },
    /// The run itself failed (unstable, an audit that does not close).
    Failed(String),
}

impl RunReport {
    /// `case/model`.
    pub fn label(&self) -> String {
        format!("{}/{}", self.case, self.model)
    }

    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        match &self.outcome {
            Outcome::Checked {
                figures, signals, ..
            } => figures.iter().all(|f| f.pass) && signals.iter().all(|s| s.pass),
            Outcome::Failed(_) => false,
        }
    }

    /// Checks made (figures and signals; 1 for a failed run).
    pub fn checks(&self) -> usize {
        match &self.outcome {
            Outcome::Checked {
                figures, signals, ..
            } => figures.len() + signals.len(),
            Outcome::Failed(_) => 1,
        }
    }

    /// The names of what drifted.
    pub fn drifted(&self) -> Vec<String> {
        match &self.outcome {
            Outcome::Checked {
                figures, signals, ..
            } => figures
                .iter()
                .filter(|f| !f.pass)
                .map(|f| f.name.clone())
                .chain(signals.iter().filter(|s| !s.pass).map(|s| s.name.clone()))
                .collect(),
            Outcome::Failed(_) => Vec::new(),
        }
    }
}

/// A number with ten significant digits (integers as integers), exponent form outside
/// 1e-3..1e9.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x.fract() == 0.0 && x.abs() < 1e15 {
        return format!("{x:.0}");
    }
    let a = x.abs();
    if (1e-3..1e9).contains(&a) {
        let digits = 9 - a.log10().floor() as i64;
        format!("{x:.*}", usize::try_from(digits.max(0)).unwrap_or(0))
    } else {
        format!("{x:.9e}")
    }
}

/// A difference: signed, four significant digits.
fn diff(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_finite() {
        format!("{x:+.3e}")
    } else {
        format!("{x}")
    }
}

/// A bound as the case file writes it (shortest exponent form: `3e0`, `2.5e1`, `1e-4`).
fn bound(b: Option<f64>, unit: &str) -> String {
    match b {
        Some(0.0) => format!("≤ 0 {unit}"),
        Some(b) => format!("≤ {b:e} {unit}"),
        None => "—".into(),
    }
}

fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.3e}")
    }
}

fn pass(ok: bool) -> &'static str {
    if ok {
        "ok"
    } else {
        "FAIL"
    }
}

fn figure_row(label: &str, f: &FigureResult) -> [String; 7] {
    let difference = match f.relative_difference() {
        Some(r) if f.difference != 0.0 && f.difference.is_finite() => {
            format!("{} ({:+.2e} rel)", diff(f.difference), r)
        }
        _ => diff(f.difference),
    };
    [
        label.to_string(),
        f.name.clone(),
        num(f.expected),
        f.got.map(num).unwrap_or_else(|| "null".into()),
        difference,
        format!("±{} ({})", short(f.allowed), f.tolerance.describe()),
        pass(f.pass).into(),
    ]
}

fn signal_rows(label: &str, s: &SignalResult) -> [[String; 7]; 2] {
    let within = |x: f64, b: Option<f64>| b.is_none_or(|b| x <= b);
    [
        [
            label.to_string(),
            format!("{} rms", s.name),
            num(s.reference_rms),
            num(s.got_rms),
            format!("{} {}", short(s.rms_difference), s.unit),
            bound(s.rms_tolerance, s.unit),
            pass(within(s.rms_difference, s.rms_tolerance)).into(),
        ],
        [
            label.to_string(),
            format!("{} max |diff|", s.name),
            String::new(),
            String::new(),
            format!(
                "{} {} at t = {:.3} s",
                short(s.max_difference),
                s.unit,
                s.time_of_max_s
            ),
            bound(s.max_tolerance, s.unit),
            pass(within(s.max_difference, s.max_tolerance)).into(),
        ],
    ]
}

/// The rows of one run.
fn rows(r: &RunReport) -> Vec<[String; 7]> {
    let label = r.label();
    match &r.outcome {
        Outcome::Checked {
            figures, signals, ..
        } => {
            let mut out: Vec<[String; 7]> = figures.iter().map(|f| figure_row(&label, f)).collect();
            for s in signals {
                out.extend(signal_rows(&label, s));
            }
            if out.is_empty() {
                out.push([
                    label,
                    "(ran; nothing to compare)".into(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                    "ok".into(),
                ]);
            }
            out
        }
        Outcome::Failed(_) => vec![[
            label,
            "(the run)".into(),
            String::new(),
            "failed".into(),
            String::new(),
            String::new(),
            "FAIL".into(),
        ]],
    }
}

fn render_rows(rows: &[[String; 7]]) -> String {
    let header = [
        "case",
        "figure",
        "expected",
        "got",
        "difference",
        "tolerance",
        "pass",
    ];
    let mut widths = header.map(|h| h.chars().count());
    for r in rows {
        for (w, c) in widths.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut s = String::new();
        for (i, (c, w)) in cells.iter().zip(widths).enumerate() {
            if i > 0 {
                s.push_str("  ");
            }
            s.push_str(c);
            if i + 1 < cells.len() {
                s.push_str(&" ".repeat(w - c.chars().count()));
            }
        }
        s.push('\n');
        s
    };
    let mut out = line(&header.map(String::from));
    out.push_str(&line(&widths.map(|w| "-".repeat(w))));
    for r in rows {
        out.push_str(&line(r));
    }
    out
}

/// The table of every check: case, figure, expected, got, difference, tolerance, pass.
pub fn table(reports: &[RunReport]) -> String {
    let all: Vec<[String; 7]> = reports.iter().flat_map(rows).collect();
    render_rows(&all)
}

/// The failure report: each failed run, what drifted, by how much and when, and where
/// its plots are; or one line saying that everything passed.
pub fn failure_report(reports: &[RunReport]) -> String {
    let failed: Vec<&RunReport> = reports.iter().filter(|r| !r.passed()).collect();
    if failed.is_empty() {
        return format!(
            "all {} runs passed ({} checks)\n",
            reports.len(),
            reports.iter().map(RunReport::checks).sum::<usize>()
        );
    }
    let mut s = format!("{} of {} runs failed:\n", failed.len(), reports.len());
    for r in failed {
        s.push_str(&format!("\n{} ({})\n", r.label(), r.case_path.display()));
        s.push_str(&details(r));
    }
    s
}

/// What failed in one run, a line per drifted check.
pub fn details(r: &RunReport) -> String {
    let mut s = String::new();
    match &r.outcome {
        Outcome::Failed(why) => s.push_str(&format!("  the run failed: {why}\n")),
        Outcome::Checked {
            figures,
            signals,
            plots,
        } => {
            for f in figures.iter().filter(|f| !f.pass) {
                let got = f.got.map(num).unwrap_or_else(|| "null".into());
                let rel = f
                    .relative_difference()
                    .filter(|x| x.is_finite())
                    .map(|x| format!(" ({:+.3} %)", x * 100.0))
                    .unwrap_or_default();
                s.push_str(&format!(
                    "  figure {} drifted by {}{rel}: expected {}, got {got}; allowed ±{} ({})\n",
                    f.name,
                    diff(f.difference),
                    num(f.expected),
                    short(f.allowed),
                    f.tolerance.describe()
                ));
            }
            for sig in signals.iter().filter(|x| !x.pass) {
                s.push_str(&format!(
                    "  signal {} drifted: RMS difference {} {u} (allowed {}), largest {} {u} at t = {:.3} s (allowed {})\n",
                    sig.name,
                    short(sig.rms_difference),
                    bound(sig.rms_tolerance, sig.unit),
                    short(sig.max_difference),
                    sig.time_of_max_s,
                    bound(sig.max_tolerance, sig.unit),
                    u = sig.unit,
                ));
                if let Some((_, png)) = plots.iter().find(|(n, _)| *n == sig.name) {
                    s.push_str(&format!(
                        "    plot: {} (and {})\n",
                        png.display(),
                        png.with_extension("svg").display()
                    ));
                }
            }
        }
    }
    s
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\t' => out.push(c),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML of the runs: one testsuite, one testcase per case and model, a
/// `<failure>` for a drift and an `<error>` for a run that failed; each testcase's rows
/// of the table in `<system-out>`. No times: the report of the same runs is the same
/// file.
pub fn junit_xml(reports: &[RunReport]) -> String {
    let failures = reports
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Checked { .. }) && !r.passed())
        .count();
    let errors = reports
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .count();
    let counts = format!(
        "tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\"",
        reports.len()
    );
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!("<testsuites name=\"wec regress\" {counts}>\n"));
    s.push_str(&format!(
        "  <testsuite name=\"wec regress\" {counts} skipped=\"0\">\n"
    ));
    for r in reports {
        let classname = format!("regress.{}", r.case.replace('/', "."));
        s.push_str(&format!(
            "    <testcase name=\"{}\" classname=\"{}\" file=\"{}\">\n",
            xml_escape(&format!("{} [{}]", r.case, r.model)),
            xml_escape(&classname),
            xml_escape(&r.case_path.display().to_string())
        ));
        match &r.outcome {
            Outcome::Failed(why) => s.push_str(&format!(
                "      <error type=\"run\" message=\"{}\">{}</error>\n",
                xml_escape(&format!("the run failed: {why}")),
                xml_escape(&details(r))
            )),
            Outcome::Checked { .. } if !r.passed() => {
                let drifted = r.drifted();
                s.push_str(&format!(
                    "      <failure type=\"drift\" message=\"{}\">{}</failure>\n",
                    xml_escape(&format!(
                        "{} of {} checks drifted: {}",
                        drifted.len(),
                        r.checks(),
                        drifted.join(", ")
                    )),
                    xml_escape(&details(r))
                ));
            }
            Outcome::Checked { .. } => {}
        }
        s.push_str(&format!(
            "      <system-out>{}</system-out>\n",
            xml_escape(&render_rows(&rows(r)))
        ));
        s.push_str("    </testcase>\n");
    }
    s.push_str("  </testsuite>\n</testsuites>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use twin::regress::Tolerance;

    fn figure(name: &str, expected: f64, got: f64, rel: f64) -> FigureResult {
        let tolerance = Tolerance {
            abs: None,
            rel: Some(rel),
        };
        let allowed = tolerance.allowed(expected);
        FigureResult {
            name: name.into(),
            expected,
            got: Some(got),
            difference: got - expected,
            tolerance,
            allowed,
            pass: (got - expected).abs() <= allowed,
        }
    }

    fn reports() -> Vec<RunReport> {
        vec![
            RunReport {
                case: "a&b/c".into(),
                case_path: "tests/regression/a&b/c.toml".into(),
                model: ModelKind::Multibody,
                outcome: Outcome::Checked {
                    figures: vec![
                        figure("generated_energy_j", 80.0, 81.0, 1e-6),
                        figure("buoy_amplitude_m", 0.08, 0.08, 1e-6),
                    ],
                    signals: Vec::new(),
                    plots: Vec::new(),
                },
            },
            RunReport {
                case: "d".into(),
                case_path: "d.toml".into(),
                model: ModelKind::Lumped,
                outcome: Outcome::Failed("unstable at t = 3 s <dt>".into()),
            },
            RunReport {
                case: "e".into(),
                case_path: "e.toml".into(),
                model: ModelKind::Lumped,
                outcome: Outcome::Checked {
                    figures: vec![figure("generated_energy_j", 10.0, 10.0, 0.0)],
                    signals: Vec::new(),
                    plots: Vec::new(),
                },
            },
        ]
    }

    #[test]
    fn numbers_show_ten_significant_digits() {
        assert_eq!(num(80.94136117760418), "80.94136118");
        assert_eq!(num(4.0), "4");
        assert_eq!(num(-0.0123456789012), "-0.01234567890");
        assert_eq!(num(1.5e-7), "1.500000000e-7");
    }

    #[test]
    fn the_table_and_report_say_what_drifted_and_by_how_much() {
        let r = reports();
        let t = table(&r);
        let lines: Vec<&str> = t.lines().collect();
        assert!(
            lines[0].starts_with("case") && lines[0].ends_with("pass"),
            "{t}"
        );
        assert!(lines[2].contains("a&b/c/multibody") && lines[2].contains("generated_energy_j"));
        assert!(
            lines[2].contains("+1.000e0 (+1.25e-2 rel)") && lines[2].ends_with("FAIL"),
            "{t}"
        );
        assert!(lines[3].ends_with("ok"), "{t}");
        assert!(
            lines[4].contains("failed") && lines[4].ends_with("FAIL"),
            "{t}"
        );
        let rep = failure_report(&r);
        assert!(rep.starts_with("2 of 3 runs failed:"), "{rep}");
        assert!(
            rep.contains(
                "figure generated_energy_j drifted by +1.000e0 (+1.250 %): expected 80, got 81"
            ),
            "{rep}"
        );
        assert!(rep.contains("the run failed: unstable at t = 3 s"), "{rep}");
        assert!(!rep.contains("buoy_amplitude_m"), "{rep}");
        assert_eq!(failure_report(&r[2..]), "all 1 runs passed (1 checks)\n");
    }

    #[test]
    fn junit_counts_failures_and_errors_and_escapes() {
        let x = junit_xml(&reports());
        assert!(
            x.contains("<testsuites name=\"wec regress\" tests=\"3\" failures=\"1\" errors=\"1\">"),
            "{x}"
        );
        assert!(
            x.contains("name=\"a&amp;b/c [multibody]\" classname=\"regress.a&amp;b.c\""),
            "{x}"
        );
        assert!(
            x.contains(
                "<failure type=\"drift\" message=\"1 of 2 checks drifted: generated_energy_j\">"
            ),
            "{x}"
        );
        assert!(
            x.contains(
                "<error type=\"run\" message=\"the run failed: unstable at t = 3 s &lt;dt&gt;\">"
            ),
            "{x}"
        );
        assert_eq!(x.matches("<testcase ").count(), 3);
        assert_eq!(x.matches("</testcase>").count(), 3);
    }
}
