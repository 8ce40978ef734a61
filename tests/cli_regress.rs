//! `wec regress` spawned as users and CI run it: the shipped suite passes; a
//! case pushed off its expectations fails with exit code 1, a report that names what
//! drifted, by how much and when, and an overlay plot; `--update` re-records it keeping
//! the file's comments, after which it passes; the JUnit XML reads with an independent
//! parser; the results do not depend on `--jobs`; bad cases are exit code 2.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{repo, wec};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A short case on chapter 3 case 2 (8 s, the wave ramped over 2 s) whose values are
/// recorded by `--update`; `load` is the PTO's load coefficient.
fn case_text(load: &str, models: &str) -> String {
    let scenario = repo().join("assets/scenarios/thesis/ch3-case2.toml");
    let multibody = if models.contains("multibody") {
        "\n[multibody.figures]\n\
         generated_energy_j = {}          # J, recorded by --update\n\
         clutch_engagements = { abs = 0 }\n\
         \n[multibody.signals]\n\
         every = 5\n\
         rack_mesh_up_force_n = { rms = 1e-6, max = 1e-5 }\n\
         buoy_position_m = { rms = 1e-9, max = 1e-8 }\n"
    } else {
        ""
    };
    format!(
        "# A short case (this comment and the layout must survive --update).\n\
         format = 1\n\
         scenario = \"{}\"\n\
         models = {models}\n\
         \n[set]\n\
         simulation.duration_s = 8.0\n\
         simulation.window_s = 5.0\n\
         simulation.ramp_s = 2.0\n\
         pto.load_coefficient = {load}\n\
         \n[tolerance]   # tight: any change of the physics drifts\n\
         rel = 1e-9\n\
         \n[lumped.figures]\n\
         generated_energy_j = {{}}\n\
         energy_audit.residual_j = {{ abs = 1e-9 }}   # J\n\
         \n[lumped.signals]\n\
         every = 10\n\
         buoy_position_m = {{ rms = 1e-9, max = 1e-8 }}\n\
         {multibody}",
        scenario.display()
    )
}

fn python() -> Option<&'static str> {
    let ok = Command::new("python3")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some("python3")
}

/// tests/junit_check.py on a JUnit file: `tests` testcases, `failures` of them failed
/// (among them `failing`).
fn junit_check(file: &Path, tests: usize, failures: usize, failing: &[&str]) {
    let Some(py) = python() else {
        eprintln!("SKIPPED: python3 is not installed; the independent JUnit check did not run");
        return;
    };
    let out = Command::new(py)
        .arg(repo().join("tests/junit_check.py"))
        .arg(file)
        .arg(tests.to_string())
        .arg(failures.to_string())
        .args(failing)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "tests/junit_check.py failed:\n{}{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
        std::fs::read_to_string(file).unwrap_or_default()
    );
}

#[test]
fn the_shipped_suite_passes() {
    let t = tempfile::tempdir().unwrap();
    let junit = t.path().join("junit.xml");
    let (code, out, err) = wec(&[
        "regress",
        "tests/regression",
        "--jobs",
        "2",
        "--out",
        s(t.path()),
        "--junit",
        s(&junit),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let cases = std::fs::read_dir(repo().join("tests/regression"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "toml"))
        })
        .count();
    assert!(cases >= 12, "{cases} cases");
    // Both models are exercised, and every run passed.
    assert!(
        out.contains("/lumped ") && out.contains("/multibody "),
        "{out}"
    );
    let runs = out.lines().find(|l| l.starts_with("all ")).unwrap();
    assert!(
        runs.ends_with("checks)") && runs.contains("runs passed"),
        "{runs}"
    );
    let n: usize = runs.split(' ').nth(1).unwrap().parse().unwrap();
    assert!(n > cases, "{runs}");
    junit_check(&junit, n, 0, &[]);
}

#[test]
fn a_drift_fails_with_a_report_and_a_plot_and_update_re_records_it() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("cases");
    std::fs::create_dir(&dir).unwrap();
    let case = dir.join("short.toml");
    let out = t.path().join("out");
    let junit = t.path().join("junit.xml");
    std::fs::write(&case, case_text("0.1", "[\"lumped\", \"multibody\"]")).unwrap();

    // Nothing recorded yet: bad input that says how to record it.
    let (code, _, err) = wec(&["regress", s(&dir), "--out", s(&out)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("short.toml") && err.contains("--update"),
        "{err}"
    );

    // Record, then pass.
    let (code, stdout, err) = wec(&["regress", s(&dir), "--update", "--jobs", "2"]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(
        stdout.contains("multibody generated_energy_j: (none) → "),
        "{stdout}"
    );
    assert!(stdout.contains("short.multibody.csv (new)"), "{stdout}");
    let recorded = std::fs::read_to_string(&case).unwrap();
    assert!(recorded
        .starts_with("# A short case (this comment and the layout must survive --update).\n"));
    assert!(recorded.contains("[tolerance]   # tight: any change of the physics drifts\n"));
    assert!(
        recorded.contains("energy_audit.residual_j = { value = "),
        "{recorded}"
    );
    let reference = std::fs::read_to_string(dir.join("short.multibody.csv")).unwrap();
    assert!(reference.starts_with("time_s,rack_mesh_up_force_n,buoy_position_m\n"));
    // 8 s at 0.01 s, every 5th sample: 161 rows and the header.
    assert_eq!(reference.lines().count(), 162);
    let (code, stdout, err) = wec(&["regress", s(&dir), "--out", s(&out), "--junit", s(&junit)]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(stdout.contains("all 2 runs passed"), "{stdout}");
    junit_check(&junit, 2, 0, &[]);

    // A mechanism change: 20 % more load. Every figure and signal drifts.
    let changed = recorded.replace("pto.load_coefficient = 0.1", "pto.load_coefficient = 0.12");
    assert_ne!(changed, recorded);
    std::fs::write(&case, &changed).unwrap();
    let (code, stdout, err) = wec(&["regress", s(&dir), "--out", s(&out), "--junit", s(&junit)]);
    assert_eq!(code, 1, "{stdout}\n{err}");
    assert!(err.contains("2 of 2 regression runs failed"), "{err}");
    let report = std::fs::read_to_string(out.join("report.txt")).unwrap();
    assert!(stdout.contains(&report), "the report is what was printed");
    assert!(report.contains("2 of 2 runs failed:"), "{report}");
    assert!(report.contains("short/multibody ("), "{report}");
    assert!(
        report.contains("  figure generated_energy_j drifted by "),
        "{report}"
    );
    let line = report
        .lines()
        .find(|l| l.starts_with("  signal rack_mesh_up_force_n drifted: RMS difference "))
        .unwrap_or_else(|| panic!("{report}"));
    assert!(
        line.contains(" N at t = ") && line.contains("(allowed ≤ 1e-5 N)"),
        "{line}"
    );
    let png = out.join("short/multibody/rack_mesh_up_force_n.png");
    assert!(
        report.contains(&format!("    plot: {}", png.display())),
        "{report}"
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let info = decoder.read_info().unwrap();
    // Two panels of 960 × 300 under the title.
    assert_eq!((info.info().width, info.info().height), (960, 650));
    let svg = std::fs::read_to_string(png.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("reference"));
    assert!(
        svg.contains("largest difference"),
        "the drift's time is not marked"
    );
    assert!(out.join("short/lumped/buoy_position_m.png").exists());
    junit_check(&junit, 2, 2, &["short [lumped]", "short [multibody]"]);

    // The change was intended: re-record. Only values change; comments and layout stay.
    let (code, stdout, err) = wec(&["regress", s(&dir), "--update"]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(
        stdout.contains("  multibody generated_energy_j: "),
        "{stdout}"
    );
    assert!(
        stdout.contains("short.multibody.csv\n  rack_mesh_up_force_n: largest change "),
        "{stdout}"
    );
    let updated = std::fs::read_to_string(&case).unwrap();
    assert_ne!(updated, changed);
    assert_eq!(updated.lines().count(), changed.lines().count());
    for (a, b) in updated.lines().zip(changed.lines()) {
        if a != b {
            assert!(a.contains("{ value = "), "only values change:\n{b}\n{a}");
            assert_eq!(a.split('=').next(), b.split('=').next());
            assert_eq!(
                a.split_once('#').map(|x| x.1),
                b.split_once('#').map(|x| x.1)
            );
        }
    }
    let (code, stdout, err) = wec(&["regress", s(&dir), "--out", s(&out)]);
    assert_eq!(code, 0, "{stdout}\n{err}");
    assert!(
        !out.join("short/multibody/rack_mesh_up_force_n.png")
            .exists(),
        "stale plots go"
    );
}

/// Every run's summary.json below `out`, without the wall-clock time.
fn summaries(out: &Path) -> Vec<(PathBuf, serde_json::Value)> {
    let mut found = Vec::new();
    for case in std::fs::read_dir(out).unwrap().flatten() {
        if !case.path().is_dir() {
            continue;
        }
        for model in std::fs::read_dir(case.path()).unwrap().flatten() {
            let p = model.path().join("summary.json");
            let mut v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            found.push((p.strip_prefix(out).unwrap().to_path_buf(), v));
        }
    }
    found.sort_by(|a, b| a.0.cmp(&b.0));
    found
}

#[test]
fn the_results_do_not_depend_on_the_number_of_jobs() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("cases");
    std::fs::create_dir(&dir).unwrap();
    for (name, load) in [("a", "0.08"), ("b", "0.1"), ("c", "0.14")] {
        std::fs::write(
            dir.join(format!("{name}.toml")),
            case_text(load, "[\"lumped\", \"multibody\"]"),
        )
        .unwrap();
    }
    let (code, _, err) = wec(&["regress", s(&dir), "--update", "--jobs", "3"]);
    assert_eq!(code, 0, "{err}");
    let mut reports = Vec::new();
    for jobs in ["1", "2"] {
        let out = t.path().join(format!("out{jobs}"));
        let junit = out.join("junit.xml");
        let (code, stdout, err) = wec(&[
            "regress",
            s(&dir),
            "--jobs",
            jobs,
            "--out",
            s(&out),
            "--junit",
            s(&junit),
        ]);
        assert_eq!(code, 0, "{stdout}\n{err}");
        reports.push((
            std::fs::read(out.join("report.txt")).unwrap(),
            std::fs::read(&junit).unwrap(),
            summaries(&out),
            stdout,
        ));
    }
    let (one, two) = (&reports[0], &reports[1]);
    assert_eq!(one.2.len(), 6);
    assert_eq!(one.0, two.0, "report.txt");
    assert_eq!(one.1, two.1, "junit.xml");
    assert_eq!(one.2, two.2, "summary.json, bit for bit");
    // The table lists the cases in file order whatever finished first.
    let order: Vec<&str> = one
        .3
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| c.contains('/'))
        .collect();
    let mut sorted = order.clone();
    sorted.sort();
    assert_eq!(order, sorted);
}

/// Runs `wec regress` on one case file in a fresh folder whose out/report.txt exists, and
/// checks the exit code is 2, stderr names the file and says `what`, and the old report
/// is untouched.
fn assert_bad(dir: &Path, what: &str) {
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("report.txt"), "an earlier report\n").unwrap();
    let (code, stdout, err) = wec(&["regress", s(&dir.join("case.toml")), "--out", s(&out)]);
    assert_eq!(code, 2, "{what}: {stdout}\n{err}");
    assert!(err.contains("case.toml"), "{err}");
    assert!(err.contains(what), "expected {what:?} in:\n{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("report.txt")).unwrap(),
        "an earlier report\n"
    );
}

#[test]
fn bad_cases_are_exit_code_2_and_say_what_is_wrong() {
    let t = tempfile::tempdir().unwrap();
    let fresh = |name: &str, text: &str| -> PathBuf {
        let dir = t.path().join(name);
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("case.toml"), text).unwrap();
        dir
    };
    let lumped = case_text("0.1", "[\"lumped\"]");

    let d = fresh(
        "figure",
        &lumped.replace(
            "generated_energy_j = {}",
            "generated_energy = { value = 1 }",
        ),
    );
    // Known only once the run's summary exists: the run goes, then the case is refused.
    std::fs::write(d.join("case.lumped.csv"), "time_s,buoy_position_m\n0,0\n").unwrap();
    assert_bad(
        &d,
        "no figure generated_energy (did you mean generated_energy_j?)",
    );

    let d = fresh(
        "signal",
        &lumped.replace("buoy_position_m = {", "buoy_postion_m = {"),
    );
    assert_bad(&d, "no signal `buoy_postion_m`");

    let d = fresh("tolerance", &lumped.replace("rel = 1e-9", "rel = -1e-9"));
    assert_bad(&d, "is not allowed; expected a finite number ≥ 0");

    let d = fresh("format", &lumped.replace("format = 1", "format = 2"));
    assert_bad(&d, "format = 2 is not a case format this wec reads");

    // A recorded case whose reference is then edited or whose run changed length.
    let d = fresh("reference", &lumped);
    let (code, _, err) = wec(&["regress", s(&d.join("case.toml")), "--update"]);
    assert_eq!(code, 0, "{err}");
    let csv = d.join("case.lumped.csv");
    let good = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(
        &csv,
        good.replacen("buoy_position_m", "buoy_velocity_m_s", 1),
    )
    .unwrap();
    assert_bad(&d, "does not match the case's signals");
    std::fs::write(&csv, &good).unwrap();
    let text = std::fs::read_to_string(d.join("case.toml")).unwrap();
    std::fs::write(
        d.join("case.toml"),
        text.replace("simulation.duration_s = 8.0", "simulation.duration_s = 9.0"),
    )
    .unwrap();
    assert_bad(&d, "the reference has 81 rows but the run gives 91");

    // A key the scenario does not have, from [set].
    let d = fresh(
        "set",
        &lumped.replace("pto.load_coefficient", "pto.load_coeficient"),
    );
    assert_bad(&d, "load_coeficient");
}
