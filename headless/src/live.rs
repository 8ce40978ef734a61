//! `wec run --live [--rate R]`: the run served to Foxglove while it simulates, over the
//! Foxglove WebSocket protocol (subprotocol `foxglove.sdk.v1`) on localhost, paced at R × real
//! time, with the rig steered from Foxglove's Parameters panel.
//!
//! The server is the Foxglove SDK's (`foxglove` crate, `websocket` feature): it runs on
//! its own threads (a tokio runtime), reads every client all the time and keeps each
//! client's subscriptions, so panels may subscribe and unsubscribe at any time and several
//! clients may watch at once. The run's side is an [`Observer`] on the simulation's
//! thread: before the first step it waits for a client to subscribe to a channel (so
//! nothing is missed; Ctrl-C stops the wait); at every output sample it logs the
//! recording's messages (the same bytes, [`crate::record`]'s encoders) on the channels of
//! the recording — `/wec/signals` every sample, `/tf` and `/scene/water` at their rates,
//! `/wec/events` for each change of the running scenario — broadcasts the simulation time
//! (the protocol's `time` capability, at most every 10 ms of wall clock), then sleeps until the wall clock has caught up with
//! simulated time / R. `/scene` (the mechanism) is sent to each client when it subscribes
//! to it, `/wec/summary` once at the end.
//!
//! **A slow client never holds the run up.** Logging only queues a message for each
//! subscribed client: each client has a bounded queue of [`MESSAGE_BACKLOG`] messages, and
//! when it is full the oldest are dropped (for that client alone). The protocol's other
//! messages (advertisements, parameter values, status) have a queue of the same size; a
//! client that lets that one fill is disconnected. A client that goes away is forgotten;
//! the run goes on.
//!
//! **Parameters.** The keys a running scenario can change (`twin::scenario::CHANGE_KEYS`
//! that this run has: the load coefficient, the tilt servo's target, the controllers'
//! modes and set-points) are the server's parameters, named as `--set` names them. A value
//! set from Foxglove is checked as `--set` checks it (a refusal is an error status with
//! `--set`'s message, the key and what was expected) and acts at the next step through
//! `twin::changes` (the actuators, a controller's retune); it is recorded on
//! `/wec/events`, listed in summary.json and written to `changes.toml` as `[[changes]]`,
//! so a scenario with those tables replays the session bit for bit.
//!
//! The simulation does not depend on the pacing or the clients: its outputs are the same
//! with `--live` as without, but for the changes the clients make.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use foxglove::websocket::{
    AnyClient, Capability, ChannelView, Client, GetParametersResponder, Parameter,
    ParameterHandler, ParameterValue, ServerListener, SetParametersResponder,
};
use foxglove::{
    Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use twin::changes::{Journal, Requests};
use twin::mechanism::Mechanism;
use twin::run::{Observer, Sample};
use twin::scenario::{Scenario, CHANGE_KEYS};

use crate::error::{CliError, CliResult};
use crate::record::{
    self, CHANGE_SCHEMA, EVENTS_TOPIC, FRAME_TRANSFORMS_SCHEMA, SCENE_RATE_HZ, SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA, SIGNALS_SCHEMA, SIGNALS_TOPIC, SUMMARY_SCHEMA, SUMMARY_TOPIC, TF_RATE_HZ,
    TF_TOPIC, WATER_TOPIC,
};

/// The WebSocket subprotocol the server speaks: the SDK's name for the Foxglove WebSocket
/// protocol (the same messages as `foxglove.websocket.v1`, which the SDK's server does not
/// accept: a client that offers only that name is refused with HTTP 400).
pub const SUBPROTOCOL: &str = "foxglove.sdk.v1";

/// Messages queued per client before the oldest are dropped (at 100 samples per
/// simulated second and --rate 10, about two wall-clock seconds of every channel).
pub const MESSAGE_BACKLOG: usize = 4096;

/// How often the simulation time is broadcast at most, in wall-clock time (every sample
/// at `--rate 1` and a 10 ms output interval).
const TIME_INTERVAL: Duration = Duration::from_millis(10);

/// `--live`, `--rate`, `--live-port` and `--live-linger` of `wec run`.
#[derive(Debug, Clone, clap::Args)]
pub struct LiveArgs {
    /// Serve the run to Foxglove over its WebSocket protocol on localhost while it
    /// simulates (waits for a client first); its Parameters panel steers the rig.
    #[arg(long)]
    pub live: bool,
    /// Pace of --live: simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 1.0, requires = "live")]
    pub rate: f64,
    /// Port of --live on 127.0.0.1 (0: any free port; the address is printed).
    #[arg(long, default_value_t = 8765, requires = "live")]
    pub live_port: u16,
    /// After the run, --live keeps serving the final state and the summary until every
    /// client has disconnected or this many seconds have passed.
    #[arg(long, default_value_t = 5.0, requires = "live")]
    pub live_linger: f64,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// What the server's threads share with the run's.
struct Shared {
    /// The `/scene` channel and its message, sent to each client that subscribes (a
    /// run's).
    scene: Option<(Arc<RawChannel>, Vec<u8>)>,
    /// Simulation time of the latest sample, ns.
    now_ns: AtomicU64,
    /// Whether a client has subscribed to something yet.
    subscribed: Mutex<bool>,
    wake: Condvar,
    /// The parameters this run serves (none for a followed rig).
    names: Vec<&'static str>,
}

struct Listener(Arc<Shared>);

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        if let Some((scene, message)) = &self.0.scene {
            if channel.topic() == SCENE_TOPIC {
                let ns = self.0.now_ns.load(Ordering::Acquire);
                scene.log_with_meta_to_sink(
                    message,
                    PartialMetadata::with_log_time(ns),
                    client.sink_id(),
                );
            }
        }
        *lock(&self.0.subscribed) = true;
        self.0.wake.notify_all();
    }
}

/// The parameter of a key in a scenario, as the Parameters panel shows it.
fn parameter(scn: &Scenario, key: &str) -> Parameter {
    let mode = |v: serde_json::Value| v.as_str().unwrap_or_default().to_string();
    match key {
        "pto.load_coefficient" => Parameter::float64(key, scn.pto.load_coefficient),
        "frame.tilt_deg" => Parameter::float64(key, scn.frame.tilt_deg),
        "pto.losses.clutch_drag_torque_n_m" => {
            Parameter::float64(key, scn.pto.losses.clutch_drag_torque_n_m)
        }
        "pto.losses.bearing_drag_torque_n_m" => {
            Parameter::float64(key, scn.pto.losses.bearing_drag_torque_n_m)
        }
        "pto.losses.rack_mesh_efficiency" => {
            Parameter::float64(key, scn.pto.losses.rack_mesh_efficiency)
        }
        "pto.losses.gear_mesh_efficiency" => {
            Parameter::float64(key, scn.pto.losses.gear_mesh_efficiency)
        }
        "control.stiffness.mode" => Parameter::string(
            key,
            mode(serde_json::to_value(scn.control.stiffness.mode).unwrap_or_default()),
        ),
        "control.stiffness.cylinder_force_n" => {
            Parameter::float64(key, scn.control.stiffness.cylinder_force_n)
        }
        "control.inertia.mode" => Parameter::string(
            key,
            mode(serde_json::to_value(scn.control.inertia.mode).unwrap_or_default()),
        ),
        "wave.height_m" | "wave.period_s" => match scn.wave {
            twin::scenario::Wave::Regular {
                height_m,
                frequency_rad_s,
            } => Parameter::float64(
                key,
                if key == "wave.height_m" {
                    height_m
                } else {
                    std::f64::consts::TAU / frequency_rad_s
                },
            ),
            _ => Parameter::empty(key),
        },
        "wave.significant_height_m" | "wave.peak_period_s" => {
            use twin::waves::Spectrum;
            let (hs, tp) = match &scn.wave {
                twin::scenario::Wave::Irregular {
                    spectrum:
                        Spectrum::PiersonMoskowitz {
                            significant_height_m,
                            peak_period_s,
                        }
                        | Spectrum::Jonswap {
                            significant_height_m,
                            peak_period_s,
                            ..
                        },
                    ..
                } => (*significant_height_m, *peak_period_s),
                _ => return Parameter::empty(key),
            };
            Parameter::float64(key, if key == "wave.peak_period_s" { tp } else { hs })
        }
        _ => Parameter::empty(key),
    }
}

/// A parameter's value as a `--set` value.
fn toml_value(v: &ParameterValue) -> Option<toml::Value> {
    Some(match v {
        ParameterValue::Float64(x) => toml::Value::Float(*x),
        ParameterValue::Integer(n) => toml::Value::Float(*n as f64),
        ParameterValue::Bool(b) => toml::Value::Boolean(*b),
        ParameterValue::String(s) => toml::Value::String(s.clone()),
        _ => return None,
    })
}

impl Shared {
    fn values(&self, scn: &Scenario, names: &[String]) -> Vec<Parameter> {
        self.names
            .iter()
            .filter(|n| names.is_empty() || names.iter().any(|m| m == *n))
            .map(|n| parameter(scn, n))
            .collect()
    }
}

/// The parameter handler of a run's server: where its changes are asked for.
struct Parameters(Arc<Shared>, Requests);

impl ParameterHandler for Parameters {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let scn = self.1.scenario();
        responder.respond(self.0.values(&scn, &names));
    }

    fn set(
        &self,
        client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let names: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();
        let mut set = Vec::with_capacity(parameters.len());
        for p in &parameters {
            match p.value.as_ref().and_then(toml_value) {
                Some(v) => set.push((p.name.clone(), v)),
                None => {
                    client.send_error(format!(
                        "{}: expected a number, a string or a boolean",
                        p.name
                    ));
                    let scn = self.1.scenario();
                    responder.respond(self.0.values(&scn, &names));
                    return;
                }
            }
        }
        let scn = match self.1.ask(set) {
            Ok(scn) => scn,
            Err(message) => {
                client.send_error(message);
                self.1.scenario()
            }
        };
        responder.respond(self.0.values(&scn, &names));
    }
}

/// What a run serves besides the summary: the recording's channels, logged to at its
/// samples, and the changes of the running scenario.
struct RunLive {
    signals: Arc<RawChannel>,
    tf: Arc<RawChannel>,
    water_channel: Arc<RawChannel>,
    events: Arc<RawChannel>,
    mechanism: Mechanism,
    water: record::WaterMessages,
    tf_slot: Option<i64>,
    water_slot: Option<i64>,
    requests: Requests,
    journal: Journal,
    journal_seen: usize,
}

/// The live server: a run's (an [`Observer`] of its samples, [`LiveServer::bind`]) or a
/// followed rig's (JSON channels logged to by [`LiveServer::log_json`],
/// [`LiveServer::bind_channels`]).
pub struct LiveServer {
    handle: Option<WebSocketServerHandle>,
    /// The SDK's context of the channels (the server holds it weakly).
    _context: Arc<Context>,
    summary: Arc<RawChannel>,
    /// A run's channels and changes.
    run: Option<RunLive>,
    /// A followed rig's channels, by topic.
    topics: Vec<(&'static str, Arc<RawChannel>)>,
    shared: Arc<Shared>,
    rate: f64,
    linger_s: f64,
    started: Option<Instant>,
    buf: Vec<u8>,
    interrupt: crate::interrupt::Interrupt,
    last_ns: u64,
    /// When the simulation time was last broadcast.
    last_time: Option<Instant>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("rate", &self.rate)
            .finish_non_exhaustive()
    }
}

/// The parameters a run serves: the keys of `CHANGE_KEYS` that its model and its
/// controllers can take.
fn served(scn: &Scenario, requests: &Requests) -> Vec<&'static str> {
    CHANGE_KEYS
        .iter()
        .map(|(k, _)| *k)
        .filter(|k| {
            let value = parameter(scn, k)
                .value
                .unwrap_or(ParameterValue::Bool(false));
            let Some(v) = toml_value(&value) else {
                return false;
            };
            // What a change to the present value would say: a key this run cannot take
            // is refused whatever its value.
            requests.check(vec![((*k).to_string(), v)]).is_ok()
        })
        .collect()
}

/// The checks of `--rate` and `--live-linger`.
fn check_args(args: &LiveArgs) -> CliResult<()> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        return Err(CliError::bad(format!(
            "--rate {}: expected simulated seconds per wall-clock second, above 0",
            args.rate
        )));
    }
    if !(args.live_linger.is_finite() && args.live_linger >= 0.0) {
        return Err(CliError::bad(format!(
            "--live-linger {}: expected seconds, 0 or more",
            args.live_linger
        )));
    }
    Ok(())
}

fn failed(e: &dyn std::fmt::Display) -> CliError {
    CliError::Failed(format!("live server: {e}"))
}

/// A JSON channel of `ctx` on `topic` with the schema `name` (`schema`'s text).
fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    name: &str,
    schema: Vec<u8>,
) -> CliResult<Arc<RawChannel>> {
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(name, "jsonschema", schema))
        .build_raw()
        .map_err(|e| failed(&e))
}

/// A channel of `ctx` with one of the recording's schemas.
fn channel(ctx: &Arc<Context>, topic: &str, schema: &str) -> CliResult<Arc<RawChannel>> {
    json_channel(ctx, topic, schema, record::schema_text(schema).into_bytes())
}

/// Starts the SDK's server on 127.0.0.1:`port` over `ctx`, with the parameter handler of
/// a run, and prints its address on stderr.
fn start(
    args: &LiveArgs,
    ctx: &Arc<Context>,
    shared: &Arc<Shared>,
    parameters: Option<Requests>,
) -> CliResult<WebSocketServerHandle> {
    let mut server = WebSocketServer::new()
        .name(format!("wec-twin {}", env!("CARGO_PKG_VERSION")))
        .bind("127.0.0.1", args.live_port)
        .context(ctx)
        .capabilities([Capability::Time])
        .listener(Arc::new(Listener(Arc::clone(shared))))
        .message_backlog_size(MESSAGE_BACKLOG);
    if let Some(requests) = parameters {
        server = server.parameter_handler(Arc::new(Parameters(Arc::clone(shared), requests)));
    }
    let handle = server.start_blocking().map_err(|e| {
        CliError::bad(format!(
            "--live-port {}: cannot listen on 127.0.0.1: {e}; choose another port",
            args.live_port
        ))
    })?;
    eprintln!(
        "live: ws://127.0.0.1:{} ({SUBPROTOCOL}), {}× real time; waiting for a client to subscribe",
        handle.port(),
        args.rate
    );
    Ok(handle)
}

impl LiveServer {
    /// Starts the server of a run on 127.0.0.1:`port` and prints its address on stderr.
    /// `requests` takes the changes from the Parameters panel, `journal` tells the
    /// changes applied.
    pub fn bind(
        args: &LiveArgs,
        scn: &Scenario,
        mechanism: Mechanism,
        requests: Requests,
        journal: Journal,
        interrupt: crate::interrupt::Interrupt,
    ) -> CliResult<Self> {
        check_args(args)?;
        let ctx = Context::new();
        let scene = channel(&ctx, SCENE_TOPIC, SCENE_UPDATE_SCHEMA)?;
        let scene_message = record::scene_message(&mechanism, scn, 0).map_err(|e| failed(&e))?;
        let wave = twin::run::wave_field(scn)?;
        let run = RunLive {
            signals: channel(&ctx, SIGNALS_TOPIC, SIGNALS_SCHEMA)?,
            tf: channel(&ctx, TF_TOPIC, FRAME_TRANSFORMS_SCHEMA)?,
            water_channel: channel(&ctx, WATER_TOPIC, SCENE_UPDATE_SCHEMA)?,
            events: channel(&ctx, EVENTS_TOPIC, CHANGE_SCHEMA)?,
            water: record::WaterMessages::new(&wave, scn.buoy.radius_m),
            mechanism,
            tf_slot: None,
            water_slot: None,
            requests: requests.clone(),
            journal,
            journal_seen: 0,
        };
        let summary = channel(&ctx, SUMMARY_TOPIC, SUMMARY_SCHEMA)?;
        let names = served(scn, &requests);
        let shared = Arc::new(Shared {
            scene: Some((scene, scene_message)),
            now_ns: AtomicU64::new(0),
            subscribed: Mutex::new(false),
            wake: Condvar::new(),
            names,
        });
        let handle = start(args, &ctx, &shared, Some(requests))?;
        Ok(Self::new(
            args,
            ctx,
            handle,
            shared,
            summary,
            Some(run),
            Vec::new(),
            interrupt,
        ))
    }

    /// Starts the server of a followed rig (`wec follow --live`): a JSON channel per
    /// (topic, schema name, JSON Schema) of `channels`, logged to with
    /// [`LiveServer::log_json`], and `/wec/summary`; no parameters.
    pub fn bind_channels(
        args: &LiveArgs,
        channels: &[(&'static str, &'static str, serde_json::Value)],
        interrupt: crate::interrupt::Interrupt,
    ) -> CliResult<Self> {
        check_args(args)?;
        let ctx = Context::new();
        let mut topics = Vec::with_capacity(channels.len());
        for (topic, name, schema) in channels {
            let text = serde_json::to_vec(schema).map_err(|e| failed(&e))?;
            topics.push((*topic, json_channel(&ctx, topic, name, text)?));
        }
        let summary = json_channel(
            &ctx,
            SUMMARY_TOPIC,
            "wec.FollowSummary",
            br#"{"title":"follow summary","type":"object"}"#.to_vec(),
        )?;
        let shared = Arc::new(Shared {
            scene: None,
            now_ns: AtomicU64::new(0),
            subscribed: Mutex::new(false),
            wake: Condvar::new(),
            names: Vec::new(),
        });
        let handle = start(args, &ctx, &shared, None)?;
        Ok(Self::new(
            args, ctx, handle, shared, summary, None, topics, interrupt,
        ))
    }

    #[allow(clippy::too_many_arguments)]
    fn new(
        args: &LiveArgs,
        ctx: Arc<Context>,
        handle: WebSocketServerHandle,
        shared: Arc<Shared>,
        summary: Arc<RawChannel>,
        run: Option<RunLive>,
        topics: Vec<(&'static str, Arc<RawChannel>)>,
        interrupt: crate::interrupt::Interrupt,
    ) -> Self {
        Self {
            handle: Some(handle),
            _context: ctx,
            summary,
            run,
            topics,
            shared,
            rate: args.rate,
            linger_s: args.live_linger,
            started: None,
            buf: Vec::with_capacity(1 << 14),
            interrupt,
            last_ns: 0,
            last_time: None,
        }
    }

    /// Logs `message` on the followed rig's channel `topic` at time `t_s` (waiting for a
    /// first subscription before the first message), broadcasts the time and paces;
    /// false when an interrupt came. A topic it does not serve is ignored.
    pub fn log_json(&mut self, topic: &str, message: &serde_json::Value, t_s: f64) -> bool {
        let Some(started) = self.begin() else {
            return false;
        };
        let ns = self.now(t_s);
        self.buf.clear();
        if serde_json::to_writer(&mut self.buf, message).is_ok() {
            if let Some((_, ch)) = self.topics.iter().find(|(t, _)| *t == topic) {
                Self::log(ch, &self.buf, ns);
            }
        }
        self.tick(started, t_s, ns)
    }

    /// The wall clock of the first message, waiting for a first subscription before it;
    /// `None` when an interrupt came first.
    fn begin(&mut self) -> Option<Instant> {
        if self.started.is_none() && !self.wait_for_subscriber() {
            return None;
        }
        Some(*self.started.get_or_insert_with(Instant::now))
    }

    /// The log time of `t_s` (never before the last), the clients' clock set to it.
    fn now(&mut self, t_s: f64) -> u64 {
        let ns = record::time_ns(t_s).max(self.last_ns);
        self.last_ns = ns;
        self.shared.now_ns.store(ns, Ordering::Release);
        ns
    }

    /// The time broadcast (at most every [`TIME_INTERVAL`] of wall clock: a `time`
    /// message is a control message, and a client whose control queue fills is
    /// disconnected), then the pace: `t_s` / rate of wall clock since `started`.
    fn tick(&mut self, started: Instant, t_s: f64, ns: u64) -> bool {
        if self.last_time.is_none_or(|t| t.elapsed() >= TIME_INTERVAL) {
            self.last_time = Some(Instant::now());
            if let Some(h) = &self.handle {
                h.broadcast_time(ns);
            }
        }
        let due = Duration::from_secs_f64(t_s.max(0.0) / self.rate);
        let elapsed = started.elapsed();
        if due > elapsed {
            std::thread::sleep(due - elapsed);
        }
        self.interrupt.received().is_none()
    }

    /// Waits for a first subscription; false when an interrupt came first.
    fn wait_for_subscriber(&self) -> bool {
        let mut subscribed = lock(&self.shared.subscribed);
        while !*subscribed {
            if self.interrupt.received().is_some() {
                return false;
            }
            subscribed = self
                .shared
                .wake
                .wait_timeout(subscribed, Duration::from_millis(50))
                .map(|(g, _)| g)
                .unwrap_or_else(|e| e.into_inner().0);
        }
        true
    }

    fn log(channel: &RawChannel, payload: &[u8], ns: u64) {
        channel.log_with_meta(payload, PartialMetadata::with_log_time(ns));
    }

    /// Logs the changes applied since the last call on `/wec/events`, and tells the
    /// clients the parameters' new values.
    fn changes(&mut self) {
        let Some(run) = &mut self.run else { return };
        let new = run.journal.since(run.journal_seen);
        if new.is_empty() {
            return;
        }
        run.journal_seen += new.len();
        for c in &new {
            if let Some(w) = &c.wave {
                run.water.change(w);
            }
            self.buf.clear();
            if record::write_change(&mut self.buf, c).is_ok() {
                let ns = record::time_ns(c.change.at_s).max(self.last_ns);
                Self::log(&run.events, &self.buf, ns);
            }
        }
        if let Some(h) = &self.handle {
            let scn = run.requests.scenario();
            h.publish_parameter_values(self.shared.values(&scn, &[]));
        }
    }

    /// The end: the summary (summary.json's document) on `/wec/summary`; then the
    /// server stays up until every client has disconnected, `--live-linger` has passed or
    /// an interrupt came, and stops.
    pub fn finish(mut self, summary: &serde_json::Value) {
        self.changes();
        if let Ok(msg) = record::summary_message(summary) {
            Self::log(&self.summary, &msg, self.last_ns);
        }
        let Some(handle) = self.handle.take() else {
            return;
        };
        let until = Instant::now() + Duration::from_secs_f64(self.linger_s);
        while handle.client_count() > 0
            && Instant::now() < until
            && self.interrupt.received().is_none()
        {
            std::thread::sleep(Duration::from_millis(20));
        }
        handle.stop().wait_blocking();
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            h.stop().wait_blocking();
        }
    }
}

impl Observer for LiveServer {
    /// The live view sends each sample and keeps none.
    fn keeps_samples(&self) -> bool {
        false
    }

    fn sample(&mut self, sample: &Sample) -> bool {
        let Some(started) = self.begin() else {
            return false;
        };
        let t = sample.time_s;
        let ns = self.now(t);
        self.changes();
        if let Some(run) = &mut self.run {
            self.buf.clear();
            if record::write_signals(&mut self.buf, sample).is_ok() {
                Self::log(&run.signals, &self.buf, ns);
            }
            let tf = record::rate_slot(t, TF_RATE_HZ);
            if run.tf_slot.is_none_or(|s| tf > s) {
                run.tf_slot = Some(tf);
                self.buf.clear();
                if record::write_transforms(&mut self.buf, &run.mechanism, sample).is_ok() {
                    Self::log(&run.tf, &self.buf, ns);
                }
            }
            let w = record::rate_slot(t, SCENE_RATE_HZ);
            if run.water_slot.is_none_or(|s| w > s) {
                run.water_slot = Some(w);
                self.buf.clear();
                run.water.write(&mut self.buf, t);
                Self::log(&run.water_channel, &self.buf, ns);
            }
        }
        self.tick(started, t, ns)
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
