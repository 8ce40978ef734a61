#![allow(clippy::unwrap_used, clippy::expect_used)]
//! `wec run --live`: the Foxglove WebSocket server as Foxglove's own client library meets
//! it (tests/live/live_client.mjs, `@foxglove/ws-protocol`'s FoxgloveClient, installed by
//! `npm ci --prefix tests/live`, which scripts/test runs): subscriptions at any time and
//! per client, every channel of the recording, the scene's entities, a parameter set and a
//! refused one, a client that vanishes; the session's changes replayed from a scenario's
//! `[[changes]]` give the same summary, bit for bit. And the multibody model served to a
//! plain WebSocket client: its messages are the recording's samples, its tilt is steered.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use serde_json::Value;
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

/// ch3-case2 with its database's path absolute, written into `dir` as `name`, plus `extra`.
fn scenario(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let src = common::repo().join("assets/scenarios/thesis/ch3-case2.toml");
    let hydro = common::repo().join("assets/hydro/buoy_r0.6_h1.2");
    let text = std::fs::read_to_string(src).unwrap().replace(
        "\"../../hydro/buoy_r0.6_h1.2\"",
        &format!("{:?}", hydro.display().to_string()),
    );
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

/// Starts `wec run SCENARIO ARGS --live …` and reads the address it serves.
fn live(scenario: &Path, args: &[&str], out: &Path) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(scenario)
        .args(args)
        .args([
            "--live",
            "--live-port",
            "0",
            "--live-linger",
            "600",
            "--out",
        ])
        .arg(out)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // "live: ws://127.0.0.1:PORT …" on stderr.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live address");
        if let Some(rest) = line.strip_prefix("live: ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
    // The rest of stderr is drained, so the run never blocks on it.
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    (child, url)
}

/// Equal JSON, numbers compared as numbers (JavaScript writes 0.0 as 0).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
        }
        _ => a == b,
    }
}

fn summary_without(path: &Path, keys: &[&str]) -> String {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for k in keys {
        v.as_object_mut().unwrap().remove(*k);
    }
    serde_json::to_string_pretty(&v).unwrap()
}

const RUN: [&str; 6] = [
    "--set",
    "simulation.duration_s=7",
    "--set",
    "simulation.window_s=2",
    "--set",
    "simulation.ramp_s=1",
];

#[test]
fn foxglove_clients_steer_a_live_run_that_its_changes_replay() {
    let client_dir = common::repo().join("tests/live");
    assert!(
        client_dir.join("node_modules/@foxglove/ws-protocol").is_dir(),
        "the test client's packages are not installed: npm ci --prefix tests/live (scripts/test does)"
    );
    let tmp = tempfile::tempdir().unwrap();
    let scn = scenario(tmp.path(), "live.toml", "");
    let out = tmp.path().join("live");
    let (mut wec, url) = live(&scn, &[&RUN[..], &["--rate", "1"]].concat(), &out);
    let node = Command::new("node")
        .arg(client_dir.join("live_client.mjs"))
        .args([url.as_str(), "0.3", "0.3"])
        .current_dir(&client_dir)
        .output()
        .expect("node (Node.js) runs the test client");
    assert!(wec.wait().unwrap().success(), "the live run failed");
    let report: Value = serde_json::from_slice(&node.stdout).unwrap_or_else(|e| {
        panic!(
            "the client's report ({e}): {}{}",
            String::from_utf8_lossy(&node.stdout),
            String::from_utf8_lossy(&node.stderr)
        )
    });
    eprintln!(
        "set → effect in /wec/signals: {} ms wall clock (set at t = {} s, seen at {} s)",
        report["latency_ms"], report["set_sent_at_s"], report["effect_at_s"]
    );
    assert_eq!(report["failures"], serde_json::json!([]), "{report:#}");

    // serverInfo: what is served.
    let caps = report["capabilities"].as_array().unwrap();
    for c in ["parameters", "time"] {
        assert!(caps.iter().any(|x| x == c), "capability {c}: {caps:?}");
    }
    let parameters = report["parameters"].as_array().unwrap();
    for p in ["pto.load_coefficient", "wave.height_m", "wave.period_s"] {
        assert!(parameters.iter().any(|x| x == p), "{p} in {parameters:?}");
    }

    // Every channel subscribed to had messages; /tf none after its unsubscription.
    let counts = &report["counts"];
    for topic in ["/wec/signals", "/scene/water", "/tf"] {
        assert!(counts[topic].as_u64().unwrap_or(0) > 0, "{topic}: {counts}");
    }
    for topic in ["/scene", "/wec/summary"] {
        assert_eq!(counts[topic], 1, "{topic}: {counts}");
    }
    assert_eq!(counts["/wec/events"], 2, "{counts}");
    assert!(
        report["fence_time_s"].is_number(),
        "the unsubscription was confirmed"
    );
    assert_eq!(report["tf_after_unsubscribe"], 0, "{report:#}");
    let samples = counts["/wec/signals"].as_u64().unwrap();
    assert!(counts["/tf"].as_u64().unwrap() < samples / 2, "{counts}");

    // The scene: the mechanism's entities, each on a frame that /tf carries (or the world).
    let entities = report["scene_entities"].as_array().unwrap();
    let ids: Vec<&str> = entities.iter().map(|e| e[0].as_str().unwrap()).collect();
    for id in ["buoy", "flywheel", "frame", "tank_floor"] {
        assert!(ids.contains(&id), "entity {id}: {ids:?}");
    }
    let frames = report["tf_frames"].as_array().unwrap();
    for e in entities {
        let f = &e[1];
        assert!(f == "world" || frames.contains(f), "frame {f} of {e}");
    }
    // The second client got its own scene and signals.
    assert_eq!(
        report["b_scene_entities"].as_u64().unwrap() as usize,
        entities.len()
    );
    assert!(report["b_signals"].as_u64().unwrap() > 0);
    // The vanished client had messages; the run went on to its end.
    assert!(report["c_messages"].as_u64().unwrap() >= 5);

    // The refused value: --set's message, with the key and the range.
    let refusal = report["refusal"].as_str().unwrap_or_default();
    for phrase in [
        "--set pto.load_coefficient=",
        "pto.load_coefficient",
        "≥ 0",
        "got -1",
    ] {
        assert!(refusal.contains(phrase), "{phrase:?} in {refusal:?}");
    }

    // The changes: on /wec/events, in the signals, in the summary and its audit.
    let event = &report["events"][0];
    assert_eq!(event["origin"], "live");
    assert_eq!(
        event["set"],
        serde_json::json!({ "pto.load_coefficient": 0.3 })
    );
    let at_s = event["at_s"].as_f64().unwrap();
    let effect_s = report["effect_at_s"].as_f64().unwrap();
    assert!(at_s >= report["set_sent_at_s"].as_f64().unwrap() && effect_s > at_s);
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let wave = &report["events"][1];
    assert_eq!(wave["origin"], "live");
    assert_eq!(wave["set"], serde_json::json!({ "wave.height_m": 0.3 }));
    let wave_at_s = wave["at_s"].as_f64().unwrap();
    assert!(wave_at_s >= report["wave_set_at_s"].as_f64().unwrap());
    assert_eq!(
        summary["changes"],
        serde_json::json!([
            { "at_s": at_s, "set": { "pto.load_coefficient": 0.3 } },
            { "at_s": wave_at_s, "set": { "wave.height_m": 0.3 } },
        ])
    );
    // The wave's new height in /wec/signals' elevation and on /scene/water: H/2 before
    // (0.085 m), H'/2 once faded in (0.15 m; the water's points hold the crests).
    let f = |k: &str| report[k].as_f64().unwrap();
    eprintln!(
        "wave.height_m 0.17 → 0.3 m at t = {wave_at_s} s: max |η| {} → {} m, water {} → {} m",
        f("elevation_before_m"),
        f("elevation_after_m"),
        f("water_before_m"),
        f("water_after_m")
    );
    assert!(
        (f("elevation_before_m") - 0.085).abs() < 0.002,
        "{report:#}"
    );
    assert!((f("elevation_after_m") - 0.15).abs() < 0.002, "{report:#}");
    assert!((f("water_before_m") - 0.085).abs() < 0.005, "{report:#}");
    assert!((f("water_after_m") - 0.15).abs() < 0.005, "{report:#}");
    // The window (the last whole period, from 4.6 s) takes the end of the fade: flagged,
    // its wave amplitude the new wave's.
    assert_eq!(summary["wave_amplitude_m"].as_f64(), Some(0.15));
    assert_eq!(summary["wave_changed_in_window"], true, "{summary:#}");
    assert!(
        summary["energy_audit"]["residual_fraction"]
            .as_f64()
            .unwrap()
            < 1e-6
    );
    let mut live_summary = report["summary"].clone();
    let mut file_summary = summary.clone();
    file_summary.as_object_mut().unwrap().remove("wall_time_s");
    live_summary.as_object_mut().unwrap().remove("wall_time_s");
    assert!(
        same(&live_summary, &file_summary),
        "/wec/summary is summary.json: {live_summary} against {file_summary}"
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "load_coefficient_n_m_s_rad")
        .unwrap();
    let values: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[0], f[col])
        })
        .collect();
    assert!(values
        .iter()
        .all(|&(t, r)| r == if t > at_s { 0.3 } else { 0.1 }));

    // The session replayed from a scenario's [[changes]]: the same summary, bit for bit.
    let changes = std::fs::read_to_string(out.join("changes.toml")).unwrap();
    let replay = scenario(tmp.path(), "replay.toml", &changes);
    let replay_out = tmp.path().join("replay");
    let status = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(&replay)
        .args(RUN)
        .arg("--out")
        .arg(&replay_out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let ignore = ["wall_time_s", "scenario"];
    assert_eq!(
        summary_without(&out.join("summary.json"), &ignore),
        summary_without(&replay_out.join("summary.json"), &ignore)
    );
    assert_eq!(
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        std::fs::read(replay_out.join("timeseries.csv")).unwrap()
    );
    // Without the change, another run (the change acted).
    let plain = tmp.path().join("plain");
    let status = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(&scn)
        .args(RUN)
        .arg("--out")
        .arg(&plain)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let plain: Value =
        serde_json::from_str(&std::fs::read_to_string(plain.join("summary.json")).unwrap())
            .unwrap();
    assert_ne!(plain["generated_energy_j"], summary["generated_energy_j"]);
}

/// A text message of the protocol.
fn text(m: &Message) -> Option<Value> {
    match m {
        Message::Text(t) => serde_json::from_str(t.as_str()).ok(),
        _ => None,
    }
}

#[test]
fn multibody_live_messages_are_the_recorded_samples_and_its_tilt_is_steered() {
    let tmp = tempfile::tempdir().unwrap();
    let scn = scenario(tmp.path(), "mb.toml", "");
    let dir = tmp.path().join("run");
    let args = [
        "--model",
        "multibody",
        "--set",
        "simulation.duration_s=1.5",
        "--set",
        "simulation.window_s=0.5",
        "--set",
        "frame.tilt_servo=true",
        "--rate",
        "2",
    ];
    let (mut child, url) = live(&scn, &args, &dir);
    let mut req = url.as_str().into_client_request().unwrap();
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        wec::live::SUBPROTOCOL.parse().unwrap(),
    );
    let (mut ws, resp) = tungstenite::connect(req).unwrap();
    assert_eq!(
        resp.headers()["Sec-WebSocket-Protocol"],
        wec::live::SUBPROTOCOL
    );
    let mut channels = std::collections::HashMap::new();
    let mut subscribed = false;
    let mut live = Vec::new();
    let mut events = Vec::new();
    let mut summary = None;
    let mut asked = false;
    while summary.is_none() {
        let m = ws.read().unwrap();
        if let Some(v) = text(&m) {
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    channels.insert(c["topic"].as_str().unwrap().to_string(), c["id"].clone());
                }
            }
            if !subscribed && channels.contains_key("/wec/summary") {
                subscribed = true;
                let sub = serde_json::json!({
                    "op": "subscribe",
                    "subscriptions": [
                        { "id": 7, "channelId": channels["/wec/signals"] },
                        { "id": 8, "channelId": channels["/wec/events"] },
                        { "id": 9, "channelId": channels["/wec/summary"] },
                    ],
                });
                ws.send(Message::text(sub.to_string())).unwrap();
            }
            continue;
        }
        let Message::Binary(b) = m else { continue };
        // Opcode 1: messageData (2 is the time, the protocol's `time` capability).
        if b[0] != 1 {
            assert_eq!(b[0], 2, "a binary opcode of the protocol");
            continue;
        }
        let id = u32::from_le_bytes(b[1..5].try_into().unwrap());
        match id {
            7 => {
                let s = wec::record::parse_signals(&b[13..]).unwrap();
                if !asked && s.time_s >= 0.3 {
                    asked = true;
                    let set = serde_json::json!({
                        "op": "setParameters",
                        "parameters": [{ "name": "frame.tilt_deg", "value": 2.0 }],
                        "id": "tilt",
                    });
                    ws.send(Message::text(set.to_string())).unwrap();
                }
                live.push(s);
            }
            8 => events.push(serde_json::from_slice::<Value>(&b[13..]).unwrap()),
            9 => summary = Some(serde_json::from_slice::<Value>(&b[13..]).unwrap()),
            other => panic!("unknown subscription {other}"),
        }
    }
    ws.close(None).unwrap();
    while ws.read().is_ok() {}
    assert!(child.wait().unwrap().success());
    let recorded = wec::record::read_run(&dir.join("run.mcap"))
        .unwrap()
        .samples;
    assert_eq!(live.len(), recorded.len());
    assert!(live == recorded, "live samples differ from the recording's");
    assert_eq!(events.len(), 1, "{events:?}");
    let at_s = events[0]["at_s"].as_f64().unwrap();
    assert!(at_s >= 0.3);
    // The servo turns the frame towards 2° at 1°/s from the change on.
    let last = live.last().unwrap();
    let expect = (last.time_s - at_s).to_radians();
    assert!(
        (last.frame_tilt_rad - expect).abs() < 0.1 * expect,
        "tilt {} rad, the servo's target {expect} rad",
        last.frame_tilt_rad
    );
    assert!(live
        .iter()
        .filter(|s| s.time_s <= at_s)
        .all(|s| s.frame_tilt_rad.abs() < 1e-6));
    let summary = summary.unwrap();
    assert_eq!(summary["model"], "multibody");
    assert!(summary["energy_audit"]["control_work_j"].as_f64().unwrap() != 0.0);
    assert!(
        summary["energy_audit"]["residual_fraction"]
            .as_f64()
            .unwrap()
            < 1e-3
    );
}

/// The panels of a layout tree (its leaves).
fn panels(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(s) => out.push(s.clone()),
        Value::Object(o) => {
            for k in ["first", "second"] {
                if let Some(n) = o.get(k) {
                    panels(n, out);
                }
            }
        }
        _ => {}
    }
}

#[test]
fn the_saved_foxglove_layout_shows_what_the_server_serves() {
    let path = common::repo().join("assets/foxglove/wec-live.json");
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let config = layout["configById"].as_object().unwrap();
    let mut leaves = Vec::new();
    panels(&layout["layout"], &mut leaves);
    for p in &leaves {
        assert!(config.contains_key(p), "panel {p} has no config");
    }
    for kind in ["3D!", "Plot!", "Parameters!"] {
        assert!(leaves.iter().any(|p| p.starts_with(kind)), "a {kind} panel");
    }
    let names: Vec<&str> = twin::signals::SIGNALS.iter().map(|s| s.name).collect();
    let topics = [
        wec::record::SIGNALS_TOPIC,
        wec::record::TF_TOPIC,
        wec::record::SCENE_TOPIC,
        wec::record::WATER_TOPIC,
        wec::record::EVENTS_TOPIC,
        wec::record::SUMMARY_TOPIC,
    ];
    let text = layout.to_string();
    let mut plotted = 0;
    for (id, c) in config {
        for p in c["paths"].as_array().into_iter().flatten() {
            let v = p["value"].as_str().unwrap();
            let signal = v
                .strip_prefix("/wec/signals.")
                .unwrap_or_else(|| panic!("{id}: {v}"));
            assert!(names.contains(&signal), "{id}: no signal {signal}");
            plotted += 1;
        }
        for t in c["topics"]
            .as_object()
            .into_iter()
            .flatten()
            .map(|(t, _)| t)
        {
            assert!(topics.contains(&t.as_str()), "{id}: no topic {t}");
        }
        if let Some(t) = c["topicPath"].as_str() {
            assert!(topics.contains(&t), "{id}: no topic {t}");
        }
    }
    assert!(plotted >= 4 && text.contains("/scene/water"));
}
