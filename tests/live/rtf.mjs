// The live real-time factor: one client subscribed to every channel of a
// `wec run --live --rate 1000` (so the pacing never waits), until /wec/summary; prints
// the simulated time, the wall time from the first message to the summary, and their
// ratio. A measurement, not a test:
//
//   wec run SCN.toml --live --rate 1000 --live-port 8765 --out /tmp/rtf &
//   node tests/live/rtf.mjs ws://127.0.0.1:8765

import protocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = protocol;
const ws = new WebSocket(process.argv[2], ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const topics = new Map();
const counts = {};
let first;
client.on("advertise", (channels) => {
  for (const c of channels) topics.set(client.subscribe(c.id), c.topic);
});
client.on("message", (m) => {
  const topic = topics.get(m.subscriptionId);
  counts[topic] = (counts[topic] ?? 0) + 1;
  first ??= performance.now();
  if (topic === "/wec/summary") {
    const wall_s = (performance.now() - first) / 1e3;
    const s = JSON.parse(new TextDecoder().decode(m.data));
    console.log(JSON.stringify({ model: s.model, sim_time_s: s.sim_time_s, wall_s, real_time_factor: s.sim_time_s / wall_s, counts }));
    client.close();
    process.exit(0);
  }
});
