// Connects to a Selene console server with the real Foxglove client
// library (@foxglove/ws-protocol over the `ws` WebSocket), as Foxglove or
// Lichtblick would: reads serverInfo and the advertisements, subscribes to
// a camera and to odometry, decodes their messages, advertises a Twist
// channel and publishes a drive command, and watches odometry change.
// Prints one JSON object with what it saw. Usage: node check.mjs ws://host:port
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;  // a CommonJS package

const url = process.argv[2];
const out = { serverInfo: null, channels: [], camera: null, odometry: [], statuses: [], error: null };
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const decoder = new TextDecoder();
let cameraSub = -1, odomSub = -1, cmdChannel = -1, published = 0, timer = null;

const finish = (error) => {
  if (error) out.error = String(error);
  clearInterval(timer);
  console.log(JSON.stringify(out));
  client.close();
  process.exit(0);
};
setTimeout(() => finish("timed out"), 20000);

client.on("error", (e) => finish(e.message ?? e));
client.on("serverInfo", (info) => { out.serverInfo = info; });
client.on("status", (s) => out.statuses.push(s));
client.on("advertise", (channels) => {
  for (const c of channels) out.channels.push({ id: c.id, topic: c.topic, schemaName: c.schemaName, encoding: c.encoding });
  const cam = channels.find((c) => c.schemaName === "foxglove.CompressedImage");
  const odom = channels.find((c) => c.topic === "/odom");
  if (!cam || !odom) return finish("camera or odometry not advertised");
  cameraSub = client.subscribe(cam.id);
  odomSub = client.subscribe(odom.id);
  cmdChannel = client.advertise({ topic: "/cmd_vel", encoding: "json", schemaName: "geometry_msgs/msg/Twist" });
  // drive forward at 10 Hz, as a teleop panel does
  timer = setInterval(() => {
    const twist = { linear: { x: 0.8, y: 0, z: 0 }, angular: { x: 0, y: 0, z: 0.1 } };
    client.sendMessage(cmdChannel, new TextEncoder().encode(JSON.stringify(twist)));
    ++published;
  }, 100);
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const msg = JSON.parse(decoder.decode(data));
  if (subscriptionId === cameraSub && !out.camera) {
    const bytes = Buffer.from(msg.data, "base64");
    out.camera = { format: msg.format, frame_id: msg.frame_id, bytes: bytes.length,
                   jpeg: bytes[0] === 0xff && bytes[1] === 0xd8, timestamp: Number(timestamp) };
  } else if (subscriptionId === odomSub) {
    out.odometry.push({ x: msg.pose.position.x, v: msg.twist.linear.x, published });
    if (out.camera && out.odometry.length > 30 && out.odometry.at(-1).x > out.odometry[0].x + 0.05) finish(null);
  }
});
