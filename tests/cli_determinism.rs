//! Determinism: the same inputs give the same bytes, in fresh processes, with the
//! radiation-fit cache cold, warm or off, whatever the CPU adapter's thread count.
//!
//! Excluded, because it measures the machine and not the simulation: `wall_time_s` in
//! summary.json and compare.json (the sweep and regression tables leave it out already).
//! The sweep's and the regression suite's independence of `--jobs` is tested in
//! cli_sweep.rs and cli_regress.rs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::wec_env;

const DURATION: &str = "simulation.duration_s=6";
const WINDOW: &str = "simulation.window_s=3";

/// Every file under `dir`, by path relative to it.
fn files(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A JSON file without its wall times (`wall_time_s` at any depth: summary.json has one,
/// compare.json one per model).
fn json_without_wall_time(bytes: &[u8]) -> (serde_json::Value, usize) {
    fn strip(v: &mut serde_json::Value, n: &mut usize) {
        match v {
            serde_json::Value::Object(m) => {
                if let Some(w) = m.remove("wall_time_s") {
                    assert!(w.as_f64().is_some_and(|w| w > 0.0), "{w}");
                    *n += 1;
                }
                m.values_mut().for_each(|x| strip(x, n));
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(|x| strip(x, n)),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    let mut n = 0;
    strip(&mut v, &mut n);
    (v, n)
}

/// Asserts that two output folders hold the same files with the same bytes, JSON files
/// compared without their wall times.
fn assert_same(a: &Path, b: &Path, what: &str) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{what}: not the same files"
    );
    assert!(fa.len() >= 3, "{what}: {:?}", fa.keys());
    let mut wall_times = 0;
    for (name, bytes) in &fa {
        let other = &fb[name];
        if name.extension().is_some_and(|e| e == "json") {
            let (x, n) = json_without_wall_time(bytes);
            assert_eq!(
                x,
                json_without_wall_time(other).0,
                "{what}: {} differs",
                name.display()
            );
            wall_times += n;
        } else {
            assert!(
                bytes == other,
                "{what}: {} differs ({} vs {} bytes)",
                name.display(),
                bytes.len(),
                other.len()
            );
        }
    }
    assert!(wall_times > 0, "{what}: no summary was compared");
}

fn run_ok(args: &[&str], env: &[(&str, &str)]) {
    let (code, out, err) = wec_env(args, env);
    assert_eq!(code, 0, "wec {args:?}\n{out}\n{err}");
}

/// `wec` with `args`, 6 s simulated (3 s window), into `out`.
fn short(args: &[&str], out: &Path, env: &[(&str, &str)]) {
    let mut all = args.to_vec();
    all.extend([
        "--set",
        DURATION,
        "--set",
        WINDOW,
        "--out",
        out.to_str().unwrap(),
    ]);
    run_ok(&all, env);
}

#[test]
fn runs_give_the_same_bytes_in_fresh_processes_with_the_fit_cache_cold_warm_or_off() {
    let t = tempfile::tempdir().unwrap();
    let cache = t.path().join("cache");
    let cache = cache.to_str().unwrap();
    for (model, scenario) in [
        ("lumped", "assets/scenarios/thesis/ch4-irregular-pm.toml"),
        ("multibody", "assets/scenarios/thesis/ch3-case2.toml"),
    ] {
        let dirs: Vec<PathBuf> = ["cold", "warm", "off"]
            .iter()
            .map(|k| t.path().join(format!("{model}-{k}")))
            .collect();
        for (dir, cache_dir) in dirs.iter().zip([cache, cache, "off"]) {
            short(
                &["run", scenario, "--model", model],
                dir,
                &[("WEC_CACHE_DIR", cache_dir)],
            );
        }
        assert!(dirs[0].join("run.mcap").is_file());
        assert_same(&dirs[0], &dirs[1], &format!("{model}: cold vs warm cache"));
        assert_same(&dirs[0], &dirs[2], &format!("{model}: cold cache vs none"));
    }
}

#[test]
fn a_comparison_gives_the_same_bytes_twice() {
    let t = tempfile::tempdir().unwrap();
    let dirs: Vec<PathBuf> = ["a", "b"].iter().map(|k| t.path().join(k)).collect();
    for dir in &dirs {
        short(
            &["compare", "assets/scenarios/thesis/ch3-case1.toml"],
            dir,
            &[("WEC_CACHE_DIR", "off")],
        );
    }
    assert!(dirs[0].join("compare.mcap").is_file());
    assert_same(&dirs[0], &dirs[1], "wec compare");
}

#[test]
fn a_video_gives_the_same_bytes_whatever_the_rasteriser_threads() {
    let t = tempfile::tempdir().unwrap();
    let run = t.path().join("run");
    run_ok(
        &[
            "run",
            "assets/scenarios/thesis/ch3-case2.toml",
            "--model",
            "multibody",
            "--set",
            "simulation.duration_s=2",
            "--set",
            "simulation.window_s=1",
            "--out",
            run.to_str().unwrap(),
        ],
        &[("WEC_CACHE_DIR", "off")],
    );
    let mut videos = Vec::new();
    for threads in ["1", "2"] {
        let out = t.path().join(format!("v{threads}.mp4"));
        run_ok(
            &[
                "render",
                run.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--width",
                "320",
                "--height",
                "180",
                "--fps",
                "10",
                "--from",
                "0.5",
                "--to",
                "1.5",
            ],
            &[("WGPU_BACKEND", "gl"), ("LP_NUM_THREADS", threads)],
        );
        videos.push(std::fs::read(&out).unwrap());
    }
    assert!(videos[0].len() > 1000, "{} bytes", videos[0].len());
    assert!(
        videos[0] == videos[1],
        "the MP4 differs between 1 and 2 rasteriser threads ({} vs {} bytes)",
        videos[0].len(),
        videos[1].len()
    );
}
