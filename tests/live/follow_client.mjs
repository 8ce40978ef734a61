// `wec follow --live` as Foxglove's app meets it, with Foxglove's own protocol library
// (@foxglove/ws-protocol's FoxgloveClient). Run by tests/cli_follow.rs:
//
//   node follow_client.mjs ws://127.0.0.1:PORT
//
// Subscribes to every channel advertised, counts the messages per topic, keeps the first
// estimate, the first alarm and the summary, and prints one JSON line when the summary
// arrives (or after 300 s of wall clock without it).

import protocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = protocol;
const [url] = process.argv.slice(2);
const decoder = new TextDecoder();
const json = (view) =>
  JSON.parse(decoder.decode(new Uint8Array(view.buffer, view.byteOffset, view.byteLength)));

const ws = new WebSocket(url, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const subs = new Map();
const report = {
  topics: [],
  counts: {},
  first_estimate: null,
  first_alarm: null,
  alarm_log_time_s: null,
  summary: null,
  failures: [],
};
client.on("error", (e) => report.failures.push(`client error: ${e}`));
client.on("advertise", (channels) => {
  for (const c of channels) {
    if ([...subs.values()].includes(c.topic)) continue;
    report.topics.push(c.topic);
    subs.set(client.subscribe(c.id), c.topic);
  }
});
client.on("message", (event) => {
  const topic = subs.get(event.subscriptionId);
  if (topic === undefined) return;
  report.counts[topic] = (report.counts[topic] ?? 0) + 1;
  const v = json(event.data);
  if (topic === "/wec/estimate" && report.first_estimate === null) report.first_estimate = v;
  if (topic === "/wec/alarms" && report.first_alarm === null) {
    report.first_alarm = v;
    report.alarm_log_time_s = Number(event.timestamp) / 1e9;
  }
  if (topic === "/wec/summary") {
    report.summary = { complete: v.complete, alarms: v.alarms?.length ?? 0, end_time_s: v.end_time_s };
    done();
  }
});
const timer = setTimeout(() => {
  report.failures.push("no /wec/summary within 300 s");
  done();
}, 300_000);
function done() {
  clearTimeout(timer);
  process.stdout.write(JSON.stringify(report) + "\n");
  client.close();
  process.exit(0);
}
