// A console client that stays: connects with the Foxglove client library,
// subscribes to every channel (the ROS 2 CDR twins too, counted, not
// decoded), drives in a slow circle for SECONDS, and
// prints what it received and the frame latency: from the wall time a frame
// finished rendering to its arrival here, minus the simulated downlink for
// the delayed view. Usage: node hold.mjs ws://host:port SECONDS
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const [url, seconds] = [process.argv[2], Number(process.argv[3] ?? 60)];
const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const counts = {}, latency = { delayed: [], predicted: [] };
const topics = new Map();
let downlink = 0, cmd = -1;
client.on("advertise", (channels) => {
  for (const c of channels) topics.set(client.subscribe(c.id), { topic: c.topic, json: c.encoding === "json" });
  cmd = client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" });
});
const decoder = new TextDecoder();
client.on("message", ({ subscriptionId, data }) => {
  const { topic, json } = topics.get(subscriptionId);
  counts[topic] = (counts[topic] ?? 0) + 1;
  if (!json) return;
  const m = JSON.parse(decoder.decode(data));
  const now = BigInt(Date.now()) * 1000000n;
  if (topic === "/link") downlink = m.downlink_delay_s;
  if (m.rendered_unix_ns !== undefined) {
    const ms = Number(now - BigInt(m.rendered_unix_ns)) / 1e6;
    if (topic === "/camera/delayed") {
      if (downlink > 0) latency.delayed.push(ms - 1000 * downlink);  // once the link's delay is known
    }
    else latency.predicted.push(ms);
  }
});
const timer = setInterval(() => {
  if (cmd < 0) return;
  const twist = { linear: { x: 0.5, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0.05 } };
  client.sendMessage(cmd, new TextEncoder().encode(JSON.stringify(twist)));
}, 100);
const stats = (v) => {
  const s = [...v].sort((a, b) => a - b);
  const q = (p) => s[Math.min(s.length - 1, Math.floor(p * (s.length - 1)))];
  return s.length ? { n: s.length, p50_ms: q(0.5), p95_ms: q(0.95), max_ms: s.at(-1) } : null;
};
setTimeout(() => {
  clearInterval(timer);
  console.log(JSON.stringify({ counts, delayed_view: stats(latency.delayed), predicted_view: stats(latency.predicted) }));
  client.close();
  process.exit(0);
}, seconds * 1000);
