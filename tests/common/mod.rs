//! What the command-line tests share: the repository root and a way to spawn `wec`.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the built `wec` in the repository root: (exit code, stdout, stderr).
pub fn wec(args: &[&str]) -> (i32, String, String) {
    wec_env(args, &[])
}

/// [`wec`] with these environment variables set.
pub fn wec_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wec"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(repo())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Stops a running `wec` with SIGINT as Ctrl-C does and waits for what it writes.
#[cfg(unix)]
pub fn interrupt(child: std::process::Child) -> Output {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    child.wait_with_output().unwrap()
}

/// A finished process, for assertion messages: exit status, stdout and stderr.
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The head of a sweep file of both models over ch3-case2 in short runs (a 4 s wave
/// ramp, 12 s, the last 4.8 s the window); a test adds its axes.
pub const SHORT_SWEEP_OF_BOTH_MODELS: &str = r#"format = 1
scenario = "builtin:scenarios/thesis/ch3-case2.toml"
models = ["lumped", "multibody"]

[set]
"simulation.duration_s" = 12.0
"simulation.ramp_s" = 4.0
"simulation.window_s" = 4.8
"#;

/// Runs the stand-in rig `scenario` (a path from the repository root) with `args` into
/// `DIR/rig` and asserts it succeeded; returns that folder.
pub fn run_rig(dir: &std::path::Path, scenario: &str, args: &[&str]) -> PathBuf {
    let rig = dir.join("rig");
    let mut all = vec!["run", scenario];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", rig.to_str().unwrap()]);
    let (code, out, err) = wec(&all);
    assert_eq!(code, 0, "the rig's run: {out}\n{err}");
    rig
}

/// Follows the rig's recording `rig/run.mcap` with the twin `scenario` and `args` into
/// `DIR/follow` and asserts it succeeded; returns that folder.
pub fn follow_rig(
    dir: &std::path::Path,
    rig: &std::path::Path,
    scenario: &str,
    args: &[&str],
) -> PathBuf {
    let out_dir = dir.join("follow");
    let mcap = rig.join("run.mcap");
    let mut all = vec!["follow", mcap.to_str().unwrap(), "--scenario", scenario];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out_dir.to_str().unwrap()]);
    let (code, out, err) = wec(&all);
    assert_eq!(code, 0, "following the rig: {out}\n{err}");
    out_dir
}
