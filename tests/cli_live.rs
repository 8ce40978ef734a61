#![allow(clippy::unwrap_used, clippy::expect_used)]
//! `wec run --live`: the Foxglove WebSocket server, exercised by a WebSocket client
//! started here (tungstenite): the handshake's subprotocol, `serverInfo` and `advertise`,
//! a subscription, and messages that decode to the same samples as the run's recording.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

#[test]
fn live_messages_decode_to_the_recorded_samples() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let scenario = common::repo().join("assets/scenarios/thesis/ch3-case2.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wec"))
        .arg("run")
        .arg(&scenario)
        .args([
            "--set",
            "simulation.duration_s=1",
            "--set",
            "simulation.window_s=0.5",
            "--live",
            "--rate",
            "10",
            "--live-port",
            "0",
            "--out",
        ])
        .arg(&dir)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // The address is printed on stderr: "live: ws://127.0.0.1:PORT …".
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "no live address");
        if let Some(rest) = line.strip_prefix("live: ") {
            break rest.split_whitespace().next().unwrap().to_string();
        }
    };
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
    let text = |m: Message| -> serde_json::Value {
        let Message::Text(t) = m else {
            panic!("expected a text message, got {m:?}")
        };
        serde_json::from_str(t.as_str()).unwrap()
    };
    let info = text(ws.read().unwrap());
    assert_eq!(info["op"], "serverInfo");
    let adv = text(ws.read().unwrap());
    assert_eq!(adv["op"], "advertise");
    let channel = |topic: &str| {
        adv["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap_or_else(|| panic!("{topic} not advertised"))
            .clone()
    };
    let signals = channel("/wec/signals");
    assert_eq!(signals["schemaEncoding"], "jsonschema");
    let tf = channel("/tf");
    let sub = serde_json::json!({
        "op": "subscribe",
        "subscriptions": [
            { "id": 7, "channelId": signals["id"] },
            { "id": 8, "channelId": tf["id"] },
        ],
    });
    ws.send(Message::text(sub.to_string())).unwrap();
    let mut live = Vec::new();
    let mut transforms = 0;
    while let Ok(m) = ws.read() {
        let Message::Binary(b) = m else { continue };
        assert_eq!(b[0], 1, "messageData opcode");
        let id = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let ns = u64::from_le_bytes(b[5..13].try_into().unwrap());
        match id {
            7 => {
                let s = wec::record::parse_signals(&b[13..]).unwrap();
                assert_eq!(wec::record::time_ns(s.time_s), ns);
                live.push(s);
            }
            8 => transforms += 1,
            other => panic!("unknown subscription {other}"),
        }
    }
    let status = child.wait().unwrap();
    assert!(status.success());
    let recorded = wec::record::read_run(&dir.join("run.mcap"))
        .unwrap()
        .samples;
    assert_eq!(live.len(), recorded.len());
    assert!(live == recorded, "live samples differ from the recording's");
    assert_eq!(transforms, recorded.len());
}
