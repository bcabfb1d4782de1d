// What Foxglove's or Lichtblick's 3D panel needs of Selene's console: connects
// with the real Foxglove client library, subscribes to every channel with a
// Foxglove standard schema (foxglove.*), validates every message against the
// published JSON schema of that name (@foxglove/schemas, with ajv), and
// decodes the scene: the terrain mesh, the rover, the predicted path, the
// transforms that place the rover and its cameras, and the images' frames.
// Prints one JSON object. Usage: node scene_check.mjs ws://host:port
import wsProtocol from "@foxglove/ws-protocol";
import schemas from "@foxglove/schemas/jsonschema.js";
import Ajv from "ajv";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const ajv = new Ajv({ strict: false, allErrors: true });
const out = { channels: {}, invalid: [], frames: [], image_frames: [], entities: {}, terrain_triangles: 0,
              path_points: 0, error: null };
const validators = new Map();  // subscription -> [topic, validate]
const ws = new WebSocket(process.argv[2], [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const decoder = new TextDecoder();

const finish = (error) => {
  if (error) out.error = String(error);
  console.log(JSON.stringify(out));
  client.close();
  process.exit(0);
};
setTimeout(() => finish("timed out"), 25000);
const done = () =>
  ["/tf", "/pose", "/pose/predicted", "/scene", "/camera/delayed", "/camera/predicted"].every(
    (t) => (out.channels[t]?.valid ?? 0) > 0) &&
  out.terrain_triangles > 0 && out.path_points > 1 && out.frames.includes("mast") && out.frames.includes("mast_predicted");

// the validator itself rejects what breaks a schema (or the checks below prove nothing)
out.rejects_a_bad_transform = !ajv.compile(schemas.FrameTransforms)({ transforms: [{ parent_frame_id: 1 }] });

client.on("error", (e) => finish(e.message ?? e));
client.on("advertise", (channels) => {
  for (const c of channels) {
    if (!c.schemaName.startsWith("foxglove.")) continue;
    const name = c.schemaName.slice("foxglove.".length);
    const schema = schemas[name];
    if (!schema) { out.invalid.push({ topic: c.topic, error: `no published schema ${c.schemaName}` }); continue; }
    validators.set(client.subscribe(c.id), [c.topic, ajv.compile(schema)]);
    out.channels[c.topic] = { schema: c.schemaName, encoding: c.encoding, valid: 0 };
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const [topic, validate] = validators.get(subscriptionId) ?? [];
  if (!topic) return;
  const msg = JSON.parse(decoder.decode(data));
  if (!validate(msg)) {
    if (out.invalid.length < 10) out.invalid.push({ topic, errors: validate.errors.slice(0, 3) });
    return;
  }
  ++out.channels[topic].valid;
  if (topic === "/tf") {
    for (const t of msg.transforms) if (!out.frames.includes(t.child_frame_id)) out.frames.push(t.child_frame_id);
  } else if (topic.startsWith("/camera/")) {
    if (!out.image_frames.includes(msg.frame_id)) out.image_frames.push(msg.frame_id);
  } else if (topic === "/scene") {
    for (const e of msg.entities) {
      out.entities[e.id] = e.frame_id;
      if (e.id === "terrain") out.terrain_triangles = Math.max(out.terrain_triangles, e.triangles[0].points.length / 3);
      if (e.id === "predicted_path" && e.lines.length) out.path_points = Math.max(out.path_points, e.lines[0].points.length);
    }
  }
  if (done()) finish(null);
});
