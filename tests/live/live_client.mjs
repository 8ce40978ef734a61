// The live server as Foxglove's app meets it, with Foxglove's own protocol library
// (@foxglove/ws-protocol's FoxgloveClient, which sends one `subscribe` per channel as
// the app's panels do). Run by tests/cli_live.rs against a `wec run --live`:
//
//   node live_client.mjs ws://127.0.0.1:PORT LOAD_COEFFICIENT WAVE_HEIGHT
//
// Client A subscribes to /wec/signals, later to every other channel, unsubscribes /tf,
// sets pto.load_coefficient, then wave.height_m, and watches the wave elevation in
// /wec/signals and the water surface on /scene/water before and after; client B connects later, subscribes to /wec/signals and
// /scene and sets a value the server must refuse; client C subscribes and vanishes
// (its socket destroyed, no close handshake). Every step is triggered by the simulated
// time the messages carry, never by the wall clock. The checks that need the whole
// stream are made here; what the run wrote is checked by the Rust test, which reads
// the report printed on stdout (one JSON line).

import protocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = protocol;

const [url, loadArg, heightArg] = process.argv.slice(2);
const newLoad = Number(loadArg);
const newHeight = Number(heightArg);
// The wave's new height is asked for at this simulated time (after the load's effect).
const WAVE_SET_S = 3.0;
const decoder = new TextDecoder();
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};
const seconds = (ns) => Number(ns) / 1e9;
const json = (view) =>
  JSON.parse(decoder.decode(new Uint8Array(view.buffer, view.byteOffset, view.byteLength)));

function connect() {
  // As Foxglove's app: the SDK's name of the protocol, and the library's older one.
  const ws = new WebSocket(url, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const state = { ws, client, channels: new Map(), info: undefined, subs: new Map(), statuses: [] };
  client.on("serverInfo", (info) => (state.info = info));
  client.on("advertise", (channels) => {
    for (const c of channels) state.channels.set(c.topic, c);
  });
  client.on("status", (s) => state.statuses.push(s));
  client.on("error", (e) => failures.push(`client error: ${e}`));
  return state;
}

function subscribe(state, topic) {
  const channel = state.channels.get(topic);
  check(channel !== undefined, `${topic} is advertised`);
  if (channel === undefined) return undefined;
  const id = state.client.subscribe(channel.id);
  state.subs.set(id, topic);
  return id;
}

const report = {
  counts: {},
  tf_after_unsubscribe: 0,
  scene_entities: [],
  b_scene_entities: 0,
  b_signals: 0,
  refusal: null,
  set_sent_at_s: null,
  latency_ms: null,
  effect_at_s: null,
  events: [],
  wave_set_at_s: null,
  // max |η| at the buoy in /wec/signals, and max |z| of the /scene/water surface: from
  // the end of the start-up ramp (1 s) until the wave's change, and from 2.5 s after the
  // change (its fade over) to the end.
  elevation_before_m: 0,
  elevation_after_m: 0,
  water_before_m: 0,
  water_after_m: 0,
  summary: null,
  capabilities: [],
  parameters: [],
  c_messages: 0,
};
const count = (topic) => (report.counts[topic] = (report.counts[topic] ?? 0) + 1);

const a = connect();
let stage = 0;
let tfSubscription;
let fenceTime; // the first `time` after the server answered the fence request
let fenceAnswered = false;
let setWall;
let tfSeen = 0;
let tfFrames = new Set();
let b;
let c;

a.client.on("advertise", () => {
  if (stage === 0 && a.channels.has("/wec/signals")) {
    stage = 1;
    report.capabilities = a.info?.capabilities ?? [];
    subscribe(a, "/wec/signals");
    a.client.getParameters([], "initial");
  }
});

a.client.on("parameterValues", (event) => {
  if (event.id === "initial") report.parameters = event.parameters.map((p) => p.name);
  if (event.id === "fence") fenceAnswered = true;
});

a.client.on("time", (event) => {
  if (fenceAnswered && fenceTime === undefined) fenceTime = event.timestamp;
});

a.client.on("message", (event) => {
  const topic = a.subs.get(event.subscriptionId);
  check(topic !== undefined, `a message on a subscription A has (${event.subscriptionId})`);
  if (topic === undefined) return;
  count(topic);
  const t = seconds(event.timestamp);
  if (topic === "/wec/signals") {
    const s = json(event.data);
    check(Math.abs(s.time_s - t) < 1e-9, "a signals message's log time is its sample's time");
    if (stage === 1 && t >= 0.2) {
      // Later panels: one subscribe message per channel.
      stage = 2;
      tfSubscription = subscribe(a, "/tf");
      for (const topic of ["/scene", "/scene/water", "/wec/events", "/wec/summary"]) {
        subscribe(a, topic);
      }
    }
    if (stage >= 2 && b === undefined && t >= 0.5) startB();
    if (stage >= 2 && c === undefined && t >= 0.8) startC();
    if (stage === 3 && t >= 1.5) {
      stage = 4;
      report.set_sent_at_s = t;
      setWall = performance.now();
      a.client.setParameters([{ name: "pto.load_coefficient", value: newLoad }], "set");
    }
    if (stage === 4 && s.load_coefficient_n_m_s_rad === newLoad && report.latency_ms === null) {
      report.latency_ms = performance.now() - setWall;
      report.effect_at_s = s.time_s;
    }
    if (stage === 4 && report.latency_ms !== null && t >= WAVE_SET_S) {
      stage = 5;
      report.wave_set_at_s = t;
      a.client.setParameters([{ name: "wave.height_m", value: newHeight }], "wave");
    }
    const eta = Math.abs(s.wave_elevation_m);
    if (stage < 5 && t >= 1.0) report.elevation_before_m = Math.max(report.elevation_before_m, eta);
    if (stage === 5 && t >= report.wave_set_at_s + 2.5) {
      report.elevation_after_m = Math.max(report.elevation_after_m, eta);
    }
    if (report.latency_ms === null && stage < 4) {
      check(s.load_coefficient_n_m_s_rad !== newLoad, "the load coefficient before it was set");
    }
  } else if (topic === "/tf") {
    tfSeen += 1;
    for (const tr of json(event.data).transforms) tfFrames.add(tr.child_frame_id);
    if (fenceTime !== undefined && event.timestamp > fenceTime) report.tf_after_unsubscribe += 1;
    if (stage === 2 && tfSeen >= 20) {
      stage = 3;
      a.client.unsubscribe(tfSubscription);
      a.subs.set(tfSubscription, "/tf"); // late messages are still counted as /tf
      a.client.getParameters([], "fence");
    }
  } else if (topic === "/scene") {
    report.scene_entities = json(event.data).entities.map((e) => [e.id, e.frame_id]);
  } else if (topic === "/scene/water") {
    const points = json(event.data).entities[0].triangles[0].points;
    const z = Math.max(...points.map((p) => Math.abs(p.z)));
    if (stage < 5 && t >= 1.0) report.water_before_m = Math.max(report.water_before_m, z);
    if (stage === 5 && t >= report.wave_set_at_s + 2.5) {
      report.water_after_m = Math.max(report.water_after_m, z);
    }
  } else if (topic === "/wec/events") {
    report.events.push(json(event.data));
  } else if (topic === "/wec/summary") {
    report.summary = json(event.data);
    finish();
  }
});

function startB() {
  b = connect();
  let asked = false;
  b.client.on("advertise", () => {
    if (b.subs.size > 0) return;
    subscribe(b, "/wec/signals");
    subscribe(b, "/scene");
  });
  b.client.on("message", (event) => {
    const topic = b.subs.get(event.subscriptionId);
    if (topic === "/scene") report.b_scene_entities = json(event.data).entities.length;
    if (topic === "/wec/signals") {
      report.b_signals += 1;
      if (!asked && seconds(event.timestamp) >= 1.6) {
        asked = true;
        b.client.setParameters([{ name: "pto.load_coefficient", value: -1 }], "bad");
      }
    }
  });
  b.client.on("status", (s) => {
    if (s.level === 2) report.refusal = s.message;
  });
}

function startC() {
  c = connect();
  c.client.on("advertise", () => {
    if (c.subs.size === 0) subscribe(c, "/wec/signals");
  });
  c.client.on("message", () => {
    report.c_messages += 1;
    // Gone without a word: the TCP connection dropped mid-stream.
    if (report.c_messages === 5) c.ws._socket?.destroy();
  });
}

function finish() {
  report.tf_frames = [...tfFrames];
  report.fence_time_s = fenceTime === undefined ? null : seconds(fenceTime);
  report.failures = failures;
  for (const s of [a, b, c]) s?.client.close();
  process.stdout.write(JSON.stringify(report) + "\n");
  process.exit(0);
}

a.client.on("close", () => {
  if (report.summary === null) {
    failures.push("the connection closed before /wec/summary");
    report.failures = failures;
    process.stdout.write(JSON.stringify(report) + "\n");
    process.exit(0);
  }
});
