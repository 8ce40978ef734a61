//! `wec sweep`, `wec sweep merge`, `wec optimize` and the disk cache of radiation fits,
//! spawned as users run them: results that do not depend on the number of jobs, rows
//! kept through Ctrl-C and resumed, shards merged into the unsharded results, a changed
//! sweep refused, bad input with exit code 2 leaving earlier results alone, and runs
//! bit-identical with and without the cache.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::repo;

/// Runs `wec` in the repository root with the fit cache in `cache` (or `off`).
fn wec_cached(cache: &str, args: &[&str]) -> (i32, String, String) {
    common::wec_env(args, &[("WEC_CACHE_DIR", cache)])
}

/// A 12-run sweep of short runs: two masses, two periods, three loads.
const SMALL: &str = r#"format = 1
scenario = "builtin:scenarios/thesis/ch3-case2.toml"

[set]
"simulation.duration_s" = 20.0
"simulation.window_s" = 8.0

[axes]
"buoy.mass_kg" = [78.0, 178.0]
"wave.period_s" = [2.0, 3.0]
"pto.load_coefficient" = [0.1, 0.2, 0.4]
"#;

struct Setup {
    _t: tempfile::TempDir,
    root: PathBuf,
    cache: String,
}

impl Setup {
    fn new() -> Self {
        let t = tempfile::tempdir().unwrap();
        let root = t.path().to_path_buf();
        let cache = root.join("cache").display().to_string();
        Setup { _t: t, root, cache }
    }

    fn file(&self, name: &str, text: &str) -> String {
        let p = self.root.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    }

    fn dir(&self, name: &str) -> String {
        self.root.join(name).display().to_string()
    }

    fn wec(&self, args: &[&str]) -> (i32, String, String) {
        wec_cached(&self.cache, args)
    }

    fn sweep_ok(&self, args: &[&str]) -> String {
        let (code, out, err) = self.wec(args);
        assert_eq!(code, 0, "{args:?}\n{out}\n{err}");
        out
    }
}

fn read(p: impl AsRef<Path>) -> String {
    std::fs::read_to_string(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

/// results.csv as a header and rows of cells by column name.
fn table(text: &str) -> (Vec<String>, Vec<BTreeMap<String, String>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn results_do_not_depend_on_the_jobs_and_a_resumed_sweep_gives_the_same_bytes() {
    let s = Setup::new();
    let sweep = s.file("small.toml", SMALL);
    let (one, two) = (s.dir("one"), s.dir("two"));
    s.sweep_ok(&["sweep", &sweep, "--out", &one, "--jobs", "1"]);
    let out = s.sweep_ok(&["sweep", &sweep, "--out", &two, "--jobs", "2"]);
    assert!(out.contains("12 runs (12 now, 0 finished before)"), "{out}");
    for f in ["results.csv", "optima.csv"] {
        assert_eq!(
            read(Path::new(&one).join(f)),
            read(Path::new(&two).join(f)),
            "{f} differs between --jobs 1 and 2"
        );
    }
    let results = read(Path::new(&one).join("results.csv"));
    let (header, rows) = table(&results);
    assert_eq!(
        header[..5],
        [
            "run",
            "model",
            "buoy.mass_kg",
            "wave.period_s",
            "pto.load_coefficient"
        ]
    );
    for figure in [
        "mean_generated_power_w",
        "amplitude_ratio",
        "energy_audit.residual_j",
        "window_energy.brake_j",
    ] {
        assert!(header.iter().any(|h| h == figure), "{figure} missing");
    }
    assert!(!header.iter().any(|h| h == "wall_time_s"));
    assert_eq!(rows.len(), 12);
    assert_eq!(rows[11]["run"], "11");
    assert_eq!(rows[11]["buoy.mass_kg"], "178");
    assert_eq!(rows[4]["wave.period_s"], "3");
    assert_eq!(rows[4]["pto.load_coefficient"], "0.2");

    // A row is the run `wec run` makes with the same settings, to the last digit.
    let (code, _, err) = s.wec(&[
        "run",
        "builtin:scenarios/thesis/ch3-case2.toml",
        "--no-record",
        "--set",
        "simulation.duration_s=20.0",
        "--set",
        "simulation.window_s=8.0",
        "--set",
        "buoy.mass_kg=178.0",
        "--set",
        "wave.period_s=2.0",
        "--set",
        "pto.load_coefficient=0.4",
        "--out",
        &s.dir("single"),
    ]);
    assert_eq!(code, 0, "{err}");
    let single: serde_json::Value =
        serde_json::from_str(&read(s.root.join("single/summary.json"))).unwrap();
    for key in [
        "mean_generated_power_w",
        "buoy_amplitude_m",
        "steps",
        "events",
    ] {
        assert_eq!(
            rows[8][key],
            single[key].to_string(),
            "{key}: sweep row 8 against wec run"
        );
    }

    // Every optimum: the grid's best is the best power of its rows, the refined best
    // is no worse and lies between the grid's neighbours of the best.
    let (oh, optima) = table(&read(Path::new(&one).join("optima.csv")));
    assert_eq!(
        oh,
        [
            "model",
            "buoy.mass_kg",
            "wave.period_s",
            "grid_best_load_coefficient",
            "grid_best_power_w",
            "best_load_coefficient",
            "best_power_w",
            "evaluations"
        ]
    );
    assert_eq!(optima.len(), 4);
    let loads = [0.1, 0.2, 0.4];
    for o in &optima {
        let group: Vec<&BTreeMap<String, String>> = rows
            .iter()
            .filter(|r| {
                r["buoy.mass_kg"] == o["buoy.mass_kg"] && r["wave.period_s"] == o["wave.period_s"]
            })
            .collect();
        let num = |m: &BTreeMap<String, String>, k: &str| m[k].parse::<f64>().unwrap();
        let best = group
            .iter()
            .max_by(|a, b| {
                num(a, "mean_generated_power_w").total_cmp(&num(b, "mean_generated_power_w"))
            })
            .unwrap();
        assert_eq!(
            o["grid_best_load_coefficient"],
            best["pto.load_coefficient"]
        );
        assert_eq!(o["grid_best_power_w"], best["mean_generated_power_w"]);
        assert!(num(o, "best_power_w") >= num(o, "grid_best_power_w"));
        let g = loads
            .iter()
            .position(|l| *l == num(o, "grid_best_load_coefficient"))
            .unwrap();
        let lo = loads[g.saturating_sub(1)];
        let hi = loads[(g + 1).min(2)];
        let x = num(o, "best_load_coefficient");
        assert!(lo <= x && x <= hi, "{o:?}");
        let evaluations: usize = o["evaluations"].parse().unwrap();
        assert!((1..=40).contains(&evaluations), "{o:?}");
    }

    // Resuming: the rows left are run, the others kept; the same bytes come out.
    for r in ["00003.json", "00010.json"] {
        std::fs::remove_file(Path::new(&one).join("rows").join(r)).unwrap();
    }
    std::fs::remove_dir_all(Path::new(&one).join("optima")).unwrap();
    std::fs::remove_file(Path::new(&one).join("results.csv")).unwrap();
    let out = s.sweep_ok(&["sweep", &sweep, "--out", &one, "--jobs", "2"]);
    assert!(out.contains("12 runs (2 now, 10 finished before)"), "{out}");
    assert_eq!(read(Path::new(&one).join("results.csv")), results);
    assert_eq!(
        read(Path::new(&one).join("optima.csv")),
        read(Path::new(&two).join("optima.csv"))
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(Path::new(&one).join("summary.json"))).unwrap();
    assert_eq!(summary["complete"], true);
    assert_eq!(summary["counts"]["run_now"], 2);
    assert_eq!(summary["counts"]["runs"], 12);
    assert!(summary["cost"]["per_run_s"]["simulate"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["preparations"]["made"], 2);

    // A sweep whose axes changed is refused in that folder, which stays as it was.
    let changed = s.file("changed.toml", &SMALL.replace("0.4]", "0.5]"));
    let before = read(Path::new(&one).join("results.csv"));
    let (code, _, err) = s.wec(&["sweep", &changed, "--out", &one]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("of another sweep") && err.contains("rows/00002.json"),
        "{err}"
    );
    assert_eq!(read(Path::new(&one).join("results.csv")), before);
    assert!(Path::new(&one).join("optima.csv").exists());
}

#[test]
fn shards_merge_into_the_unsharded_results_and_bad_merges_are_refused() {
    let s = Setup::new();
    let sweep = s.file(
        "small.toml",
        &SMALL.replace("[0.1, 0.2, 0.4]", "[0.1, 0.4]"),
    );
    let whole = s.dir("whole");
    s.sweep_ok(&["sweep", &sweep, "--out", &whole]);
    let shards: Vec<String> = (1..=3).map(|k| s.dir(&format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let spec = format!("{}/3", k + 1);
        let out = s.sweep_ok(&[
            "sweep", &sweep, "--shard", &spec, "--out", dir, "--jobs", "1",
        ]);
        assert!(out.contains(&format!("shard {spec}")), "{out}");
        assert!(!Path::new(dir).join("results.csv").exists());
        // Shard K holds the runs i with i mod 3 = K − 1.
        let rows: Vec<String> = std::fs::read_dir(Path::new(dir).join("rows"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(rows.len(), [3, 3, 2][k], "{rows:?}");
        assert!(rows
            .iter()
            .all(|r| r[..5].parse::<usize>().unwrap() % 3 == k));
    }
    let merged = s.dir("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", &merged]);
    s.sweep_ok(&args);
    assert_eq!(
        read(Path::new(&merged).join("results.csv")),
        read(Path::new(&whole).join("results.csv"))
    );
    // The optimum loads of the merged folder: every row is there, only the search runs.
    let out = s.sweep_ok(&["sweep", &sweep, "--out", &merged]);
    assert!(out.contains("(0 now, 8 finished before)"), "{out}");
    assert_eq!(
        read(Path::new(&merged).join("optima.csv")),
        read(Path::new(&whole).join("optima.csv"))
    );

    // Missing rows, overlapping shards, shards of another sweep: exit 2, nothing written.
    let refused = |args: &[&str], what: &str| {
        let (code, _, err) = s.wec(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
        assert!(!s.root.join("bad").exists(), "{args:?} wrote its output");
    };
    let bad = s.dir("bad");
    refused(
        &["sweep", "merge", &shards[0], &shards[1], "--out", &bad],
        "in none of the shards",
    );
    refused(
        &[
            "sweep", "merge", &shards[0], &shards[1], &shards[2], &whole, "--out", &bad,
        ],
        "the shards overlap",
    );
    let other = s.file(
        "other.toml",
        &SMALL.replace("[0.1, 0.2, 0.4]", "[0.1, 0.3]"),
    );
    let other_shard = s.dir("other1");
    s.sweep_ok(&["sweep", &other, "--shard", "1/3", "--out", &other_shard]);
    refused(
        &[
            "sweep",
            "merge",
            &other_shard,
            &shards[1],
            &shards[2],
            "--out",
            &bad,
        ],
        "shards of different sweeps",
    );
    refused(
        &["sweep", "merge", &s.dir("nowhere"), "--out", &bad],
        "not a sweep's folder",
    );
    for spec in ["3/2", "0/2", "2", "x/3"] {
        refused(
            &["sweep", &sweep, "--shard", spec, "--out", &bad],
            "--shard",
        );
    }
}

#[test]
fn bad_sweep_files_are_bad_input_and_leave_results_alone() {
    let s = Setup::new();
    let out = s.dir("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(Path::new(&out).join("results.csv"), "earlier results\n").unwrap();
    let cases = [
        (
            SMALL.replace("\"wave.period_s\"", "\"wave.perod_s\""),
            "wave.perod_s",
        ),
        (SMALL.replace("[2.0, 3.0]", "[]"), "the axis is empty"),
        (
            SMALL.replace("[2.0, 3.0]", "{ from = 2.0, to = 3.0, step = 0 }"),
            "the step must be positive",
        ),
        (
            SMALL.replace("[2.0, 3.0]", "{ from = 2.0, to = 3.0, step = -0.5 }"),
            "the step must be positive",
        ),
        (
            SMALL.replace("[78.0, 178.0]", "[78.0, -5.0]"),
            "buoy.mass_kg = -5",
        ),
        (SMALL.replace("format = 1", "format = 7"), "format"),
        (SMALL.replace("ch3-case2", "no-such-case"), "no-such-case"),
        (
            format!("{SMALL}[replicates]\n\"buoy.initial_position_m\" = [0.0, 1e-6]\n\"wave.seed\" = [1]\n"),
            "bad7.toml:14: wave.seed: [replicates] takes one key",
        ),
        (
            format!("{SMALL}[replicates]\n\"buoy.initial_position_m\" = []\n"),
            "bad8.toml:13: buoy.initial_position_m: the replicate list is empty",
        ),
        (
            format!("{SMALL}[replicates]\n\"buoy.initial_positon_m\" = [0.0, 1e-6]\n"),
            "bad9.toml:13: buoy.initial_positon_m = 0",
        ),
    ];
    for (i, (text, what)) in cases.iter().enumerate() {
        let f = s.file(&format!("bad{i}.toml"), text);
        let (code, _, err) = s.wec(&["sweep", &f, "--out", &out]);
        assert_eq!(code, 2, "case {i}: {err}");
        assert!(err.contains(what), "case {i}: {err}");
        assert!(
            err.contains(&format!("bad{i}.toml")),
            "case {i} names no file: {err}"
        );
        assert_eq!(
            read(Path::new(&out).join("results.csv")),
            "earlier results\n"
        );
        assert!(!Path::new(&out).join("rows").exists());
    }
    let f = s.file("good.toml", SMALL);
    let (code, _, err) = s.wec(&["sweep", &f, "--out", &out, "--jobs", "0"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn ctrl_c_keeps_the_finished_rows_and_the_sweep_goes_on_from_them() {
    let s = Setup::new();
    // 120 full-length runs on one job: long enough to be stopped part-way.
    let sweep = s.file(
        "long.toml",
        "format = 1\nscenario = \"builtin:scenarios/thesis/ch3-case2.toml\"\n[axes]\n\
         \"wave.period_s\" = { from = 1.5, to = 4.5, count = 12 }\n\
         \"wave.height_m\" = { from = 0.11, to = 0.2, step = 0.01 }\n",
    );
    let dir = s.dir("long");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args(["sweep", &sweep, "--out", &dir, "--jobs", "1"])
        .env("WEC_CACHE_DIR", &s.cache)
        .current_dir(repo())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let rows = Path::new(&dir).join("rows");
    let count = || std::fs::read_dir(&rows).map_or(0, |d| d.count());
    while count() < 3 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was stopped"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let out = common::interrupt(child);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("sweep stopped by SIGINT"), "{err}");
    let kept = count();
    assert!((3..120).contains(&kept), "{kept} rows kept");
    let summary: serde_json::Value =
        serde_json::from_str(&read(Path::new(&dir).join("summary.json"))).unwrap();
    assert_eq!(summary["complete"], false);
    assert_eq!(summary["counts"]["finished"], kept);
    assert!(!Path::new(&dir).join("results.csv").exists());
    let first = read(rows.join("00000.json"));

    let out = s.sweep_ok(&["sweep", &sweep, "--out", &dir, "--jobs", "2"]);
    assert!(
        out.contains(&format!(
            "120 runs ({} now, {kept} finished before)",
            120 - kept
        )),
        "{out}"
    );
    assert_eq!(
        read(rows.join("00000.json")),
        first,
        "a kept row was rewritten"
    );
    let (_, table_rows) = table(&read(Path::new(&dir).join("results.csv")));
    assert_eq!(table_rows.len(), 120);
    assert!(table_rows.iter().all(|r| r["complete"] == "true"));
    assert_eq!(table_rows[119]["wave.height_m"], "0.2");
    assert_eq!(table_rows[119]["wave.period_s"], "4.5");
    // No load axis: no optima.
    assert!(!Path::new(&dir).join("optima.csv").exists());
}

#[test]
fn runs_are_bit_identical_with_and_without_the_fit_cache_and_a_damaged_cache_is_refitted() {
    let s = Setup::new();
    let run = |cache: &str, out: &str| {
        let (code, _, err) = wec_cached(
            cache,
            &[
                "run",
                "builtin:scenarios/thesis/ch3-case2.toml",
                "--no-record",
                "--set",
                "simulation.duration_s=15",
                "--set",
                "simulation.window_s=5",
                "--out",
                out,
            ],
        );
        assert_eq!(code, 0, "{err}");
        let csv = read(Path::new(out).join("timeseries.csv"));
        let mut summary: serde_json::Value =
            serde_json::from_str(&read(Path::new(out).join("summary.json"))).unwrap();
        summary["wall_time_s"] = serde_json::Value::Null;
        (csv, summary)
    };
    let reference = run("off", &s.dir("nocache"));
    assert!(
        !Path::new(&s.cache).exists(),
        "WEC_CACHE_DIR=off wrote a cache"
    );
    let cold = run(&s.cache, &s.dir("cold"));
    let fits = Path::new(&s.cache).join("fits");
    let files: Vec<PathBuf> = std::fs::read_dir(&fits)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 2, "surge and heave: {files:?}");
    let warm = run(&s.cache, &s.dir("warm"));
    assert!(
        reference == cold && cold == warm,
        "outputs differ with the cache"
    );
    // Garbage in one file, the other truncated: both are ignored, refitted, rewritten.
    std::fs::write(&files[0], "garbage").unwrap();
    let text = read(&files[1]);
    std::fs::write(&files[1], &text[..text.len() / 2]).unwrap();
    let again = run(&s.cache, &s.dir("again"));
    assert!(again == reference);
    for f in &files {
        let v: serde_json::Value = serde_json::from_str(&read(f)).unwrap();
        assert_eq!(v["format"], "wec-twin-fit-cache-1");
    }
}

#[test]
fn optimize_searches_one_key_and_refuses_bad_input() {
    let s = Setup::new();
    let out = s.dir("opt");
    let base = [
        "optimize",
        "builtin:scenarios/thesis/ch3-case2.toml",
        "--set",
        "simulation.duration_s=20",
        "--set",
        "simulation.window_s=8",
    ];
    let mut args: Vec<&str> = base.to_vec();
    args.extend([
        "--param",
        "pto.load_coefficient",
        "--range",
        "0.05..0.6",
        "--out",
        &out,
    ]);
    let (code, stdout, err) = s.wec(&args);
    assert_eq!(code, 0, "{err}");
    let printed: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&read(Path::new(&out).join("optimum.json"))).unwrap();
    assert_eq!(printed, written);
    let best = written["best"]["value"].as_f64().unwrap();
    let figure = written["best"]["figure"].as_f64().unwrap();
    assert!((0.05..=0.6).contains(&best), "{best}");
    let points = written["points"].as_array().unwrap();
    assert_eq!(
        points.len() as u64,
        written["evaluations"].as_u64().unwrap()
    );
    assert!(points.len() >= 4);
    // The bounds are evaluated, and the best is the best of every point.
    let xs: Vec<f64> = points
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    assert!(xs.contains(&0.05) && xs.contains(&0.6));
    for p in points {
        assert!(p["figure"].as_f64().unwrap() <= figure);
    }
    for (extra, what) in [
        (
            vec!["--param", "pto.load_coefficent", "--range", "0.1..0.5"],
            "load_coefficent",
        ),
        (
            vec!["--param", "pto.load_coefficient", "--range", "0.5..0.1"],
            "--range",
        ),
        (
            vec!["--param", "pto.load_coefficient", "--range", "abc"],
            "--range",
        ),
        (
            vec![
                "--param",
                "pto.load_coefficient",
                "--range",
                "0.1..0.5",
                "--figure",
                "power",
            ],
            "--figure power",
        ),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra);
        args.extend(["--out", &out]);
        let (code, _, err) = s.wec(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
    }
}

/// Both models at two backlashes, each run under three replicates of the start position
/// (after [`common::SHORT_SWEEP_OF_BOTH_MODELS`]).
const REPLICATED_AXES: &str = r#"
[axes]
"pto.backlash_m" = [0.0, 0.001]

[replicates]
"buoy.initial_position_m" = [0.0, 1e-6, 2e-6]
"#;

#[test]
fn replicates_run_every_point_under_each_value_and_resume_and_merge_by_identity() {
    let s = Setup::new();
    let text = format!("{}{REPLICATED_AXES}", common::SHORT_SWEEP_OF_BOTH_MODELS);
    let sweep = s.file("replicated.toml", &text);
    let dir = s.dir("rep");
    let out = s.sweep_ok(&["sweep", &sweep, "--out", &dir]);
    assert!(out.contains("12 runs (12 now, 0 finished before)"), "{out}");
    let results = read(Path::new(&dir).join("results.csv"));
    let (header, rows) = table(&results);
    // The replicate key is the last of the keys, marked, before the figures.
    assert_eq!(
        header[..5],
        [
            "run",
            "model",
            "pto.backlash_m",
            "replicate:buoy.initial_position_m",
            "amplitude_ratio"
        ]
    );
    assert_eq!(rows.len(), 12);
    let cells = |k: &str| -> Vec<String> { rows.iter().map(|r| r[k].clone()).collect() };
    assert_eq!(
        cells("replicate:buoy.initial_position_m")[..6],
        ["0", "0.000001", "0.000002", "0", "0.000001", "0.000002"]
    );
    assert_eq!(
        cells("pto.backlash_m")[..6],
        ["0", "0", "0", "0.001", "0.001", "0.001"]
    );
    assert_eq!(cells("model")[5..7], ["lumped", "multibody"]);
    let summary: serde_json::Value =
        serde_json::from_str(&read(Path::new(&dir).join("summary.json"))).unwrap();
    assert_eq!(summary["replicates"]["key"], "buoy.initial_position_m");
    assert_eq!(
        summary["replicates"]["values"],
        serde_json::json!([0.0, 1e-6, 2e-6])
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&read(Path::new(&dir).join("sweep.json"))).unwrap();
    assert_eq!(manifest["keys"][1], "replicate:buoy.initial_position_m");

    // A replicate is the run of its scenario: the start position applied.
    let (code, _, err) = s.wec(&[
        "run",
        "builtin:scenarios/thesis/ch3-case2.toml",
        "--model",
        "multibody",
        "--no-record",
        "--set",
        "simulation.duration_s=12.0",
        "--set",
        "simulation.ramp_s=4.0",
        "--set",
        "simulation.window_s=4.8",
        "--set",
        "pto.backlash_m=0.001",
        "--set",
        "buoy.initial_position_m=2e-6",
        "--out",
        &s.dir("single"),
    ]);
    assert_eq!(code, 0, "{err}");
    let single: serde_json::Value =
        serde_json::from_str(&read(s.root.join("single/summary.json"))).unwrap();
    assert_eq!(
        rows[11]["generated_energy_j"],
        single["generated_energy_j"].to_string()
    );
    assert_eq!(
        rows[11]["multibody.mesh_impacts"],
        single["multibody"]["mesh_impacts"].to_string()
    );
    // The smooth runs (the lumped model, the multibody model without backlash) keep
    // their window energy through the micrometre starts (measured: below 1e-6 here).
    let energy = |i: usize| rows[i]["generated_energy_j"].parse::<f64>().unwrap();
    for first in [0, 3, 6] {
        for i in first + 1..first + 3 {
            let rel = (energy(i) / energy(first) - 1.0).abs();
            assert!(rel < 1e-5, "run {i} against {first}: {rel}");
        }
    }

    // Resuming finds the replicates' rows by identity; the same bytes come out.
    for r in ["00001.json", "00010.json"] {
        std::fs::remove_file(Path::new(&dir).join("rows").join(r)).unwrap();
    }
    let out = s.sweep_ok(&["sweep", &sweep, "--out", &dir]);
    assert!(out.contains("12 runs (2 now, 10 finished before)"), "{out}");
    assert_eq!(read(Path::new(&dir).join("results.csv")), results);
    // Shards of a replicated sweep merge into the same table.
    let shards: Vec<String> = (1..=2).map(|k| s.dir(&format!("rep{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        s.sweep_ok(&[
            "sweep",
            &sweep,
            "--shard",
            &format!("{}/2", k + 1),
            "--out",
            d,
        ]);
    }
    let merged = s.dir("merged");
    s.sweep_ok(&["sweep", "merge", &shards[0], &shards[1], "--out", &merged]);
    assert_eq!(read(Path::new(&merged).join("results.csv")), results);
    // Other replicate values are another sweep: refused in this folder, left as it was.
    let changed = s.file(
        "changed.toml",
        &text.replace("[0.0, 1e-6, 2e-6]", "[0.0, 1e-6, 3e-6]"),
    );
    let (code, _, err) = s.wec(&["sweep", &changed, "--out", &dir]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("of another sweep") && err.contains("rows/00002.json"),
        "{err}"
    );
    assert_eq!(read(Path::new(&dir).join("results.csv")), results);
}
