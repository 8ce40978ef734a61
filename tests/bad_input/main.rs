//! The bad-input catalogue: every case of `cases.toml` runs the built `wec` on a bad
//! input and must exit with its code, name what its phrases say (the file, the key or
//! line, what was expected), never panic, and leave no result that looks complete.
//!
//! A case's `args` may hold `{files}` (this folder's `files/`), `{tmp}` (a fresh folder
//! of the case) and `{out}` (`{tmp}/out`). `out` says what `{out}` is before the run:
//! `"none"` (absent, the default), `"sentinel"` (a folder holding a `summary.json` and a
//! `timeseries.csv` that must be untouched), `"file"` (a regular file; the path must
//! stay a file). `copy` copies a file into `{tmp}` first (`from` relative to the
//! repository, `to` relative to `{tmp}`), cut to `truncate` bytes, or with the lines
//! `drop_lines` (1-based) removed, or with `replace = [old, new]` applied.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const SENTINEL: &str = "a previous run's file: must stay as it is\n";

#[derive(Debug)]
struct Case {
    name: String,
    args: Vec<String>,
    code: i32,
    phrases: Vec<String>,
    out: String,
    before: Vec<String>,
    copies: Vec<toml::Table>,
}

fn cases() -> Vec<Case> {
    let path = here().join("cases.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let list = doc["case"].as_array().unwrap();
    let strings = |v: Option<&toml::Value>| -> Vec<String> {
        v.and_then(|v| v.as_array())
            .map(|a| a.iter().map(|s| s.as_str().unwrap().to_string()).collect())
            .unwrap_or_default()
    };
    list.iter()
        .map(|c| {
            let c = c.as_table().unwrap();
            Case {
                name: c["name"].as_str().unwrap().to_string(),
                args: strings(c.get("args")),
                before: strings(c.get("before")),
                code: c.get("code").and_then(|v| v.as_integer()).unwrap_or(2) as i32,
                phrases: strings(c.get("phrases")),
                out: c
                    .get("out")
                    .and_then(|v| v.as_str())
                    .unwrap_or("none")
                    .to_string(),
                copies: c
                    .get("copy")
                    .and_then(|v| v.as_array())
                    .map(|a| a.iter().map(|t| t.as_table().unwrap().clone()).collect())
                    .unwrap_or_default(),
            }
        })
        .collect()
}

fn here() -> PathBuf {
    common::repo().join("tests/bad_input")
}

/// `args` with the case's folders in place of `{files}`, `{tmp}` and `{out}`.
fn substitute(arg: &str, tmp: &Path) -> String {
    arg.replace("{files}", &here().join("files").display().to_string())
        .replace("{out}", &tmp.join("out").display().to_string())
        .replace("{tmp}", &tmp.display().to_string())
}

/// `bytes` with every `old` replaced by `new`.
fn replace_bytes(bytes: &[u8], old: &[u8], new: &[u8]) -> (Vec<u8>, usize) {
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    let mut n = 0;
    while i < bytes.len() {
        if bytes[i..].starts_with(old) {
            out.extend_from_slice(new);
            i += old.len();
            n += 1;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    (out, n)
}

fn prepare(case: &Case, tmp: &Path) {
    if !case.before.is_empty() {
        let args: Vec<String> = case.before.iter().map(|a| substitute(a, tmp)).collect();
        let (code, _, err) = common::wec(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(code, 0, "{}: `before` failed: {err}", case.name);
    }
    for c in &case.copies {
        let from = c["from"].as_str().unwrap();
        let from = if from.contains('{') {
            PathBuf::from(substitute(from, tmp))
        } else {
            common::repo().join(from)
        };
        let to = tmp.join(c["to"].as_str().unwrap());
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        let mut bytes = std::fs::read(&from).unwrap_or_else(|e| panic!("{}: {e}", from.display()));
        if let Some(n) = c.get("truncate").and_then(|v| v.as_integer()) {
            bytes.truncate(n as usize);
        }
        if let Some(f) = c.get("keep_fraction").and_then(|v| v.as_float()) {
            bytes.truncate((bytes.len() as f64 * f) as usize);
        }
        if let Some(drop) = c.get("drop_lines").and_then(|v| v.as_array()) {
            let drop: Vec<usize> = drop
                .iter()
                .map(|v| v.as_integer().unwrap() as usize)
                .collect();
            let text = String::from_utf8(bytes).unwrap();
            let kept: Vec<&str> = text
                .split_inclusive('\n')
                .enumerate()
                .filter(|(i, _)| !drop.contains(&(i + 1)))
                .map(|(_, l)| l)
                .collect();
            bytes = kept.concat().into_bytes();
        }
        if let Some(pairs) = c.get("replace").and_then(|v| v.as_array()) {
            for pair in pairs {
                let pair = pair.as_array().unwrap();
                let (old, new) = (pair[0].as_str().unwrap(), pair[1].as_str().unwrap());
                let (next, n) = replace_bytes(&bytes, old.as_bytes(), new.as_bytes());
                assert!(n > 0, "{}: `{old}` not in {}", case.name, from.display());
                bytes = next;
            }
        }
        std::fs::write(&to, bytes).unwrap();
    }
    let out = tmp.join("out");
    match case.out.as_str() {
        "none" => {}
        "sentinel" => {
            std::fs::create_dir_all(&out).unwrap();
            for f in ["summary.json", "timeseries.csv"] {
                std::fs::write(out.join(f), SENTINEL).unwrap();
            }
        }
        "file" => std::fs::write(&out, SENTINEL).unwrap(),
        other => panic!("{}: unknown out = {other:?}", case.name),
    }
}

/// Every file under `dir`, relative.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                found.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    found
}

/// Runs one case; the list of what is wrong with its outcome.
fn check(case: &Case) -> Vec<String> {
    let tmp = tempfile::tempdir().unwrap();
    prepare(case, tmp.path());
    let subst = |a: &str| substitute(a, tmp.path());
    let args: Vec<String> = case.args.iter().map(|a| subst(a)).collect();
    let output = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args(&args)
        .current_dir(common::repo())
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let code = output.status.code().unwrap_or(-1);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut wrong = Vec::new();
    if code != case.code {
        wrong.push(format!("exit code {code}, expected {}", case.code));
    }
    for bad in ["panicked", "RUST_BACKTRACE"] {
        if stderr.contains(bad) {
            wrong.push(format!("stderr has {bad:?}"));
        }
    }
    for p in &case.phrases {
        let p = subst(p);
        if !stderr.contains(&p) {
            wrong.push(format!("stderr lacks {p:?}"));
        }
    }
    let out = tmp.path().join("out");
    match case.out.as_str() {
        "sentinel" => {
            for f in ["summary.json", "timeseries.csv"] {
                match std::fs::read_to_string(out.join(f)) {
                    Ok(t) if t == SENTINEL => {}
                    Ok(_) => wrong.push(format!("the previous {f} was overwritten")),
                    Err(_) => wrong.push(format!("the previous {f} was removed")),
                }
            }
        }
        "file" if std::fs::read_to_string(&out).ok().as_deref() != Some(SENTINEL) => {
            wrong.push("the file given as output folder was changed".into());
        }
        _ => {}
    }
    // Nothing complete-looking anywhere in the case's folder, no temporary left.
    for f in files_under(tmp.path()) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let s = f.display().to_string();
        if name.ends_with(".partial") || name.contains(".tmp") {
            wrong.push(format!("a temporary file was left: {s}"));
        }
        let produced = !case
            .copies
            .iter()
            .any(|c| c["to"].as_str() == Some(s.as_str()));
        let before = !case.before.is_empty() && !f.starts_with("out");
        if produced && !before && name == "summary.json" && case.out != "sentinel" {
            let text = std::fs::read_to_string(tmp.path().join(&f)).unwrap_or_default();
            let complete = serde_json::from_str::<Value>(&text)
                .ok()
                .and_then(|v| v.get("complete").and_then(Value::as_bool))
                .unwrap_or(true);
            if complete {
                wrong.push(format!("a complete-looking {s} was left"));
            }
        }
    }
    if wrong.is_empty() {
        return wrong;
    }
    vec![format!(
        "case {}: {}\n  wec {}\n  stderr: {}",
        case.name,
        wrong.join("; "),
        args.join(" "),
        stderr.trim()
    )]
}

#[test]
fn every_bad_input_is_refused_clearly() {
    let cases = cases();
    let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names must be unique");
    assert!(cases.len() >= 60, "the catalogue has {} cases", cases.len());
    let only = std::env::var("BAD_INPUT_CASE").ok();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(case) = cases.get(i) else { break };
                if only.as_deref().is_some_and(|o| !case.name.contains(o)) {
                    continue;
                }
                let wrong = check(case);
                failures.lock().unwrap().extend(wrong);
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The samples and figures `wec run` wrote under the names of a failed run.
fn incomplete_outputs(dir: &Path) -> (Value, String) {
    for complete in ["summary.json", "timeseries.csv", "run.mcap"] {
        assert!(!dir.join(complete).exists(), "a failed run left {complete}");
    }
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.incomplete.json")).unwrap(),
    )
    .unwrap();
    let csv = std::fs::read_to_string(dir.join("timeseries.incomplete.csv")).unwrap();
    (summary, csv)
}

#[test]
fn a_step_that_passes_the_checks_but_blows_up_fails_with_a_step_that_works() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // A previous complete run in the folder must not survive the failed one.
    std::fs::create_dir_all(&out).unwrap();
    for f in ["summary.json", "timeseries.csv", "run.mcap"] {
        std::fs::write(out.join(f), SENTINEL).unwrap();
    }
    let o = out.to_str().unwrap();
    // An ideal PTO damper of 1e5 N·s/m on the buoy's 183 kg (with added mass) is a
    // rate of 550 /s: RK4 at 0.01 s is far outside its stability region, which no
    // up-front check of the step covers (the end-stops', the radiation memory's).
    let s = "assets/scenarios/thesis/ch3-case2.toml";
    let base = [
        "run",
        s,
        "--out",
        o,
        "--set",
        "simulation.duration_s=4",
        "--set",
        "simulation.window_s=2",
        "--set",
        "pto.linear_damping_n_s_m=100000",
    ];
    let mut args = base.to_vec();
    args.extend(["--set", "simulation.dt_s=0.01"]);
    let (code, _, stderr) = common::wec(&args);
    assert_eq!(code, 1, "a failed run, not bad input: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("went unstable"), "{stderr}");
    assert!(stderr.contains("stroke overrun"), "{stderr}");
    assert!(stderr.contains("summary.incomplete.json"), "{stderr}");
    let tried = stderr
        .split("try simulation.dt_s = ")
        .nth(1)
        .and_then(|t| t.split([',', ';', ' ']).next())
        .expect("the error suggests a step");
    let (summary, csv) = incomplete_outputs(&out);
    assert_eq!(summary["complete"], Value::Bool(false));
    assert!(summary["error"]
        .as_str()
        .unwrap()
        .contains("stroke overrun"));
    let failed_at_s = summary["sim_time_s"].as_f64().unwrap();
    assert!(failed_at_s > 0.0 && failed_at_s < 4.0, "{failed_at_s}");
    // The samples up to the failure, every one finite but the last ones diverging.
    let rows = csv.lines().count() - 1;
    assert!(rows >= 2, "{rows} rows");
    let (code, _, err) =
        common::wec(&["inspect", out.join("run.incomplete.mcap").to_str().unwrap()]);
    assert_eq!(code, 0, "the incomplete recording is readable: {err}");
    // The step the error suggests works.
    let set_dt = format!("simulation.dt_s={tried}");
    let mut args = base.to_vec();
    args.extend(["--set", &set_dt]);
    let (code, _, stderr) = common::wec(&args);
    assert_eq!(code, 0, "with {set_dt}: {stderr}");
    assert!(out.join("summary.json").exists());
    for stale in [
        "summary.incomplete.json",
        "timeseries.incomplete.csv",
        "run.incomplete.mcap",
    ] {
        assert!(
            !out.join(stale).exists(),
            "{stale} of the failed run is left"
        );
    }
}

#[test]
fn a_buoy_the_end_stops_cannot_hold_stops_the_multibody_run_too() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    // Bumpers of 10 N/m: the buoy goes far past the stroke in either model.
    let (code, _, stderr) = common::wec(&[
        "run",
        "assets/scenarios/thesis/ch3-case2.toml",
        "--model",
        "multibody",
        "--no-record",
        "--out",
        o,
        "--set",
        "simulation.duration_s=12",
        "--set",
        "simulation.window_s=2",
        "--set",
        "buoy.end_stop_stiffness_n_m=10",
        "--set",
        "buoy.stroke_m=0.05",
        "--set",
        "wave.height_m=0.9",
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("stroke overrun"), "{stderr}");
    assert!(
        stderr.contains("buoy.end_stop_stiffness_n_m = 10"),
        "{stderr}"
    );
    assert!(stderr.contains("too soft"), "{stderr}");
    assert!(stderr.contains("try simulation.dt_s = "), "{stderr}");
    let (summary, _) = incomplete_outputs(&out);
    assert_eq!(summary["complete"], Value::Bool(false));
    assert!(out.join("mechanism.incomplete.csv").exists());
    assert!(!out.join("run.incomplete.mcap").exists(), "--no-record");
}

#[test]
fn an_unwritable_output_folder_is_refused_before_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let locked = tmp.path().join("locked");
    std::fs::create_dir_all(&locked).unwrap();
    let s = "assets/scenarios/thesis/ch3-case2.toml";
    // A folder whose parent is a regular file cannot be created, as root too.
    let file = tmp.path().join("a-file");
    std::fs::write(&file, SENTINEL).unwrap();
    for (out, phrase) in [
        (file.join("out"), "cannot create the output folder"),
        (file.clone(), "cannot create the output folder"),
    ] {
        let o = out.to_str().unwrap();
        let (code, stdout, stderr) = common::wec(&["run", s, "--out", o]);
        assert_eq!(code, 2, "{stderr}");
        assert!(stderr.contains(o) && stderr.contains(phrase), "{stderr}");
        assert!(stdout.is_empty(), "nothing ran: {stdout}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), SENTINEL);
    // Permissions do not stop root: the check is only meaningful for another user.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        let probe = locked.join("probe");
        if std::fs::write(&probe, b"").is_ok() {
            let _ = std::fs::remove_file(&probe);
            println!("skipped the permission case: this user (root?) writes into a 0555 folder");
        } else {
            let o = locked.join("out");
            let (code, stdout, stderr) = common::wec(&["run", s, "--out", o.to_str().unwrap()]);
            assert_eq!(code, 2, "{stderr}");
            assert!(stderr.contains("locked/out"), "{stderr}");
            assert!(stdout.is_empty(), "nothing ran: {stdout}");
        }
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}
