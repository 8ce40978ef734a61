//! `wec run --live [--rate R]`: the run served to Foxglove while it simulates, over the
//! Foxglove WebSocket protocol (`foxglove.websocket.v1`) on localhost, paced at R × real
//! time.
//!
//! The server is part of the run's observer, on the simulation's thread: before the
//! first step it waits for a client to subscribe (so nothing is missed; Ctrl-C stops the
//! wait), and at every output sample it accepts new clients, sends the sample to every
//! subscriber of `/wec/signals` (the recording's JSON, [`crate::record::write_signals`])
//! and, at the recording's `/tf` rate, the link transforms to subscribers of `/tf`, then
//! sleeps until the wall clock has caught up with simulated time / R. Clients are
//! handled as Foxglove's app does: `serverInfo` and `advertise` on connection, their
//! `subscribe` read then; later client messages are not read. A client that goes away is
//! dropped; the run goes on. The simulation itself does not depend on the pacing or the
//! clients, so its outputs are the same with `--live` as without.

use std::io::ErrorKind;
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use serde_json::json;
use tungstenite::handshake::server::{Request, Response};
use tungstenite::{Message, WebSocket};
use twin::mechanism::Mechanism;
use twin::run::{Observer, Sample};

use crate::error::{CliError, CliResult};
use crate::record::{self, FRAME_TRANSFORMS_SCHEMA, SIGNALS_SCHEMA, SIGNALS_TOPIC, TF_TOPIC};

// `LiveArgs::rate` is checked by `LiveServer::bind`.

/// The WebSocket subprotocol of Foxglove's live data.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Channel ids advertised.
const SIGNALS_CHANNEL: u64 = 1;
const TF_CHANNEL: u64 = 2;

/// `--live` and `--rate` of `wec run`.
#[derive(Debug, Clone, clap::Args)]
pub struct LiveArgs {
    /// Serve the run to Foxglove over its WebSocket protocol on localhost while it
    /// simulates (waits for a client first).
    #[arg(long)]
    pub live: bool,
    /// Pace of --live: simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0, requires = "live")]
    pub rate: f64,
    /// Port of --live on 127.0.0.1 (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8765, requires = "live")]
    pub live_port: u16,
}

struct Client {
    ws: WebSocket<TcpStream>,
    /// Subscription ids for the signals and the transforms.
    signals: Option<u32>,
    tf: Option<u32>,
}

/// The live server (an [`Observer`]).
pub struct LiveServer {
    listener: TcpListener,
    clients: Vec<Client>,
    rate: f64,
    started: Option<Instant>,
    mechanism: Mechanism,
    tf_slot: Option<i64>,
    buf: Vec<u8>,
    interrupt: crate::interrupt::Interrupt,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("clients", &self.clients.len())
            .field("rate", &self.rate)
            .finish_non_exhaustive()
    }
}

/// The `advertise` message: the two channels with the recording's schemas.
fn advertise() -> String {
    json!({
        "op": "advertise",
        "channels": [
            {
                "id": SIGNALS_CHANNEL,
                "topic": SIGNALS_TOPIC,
                "encoding": "json",
                "schemaName": SIGNALS_SCHEMA,
                "schema": record::schema_text(SIGNALS_SCHEMA),
                "schemaEncoding": "jsonschema",
            },
            {
                "id": TF_CHANNEL,
                "topic": TF_TOPIC,
                "encoding": "json",
                "schemaName": FRAME_TRANSFORMS_SCHEMA,
                "schema": record::schema_text(FRAME_TRANSFORMS_SCHEMA),
                "schemaEncoding": "jsonschema",
            },
        ],
    })
    .to_string()
}

/// A binary `messageData` frame: opcode 1, subscription id, timestamp (ns), payload.
fn message_data(subscription: u32, ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(13 + payload.len());
    out.push(1);
    out.extend_from_slice(&subscription.to_le_bytes());
    out.extend_from_slice(&ns.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

impl LiveServer {
    /// Binds 127.0.0.1:`port` and prints the address on stderr.
    pub fn bind(
        args: &LiveArgs,
        mechanism: Mechanism,
        interrupt: crate::interrupt::Interrupt,
    ) -> CliResult<Self> {
        if !(args.rate.is_finite() && args.rate > 0.0) {
            return Err(CliError::bad(format!(
                "--rate {}: expected simulated seconds per wall-clock second, above 0",
                args.rate
            )));
        }
        let listener = TcpListener::bind(("127.0.0.1", args.live_port)).map_err(|e| {
            CliError::bad(format!(
                "--live-port {}: cannot listen on 127.0.0.1: {e}; choose another port",
                args.live_port
            ))
        })?;
        let addr = listener
            .local_addr()
            .map_err(|e| CliError::Failed(format!("live server: {e}")))?;
        eprintln!(
            "live: ws://{addr} ({SUBPROTOCOL}), {}× real time; waiting for a client to subscribe",
            args.rate
        );
        Ok(Self {
            listener,
            clients: Vec::new(),
            rate: args.rate,
            started: None,
            mechanism,
            tf_slot: None,
            buf: Vec::new(),
            interrupt,
        })
    }

    /// Completes the handshake of a new connection, sends `serverInfo` and `advertise`
    /// and reads the client's subscriptions.
    fn admit(&mut self, stream: TcpStream) -> Option<Client> {
        stream.set_nonblocking(false).ok()?;
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .ok()?;
        let pick = |req: &Request, mut resp: Response| {
            let offered = req
                .headers()
                .get_all("Sec-WebSocket-Protocol")
                .iter()
                .filter_map(|v| v.to_str().ok())
                .any(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
            if offered {
                if let Ok(v) = SUBPROTOCOL.parse() {
                    resp.headers_mut().insert("Sec-WebSocket-Protocol", v);
                }
            }
            Ok(resp)
        };
        let mut ws = tungstenite::accept_hdr(stream, pick).ok()?;
        let info = json!({
            "op": "serverInfo",
            "name": format!("wec-twin {}", env!("CARGO_PKG_VERSION")),
            "capabilities": [],
            "supportedEncodings": [],
            "metadata": {},
        });
        ws.send(Message::text(info.to_string())).ok()?;
        ws.send(Message::text(advertise())).ok()?;
        let mut client = Client {
            ws,
            signals: None,
            tf: None,
        };
        // The subscriptions (Foxglove sends them right after the advertisement).
        while client.signals.is_none() && client.tf.is_none() {
            let msg = client.ws.read().ok()?;
            let Message::Text(text) = msg else { continue };
            let Ok(v) = serde_json::from_str::<serde_json::Value>(text.as_str()) else {
                continue;
            };
            if v["op"] != "subscribe" {
                continue;
            }
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                let (Some(id), Some(ch)) = (s["id"].as_u64(), s["channelId"].as_u64()) else {
                    continue;
                };
                match ch {
                    SIGNALS_CHANNEL => client.signals = Some(id as u32),
                    TF_CHANNEL => client.tf = Some(id as u32),
                    _ => {}
                }
            }
        }
        Some(client)
    }

    /// Accepts the connections waiting; when `wait`, until one has subscribed or an
    /// interrupt came (then false).
    fn accept(&mut self, wait: bool) -> bool {
        if self.listener.set_nonblocking(true).is_err() {
            return false;
        }
        loop {
            match self.listener.accept() {
                Ok((stream, _)) => {
                    if let Some(c) = self.admit(stream) {
                        self.clients.push(c);
                    }
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if !wait || !self.clients.is_empty() {
                        return true;
                    }
                    if self.interrupt.received().is_some() {
                        return false;
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(_) => return !wait || !self.clients.is_empty(),
            }
        }
    }

    /// Sends `payload` on each subscriber's subscription (`pick`), dropping clients that
    /// went away.
    fn send(&mut self, ns: u64, pick: fn(&Client) -> Option<u32>, payload: &[u8]) {
        self.clients.retain_mut(|c| match pick(c) {
            Some(id) => {
                c.ws.send(Message::binary(message_data(id, ns, payload)))
                    .is_ok()
            }
            None => true,
        });
    }
}

impl Observer for LiveServer {
    /// The live view sends each sample and keeps none.
    fn keeps_samples(&self) -> bool {
        false
    }

    fn sample(&mut self, sample: &Sample) -> bool {
        let first = self.started.is_none();
        if !self.accept(first) {
            return false;
        }
        let started = *self.started.get_or_insert_with(Instant::now);
        let ns = record::time_ns(sample.time_s);
        self.buf.clear();
        if record::write_signals(&mut self.buf, sample).is_ok() {
            let payload = std::mem::take(&mut self.buf);
            self.send(ns, |c| c.signals, &payload);
            self.buf = payload;
        }
        let slot = (sample.time_s * record::TF_RATE_HZ + 1e-6).floor() as i64;
        if self.tf_slot.is_none_or(|s| slot > s) {
            self.tf_slot = Some(slot);
            self.buf.clear();
            if record::write_transforms(&mut self.buf, &self.mechanism, sample).is_ok() {
                let payload = std::mem::take(&mut self.buf);
                self.send(ns, |c| c.tf, &payload);
                self.buf = payload;
            }
        }
        // Pace: simulated time / rate of wall clock since the first sample.
        let due = Duration::from_secs_f64((sample.time_s.max(0.0)) / self.rate);
        let elapsed = started.elapsed();
        if due > elapsed {
            std::thread::sleep(due - elapsed);
        }
        true
    }
}

/// Two observers in turn; the run stops when either asks.
pub struct Both<'a, A: Observer, B: Observer>(pub &'a mut A, pub &'a mut B);

impl<A: Observer, B: Observer> Observer for Both<'_, A, B> {
    fn sample(&mut self, sample: &Sample) -> bool {
        let a = self.0.sample(sample);
        let b = self.1.sample(sample);
        a && b
    }

    fn sample_with_mechanism(
        &mut self,
        sample: &Sample,
        mechanism: Option<&twin::signals::MechanismState>,
    ) -> bool {
        let a = self.0.sample_with_mechanism(sample, mechanism);
        let b = self.1.sample_with_mechanism(sample, mechanism);
        a && b
    }

    fn keeps_samples(&self) -> bool {
        self.0.keeps_samples() || self.1.keeps_samples()
    }
}
