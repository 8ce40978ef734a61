//! `wec follow` spawned as users run it: a `wec run` recording of the stand-in rig (the
//! twin's scenario with the brake's load coefficient 30 % off) and the same data as a
//! CSV in other units through a column map are followed; bad input exits 2 naming the
//! file, key or line, and keeps what was estimated before it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

mod common;

use common::wec;

const SCENARIO: &str = "assets/scenarios/follow/pm-rig.toml";

fn summary(dir: &Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
}

fn load_estimate(s: &serde_json::Value) -> f64 {
    s["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["parameter"] == "load_coefficient_n_m_s_rad")
        .unwrap()["value"]
        .as_f64()
        .unwrap()
}

/// The rig's run (40 s at R_u = 0.13) as a CSV: time in ms, displacement in mm, output
/// speed in rpm; the first `rows` rows, then `tail` as a last line.
fn rig_csv(timeseries: &Path, out: &Path, rows: usize, tail: Option<&str>) {
    let text = std::fs::read_to_string(timeseries).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, x, w, tq, eta) = (
        col("time_s"),
        col("buoy_position_m"),
        col("flywheel_speed_rad_s"),
        col("brake_torque_n_m"),
        col("wave_elevation_m"),
    );
    let mut csv = String::from("t_ms,x_mm,speed_rpm,torque,eta\n");
    for l in lines.take(rows) {
        let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap_or(0.0)).collect();
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            v[t] * 1e3,
            v[x] * 1e3,
            v[w] * 60.0 / std::f64::consts::TAU,
            v[tq],
            v[eta]
        ));
    }
    if let Some(tail) = tail {
        csv.push_str(tail);
        csv.push('\n');
    }
    std::fs::write(out, csv).unwrap();
}

const MAP: &str = r#"[time]
column = "t_ms"
unit = "ms"

[channels.buoy_position_m]
column = "x_mm"
unit = "mm"
noise = 0.001
rate_hz = 50

[channels.flywheel_speed_rad_s]
column = "speed_rpm"
unit = "rpm"
noise = 0.2

[channels.brake_torque_n_m]
column = "torque"
unit = "N·m"
noise = 0.01

[channels.wave_elevation_m]
column = "eta"
noise = 0.002
rate_hz = 10
"#;

#[test]
fn follows_a_recording_and_a_csv_through_a_column_map() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = common::run_rig(
        tmp.path(),
        SCENARIO,
        &[
            "--set",
            "pto.load_coefficient=0.13",
            "--set",
            "simulation.duration_s=40",
            "--set",
            "simulation.window_s=20",
        ],
    );

    // The recording.
    let dir = common::follow_rig(tmp.path(), &rig, SCENARIO, &["--forecast-s", "4"]);
    let s = summary(&dir, "summary.json");
    assert_eq!(s["complete"], true);
    let r_u = load_estimate(&s);
    assert!((r_u / 0.13 - 1.0).abs() < 0.1, "R_u {r_u}");
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0);
    assert!(
        s["forecast"]["forecasts"].as_u64().unwrap() >= 1,
        "{}",
        s["forecast"]
    );
    let csv = std::fs::read_to_string(dir.join("follow.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 2000,
        "a row per 20 ms step over 40 s"
    );
    let mcap = std::fs::read(dir.join("follow.mcap")).unwrap();
    assert_eq!(&mcap[..8], b"\x89MCAP0\r\n");
    let (code, out, err) = wec(&["inspect", dir.join("follow.mcap").to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("/wec/measured") && out.contains("/wec/estimate"),
        "{out}"
    );

    // The same data as a CSV in ms, mm and rpm.
    let csv_path = tmp.path().join("rig.csv");
    rig_csv(&rig.join("timeseries.csv"), &csv_path, usize::MAX, None);
    let map = tmp.path().join("map.toml");
    std::fs::write(&map, MAP).unwrap();
    let dir2 = tmp.path().join("follow-csv");
    let (code, out, err) = wec(&[
        "follow",
        csv_path.to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--channels",
        map.to_str().unwrap(),
        "--out",
        dir2.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let s2 = summary(&dir2, "summary.json");
    let r_u2 = load_estimate(&s2);
    assert!(
        (r_u2 / r_u - 1.0).abs() < 1e-3,
        "CSV {r_u2} against MCAP {r_u}"
    );

    // A malformed line 1001 (20 s in): exit 2 naming the file and line; the 19 s
    // estimated before it kept as follow.incomplete.*.
    let bad_csv = tmp.path().join("bad.csv");
    rig_csv(
        &rig.join("timeseries.csv"),
        &bad_csv,
        999,
        Some("20000,abc,0,0,0"),
    );
    let dir3 = tmp.path().join("follow-bad");
    let (code, out, err) = wec(&[
        "follow",
        bad_csv.to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--channels",
        map.to_str().unwrap(),
        "--out",
        dir3.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{out}\n{err}");
    assert!(
        err.contains("bad.csv: line 1001") && err.contains("x_mm"),
        "{err}"
    );
    assert!(!dir3.join("summary.json").exists());
    let s3 = summary(&dir3, "summary.incomplete.json");
    assert_eq!(s3["complete"], false);
    assert!(
        s3["end_time_s"].as_f64().unwrap() > 15.0,
        "{}",
        s3["end_time_s"]
    );
    assert!(dir3.join("follow.incomplete.csv").exists());
    assert!(dir3.join("follow.incomplete.mcap").exists());

    // A file still being written: its first half there when `wec follow` starts, the
    // rest appended in pieces (the last one without its newline yet); it ends 5 s after
    // the file stops growing, with every sample followed.
    let whole = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = whole.lines().collect();
    let grow = tmp.path().join("grow.csv");
    std::fs::write(&grow, lines[..1000].join("\n") + "\n").unwrap();
    let dir4 = tmp.path().join("follow-grow");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_wec"))
        .args([
            "follow",
            grow.to_str().unwrap(),
            "--scenario",
            SCENARIO,
            "--channels",
            map.to_str().unwrap(),
            "--wait-s",
            "5",
            "--out",
            dir4.to_str().unwrap(),
        ])
        .current_dir(common::repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    for chunk in lines[1000..].chunks(250) {
        std::thread::sleep(std::time::Duration::from_millis(300));
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&grow)
            .unwrap();
        use std::io::Write;
        f.write_all((chunk.join("\n") + "\n").as_bytes()).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", common::text(&out));
    let s4 = summary(&dir4, "summary.json");
    assert_eq!(s4["wait_s"], 5.0);
    assert_eq!(
        s4["end_time_s"], s2["end_time_s"],
        "every appended sample followed"
    );
    assert_eq!(
        load_estimate(&s4),
        r_u2,
        "the same estimate as the whole file's"
    );
}

#[test]
fn a_bad_column_map_names_its_file_key_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("m.csv");
    std::fs::write(&csv, "time_s,x\n0,0\n").unwrap();
    let cases = [
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n[channels.buoy_speed]\nnoise = 1\n",
            "line 3: channels.buoy_speed: unknown channel: expected one of buoy_position_m",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\nunit = \"kg\"\n[channels.wave_elevation_m]\n",
            "line 3: channels.buoy_position_m.unit: unit \"kg\" does not measure buoy_position_m (m): expected m, cm or mm",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n",
            "the wave input needs [channels.wave_elevation_m]",
        ),
        (
            "[channels.buoy_position_m]\ncolumn = \"x\"\n[channels.wave_elevation_m]\ncolumn = \"eta\"\n",
            "m.csv: line 1: no column \"eta\"",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let map = tmp.path().join(format!("map{i}.toml"));
        std::fs::write(&map, text).unwrap();
        let out = tmp.path().join(format!("out{i}"));
        let (code, o, err) = wec(&[
            "follow",
            csv.to_str().unwrap(),
            "--scenario",
            SCENARIO,
            "--channels",
            map.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "case {i}: {o}\n{err}");
        assert!(err.contains(expected), "case {i}: {err}");
        if i < 3 {
            assert!(err.contains(&format!("map{i}.toml")), "case {i}: {err}");
        }
    }
}

const RIG_MULTIBODY: &str = "assets/scenarios/follow/pm-rig-multibody.toml";

/// The multibody stand-in rig as users run it: `wec run --model multibody` of
/// pm-rig-multibody.toml records its sensors' readings beside the true signals
/// (sensors.csv, `/wec/sensors`), and `wec follow` of its recording follows the readings,
/// as it follows the same readings from sensors.csv.
#[test]
fn a_multibody_rig_with_sensors_is_followed_from_its_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = common::run_rig(
        tmp.path(),
        RIG_MULTIBODY,
        &[
            "--model",
            "multibody",
            "--set",
            "simulation.duration_s=40",
            "--set",
            "simulation.window_s=20",
        ],
    );
    // The readings beside the truth: 50 Hz, the noise of [sensors.noise].
    let sensors = std::fs::read_to_string(rig.join("sensors.csv")).unwrap();
    let truth = std::fs::read_to_string(rig.join("timeseries.csv")).unwrap();
    let mut lines = sensors.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,wave_elevation_m,buoy_position_m,flywheel_speed_rad_s,brake_torque_n_m",
        "the measured signals in the signal table's order"
    );
    let header: Vec<&str> = truth.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (tc, xc, wc) = (
        col("time_s"),
        col("buoy_position_m"),
        col("flywheel_speed_rad_s"),
    );
    let (mut n, mut ex, mut ew) = (0usize, 0.0, 0.0);
    for (s, t) in lines.zip(truth.lines().skip(1)) {
        let s: Vec<f64> = s.split(',').map(|v| v.parse().unwrap()).collect();
        let t: Vec<f64> = t.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(s[0], t[tc], "a reading at each output sample");
        ex += (s[2] - t[xc]).powi(2);
        ew += (s[3] - t[wc]).powi(2);
        n += 1;
    }
    assert_eq!(n, truth.lines().count() - 1, "a reading per 20 ms sample");
    assert!(n >= 2000, "{n} readings over 40 s");
    let (sx, sw) = ((ex / n as f64).sqrt(), (ew / n as f64).sqrt());
    eprintln!("sensor noise: displacement {sx} m, output speed {sw} rad/s");
    assert!(
        (sx / 1e-3 - 1.0).abs() < 0.1 && (sw / 0.2 - 1.0).abs() < 0.1,
        "{sx} {sw}"
    );
    let (code, out, err) = wec(&["inspect", rig.join("run.mcap").to_str().unwrap()]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("/wec/sensors"), "{out}");

    let dir = common::follow_rig(tmp.path(), &rig, SCENARIO, &[]);
    let s = summary(&dir, "summary.json");
    let pos = &s["innovations"]["buoy_position_m"];
    eprintln!(
        "followed 40 s of the multibody rig: R_u {}, displacement innovations {}× the noise, {}× real time",
        load_estimate(&s),
        pos["rms_over_noise"],
        s["real_time_factor"]
    );
    assert!(pos["rms_over_noise"].as_f64().unwrap() < 1.5, "{pos}");
    // `wec plot` of the folder: measured against the twin.
    let (code, out, err) = wec(&["plot", dir.to_str().unwrap(), "--format", "svg"]);
    assert_eq!(code, 0, "{out}\n{err}");
    let svg = std::fs::read_to_string(dir.join("plots/follow.svg")).unwrap();
    assert!(
        svg.contains("twin") && svg.contains("measured displacement") && svg.contains("mean NIS"),
        "the follow figure's panels"
    );
    // The same readings from sensors.csv (columns named as the signal table): the same
    // estimate, bit for bit.
    let dir2 = tmp.path().join("follow-csv");
    let (code, out, err) = wec(&[
        "follow",
        rig.join("sensors.csv").to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--out",
        dir2.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert_eq!(
        load_estimate(&summary(&dir2, "summary.json")),
        load_estimate(&s),
        "sensors.csv and /wec/sensors hold the same readings"
    );
}

/// 40 s of the lumped rig (R_u = 0.13) as the CSV lines of [`rig_csv`] (header first).
fn rig_lines(tmp: &Path, seconds: u32) -> Vec<String> {
    let rig = tmp.join(format!("rig{seconds}"));
    let (code, out, err) = wec(&[
        "run",
        SCENARIO,
        "--set",
        "pto.load_coefficient=0.13",
        "--set",
        &format!("simulation.duration_s={seconds}"),
        "--set",
        "simulation.window_s=20",
        "--no-record",
        "--out",
        rig.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let csv = tmp.join(format!("rig{seconds}.csv"));
    rig_csv(&rig.join("timeseries.csv"), &csv, usize::MAX, None);
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// A rig logger on a TCP port: serves `lines` to the first client that connects, in
/// pieces, then holds the connection open until `hold` says (or its sender is dropped)
/// before closing it.
fn logger(
    lines: Vec<String>,
    hold: std::sync::mpsc::Receiver<()>,
) -> (u16, std::thread::JoinHandle<()>) {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let thread = std::thread::spawn(move || {
        use std::io::Write;
        let (mut s, _) = listener.accept().unwrap();
        for chunk in lines.chunks(250) {
            // A piece may end inside a line: the reader keeps it until its newline.
            let text = chunk.join("\n") + "\n";
            let (a, b) = text.split_at(text.len() / 2);
            if s.write_all(a.as_bytes()).is_err() {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
            if s.write_all(b.as_bytes()).is_err() {
                return;
            }
        }
        let _ = hold.recv_timeout(std::time::Duration::from_secs(120));
    });
    (port, thread)
}

/// `wec follow tcp://127.0.0.1:PORT`: a rig logger's line stream (the test's writer
/// thread serves it) in the column map's CSV gives the file's estimate bit for bit; JSON
/// lines with a malformed line stop with exit 2 naming the line and the column, what was
/// estimated kept; a stream that stalls is ended after --wait-s and what was estimated
/// written.
#[test]
fn follows_a_line_stream_on_a_tcp_port() {
    let tmp = tempfile::tempdir().unwrap();
    let lines = rig_lines(tmp.path(), 40);
    let map = tmp.path().join("map.toml");
    std::fs::write(&map, MAP).unwrap();
    let follow = |source: &str, out: &Path, wait: &str| {
        wec(&[
            "follow",
            source,
            "--scenario",
            SCENARIO,
            "--channels",
            map.to_str().unwrap(),
            "--wait-s",
            wait,
            "--out",
            out.to_str().unwrap(),
        ])
    };

    // The file.
    let csv = tmp.path().join("rig.csv");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let file_dir = tmp.path().join("file");
    let (code, out, err) = follow(csv.to_str().unwrap(), &file_dir, "0");
    assert_eq!(code, 0, "{out}\n{err}");
    let file = summary(&file_dir, "summary.json");

    // The same lines from a logger that closes the connection at the end.
    let (port, writer) = logger(lines.clone(), std::sync::mpsc::channel().1);
    let dir = tmp.path().join("tcp");
    let (code, out, err) = follow(&format!("tcp://127.0.0.1:{port}"), &dir, "5");
    writer.join().unwrap();
    assert_eq!(code, 0, "{out}\n{err}");
    let s = summary(&dir, "summary.json");
    assert_eq!(s["end"], "closed by the rig logger");
    assert_eq!(s["end_time_s"], file["end_time_s"]);
    assert_eq!(
        load_estimate(&s),
        load_estimate(&file),
        "the file's estimate"
    );

    // JSON lines, line 1001 malformed (its x_mm not a number).
    let header: Vec<&str> = lines[0].split(',').collect();
    let mut json_lines: Vec<String> = lines[1..]
        .iter()
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let fields: Vec<String> = header
                .iter()
                .zip(&v)
                .map(|(h, x)| format!("\"{h}\": {x}"))
                .collect();
            format!("{{{}}}", fields.join(", "))
        })
        .collect();
    json_lines[1000] = "{\"t_ms\": 20020, \"x_mm\": abc}".into();
    let (port, writer) = logger(json_lines.clone(), std::sync::mpsc::channel().1);
    let dir = tmp.path().join("tcp-json");
    let (code, out, err) = follow(&format!("tcp://127.0.0.1:{port}"), &dir, "5");
    writer.join().unwrap();
    assert_eq!(code, 2, "{out}\n{err}");
    assert!(
        err.contains(&format!(
            "tcp://127.0.0.1:{port}: line 1001: column 25: not a JSON object of numbers"
        )),
        "{err}"
    );
    let s = summary(&dir, "summary.incomplete.json");
    assert_eq!(s["complete"], false);
    assert!(
        s["end_time_s"].as_f64().unwrap() > 15.0,
        "{}",
        s["end_time_s"]
    );

    // A stream that stalls after 20 s of data: ended 2 s later, what was estimated
    // written.
    let (release, hold) = std::sync::mpsc::channel();
    let (port, writer) = logger(json_lines[..1000].to_vec(), hold);
    let dir = tmp.path().join("tcp-stall");
    let (code, out, err) = follow(&format!("tcp://127.0.0.1:{port}"), &dir, "2");
    // The logger still holds the connection open: the follower ended by its timeout.
    release.send(()).unwrap();
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(err.contains("the stream stalled"), "{err}");
    let s = summary(&dir, "summary.json");
    assert_eq!(s["end"], "stalled: no data for --wait-s");
    assert_eq!(s["wait_s"], 2.0);
    assert!(
        s["end_time_s"].as_f64().unwrap() > 17.0,
        "{}",
        s["end_time_s"]
    );
    writer.join().unwrap();

    // Nobody listening: a stated error once --wait-s has passed.
    let free = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = free.local_addr().unwrap().port();
    drop(free);
    let (code, _, err) = follow(
        &format!("tcp://127.0.0.1:{port}"),
        &tmp.path().join("none"),
        "1",
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("cannot connect within 1 s"), "{err}");
}

/// `wec follow --live`: a Foxglove client (tests/live/follow_client.mjs, Foxglove's own
/// protocol library) gets the measurements, the estimate and an alarm as the twin follows
/// a rig whose displacement sensor jumps 3 cm at 70 s (after the filter's 60 s warm-up),
/// then the summary.
#[test]
fn follow_live_serves_the_estimate_and_an_alarm() {
    let client_dir = common::repo().join("tests/live");
    assert!(
        client_dir.join("node_modules/@foxglove/ws-protocol").is_dir(),
        "the test client's packages are not installed: npm ci --prefix tests/live (scripts/test does)"
    );
    let tmp = tempfile::tempdir().unwrap();
    let mut lines = rig_lines(tmp.path(), 90);
    for l in lines.iter_mut().skip(1) {
        let mut v: Vec<String> = l.split(',').map(str::to_string).collect();
        let t_ms: f64 = v[0].parse().unwrap();
        if t_ms >= 70_000.0 {
            v[1] = format!("{}", v[1].parse::<f64>().unwrap() + 30.0);
        }
        *l = v.join(",");
    }
    let csv = tmp.path().join("rig.csv");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let map = tmp.path().join("map.toml");
    std::fs::write(&map, MAP).unwrap();
    let out = tmp.path().join("follow");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_wec"))
        .args(["follow", csv.to_str().unwrap(), "--scenario", SCENARIO])
        .args(["--channels", map.to_str().unwrap()])
        .args([
            "--live",
            "--rate",
            "1000",
            "--live-port",
            "0",
            "--live-linger",
            "30",
        ])
        .arg("--out")
        .arg(&out)
        .current_dir(common::repo())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::BufRead;
    let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live address");
        if let Some(rest) = line.strip_prefix("live: ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    let node = std::process::Command::new("node")
        .arg(client_dir.join("follow_client.mjs"))
        .arg(&url)
        .current_dir(&client_dir)
        .output()
        .expect("node (Node.js) runs the test client");
    assert!(child.wait().unwrap().success(), "wec follow --live failed");
    let report: serde_json::Value = serde_json::from_slice(&node.stdout).unwrap_or_else(|e| {
        panic!(
            "the client's report ({e}): {}{}",
            String::from_utf8_lossy(&node.stdout),
            String::from_utf8_lossy(&node.stderr)
        )
    });
    eprintln!("{report}");
    assert_eq!(report["failures"], serde_json::json!([]), "{report}");
    for topic in [
        "/wec/measured",
        "/wec/estimate",
        "/wec/alarms",
        "/wec/summary",
    ] {
        assert!(
            report["topics"]
                .as_array()
                .unwrap()
                .iter()
                .any(|t| t == topic),
            "{topic} advertised: {report}"
        );
    }
    assert!(
        report["counts"]["/wec/estimate"].as_u64().unwrap() > 1000,
        "{report}"
    );
    assert!(
        report["counts"]["/wec/measured"].as_u64().unwrap() > 1000,
        "{report}"
    );
    let est = &report["first_estimate"];
    assert!(
        est["buoy_position_m"].is_number() && est["load_coefficient_n_m_s_rad"].is_number(),
        "{est}"
    );
    let alarm = &report["first_alarm"];
    assert_eq!(alarm["channel"], "buoy_position_m", "{alarm}");
    let t = report["alarm_log_time_s"].as_f64().unwrap();
    assert!(
        (70.0..=90.0).contains(&t),
        "the alarm at its window's end: {t} s"
    );
    assert_eq!(report["summary"]["complete"], true, "{report}");
    let s = summary(&out, "summary.json");
    assert!(!s["alarms"].as_array().unwrap().is_empty());
}
