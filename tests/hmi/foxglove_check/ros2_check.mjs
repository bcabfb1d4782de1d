// What a ROS 2 reader of Selene's console gets: connects with the real
// Foxglove client library, subscribes to every "cdr" channel and its JSON
// twin, and checks three things independently of Selene's code:
//  - each channel's ros2msg definition has the same types and fields as the
//    one Foxglove publishes for that schema (@foxglove/schemas, its ROS 2
//    generator), comments aside;
//  - each message decodes with Foxglove's own ROS 2 CDR reader
//    (@foxglove/rosmsg parses the definition, @foxglove/rosmsg2-serialization
//    reads the bytes), and Foxglove's CDR writer encodes the decoded message
//    to the very bytes Selene sent (no field left over or missing);
//  - the decoded message equals the JSON twin's message of the same
//    timestamp, field by field.
// Prints one JSON object. Usage: node ros2_check.mjs ws://host:port
import wsProtocol from "@foxglove/ws-protocol";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import { foxgloveMessageSchemas, generateRosMsgMergedSchema } from "@foxglove/schemas/internal.js";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const TWINS = ["/tf", "/pose", "/pose/predicted", "/scene", "/camera/delayed", "/camera/predicted"];
const out = { channels: {}, definition_mismatches: [], decode_errors: [], reencode_mismatches: [], value_mismatches: [], matched: {}, scene_entities: [],
              self_check: {}, error: null };
const subs = new Map();  // subscription -> { topic, twin, reader? }
const json = new Map();  // "twin@timestamp" -> message
const cdr = new Map();
const ws = new WebSocket(process.argv[2], [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });

const finish = (error) => {
  if (error) out.error = String(error);
  console.log(JSON.stringify(out));
  client.close();
  process.exit(0);
};
setTimeout(() => finish("timed out"), 25000);

// A .msg text as { type: [field lines] }, comments and blank lines dropped;
// the root's name is given, the others follow "MSG: " lines.
function sections(text, root) {
  const s = {};
  let name = root;
  for (const raw of text.split("\n")) {
    const line = raw.replace(/#.*$/, "").trim();
    if (!line || /^=+$/.test(line)) continue;
    if (line.startsWith("MSG: ")) { name = line.slice(5).trim(); continue; }
    (s[name] ??= []).push(line.replace(/\s+/g, " "));
  }
  return s;
}
const sameSections = (a, b) => JSON.stringify(Object.keys(a).sort().map((k) => [k, a[k]])) ===
  JSON.stringify(Object.keys(b).sort().map((k) => [k, b[k]]));
function reference(schemaName) {
  const name = schemaName.split("/").pop();
  const schema = foxgloveMessageSchemas[name];
  return schema ? generateRosMsgMergedSchema(schema, { rosVersion: 2 }) : null;
}

// The decoded ROS message in the JSON encoding's shape: times' nanosec is
// nsec, byte arrays are base64, typed arrays are arrays.
function asJson(v) {
  if (v instanceof Uint8Array) return Buffer.from(v).toString("base64");
  if (ArrayBuffer.isView(v)) return Array.from(v);
  if (Array.isArray(v)) return v.map(asJson);
  if (v && typeof v === "object") {
    const o = {};
    for (const [k, x] of Object.entries(v)) o[k === "nanosec" ? "nsec" : k] = asJson(x);
    return o;
  }
  return v;
}
// Every field of the JSON message equals the decoded one's (the JSON image's
// extra rendered_unix_ns aside); returns the first difference's path.
function difference(j, r, path = "") {
  if (j && typeof j === "object") {
    if (!r || typeof r !== "object") return path || "/";
    if (Array.isArray(j) !== Array.isArray(r)) return path || "/";
    if (Array.isArray(j) && j.length !== r.length) return `${path} (length ${j.length} vs ${r.length})`;
    for (const k of Object.keys(j)) {
      if (k === "rendered_unix_ns") continue;
      const d = difference(j[k], r[k], `${path}/${k}`);
      if (d) return d;
    }
    return null;
  }
  return j === r ? null : `${path} (${j} vs ${r})`;
}

// the checks above can fail: a swapped pair of fields is a different
// definition, and a cut message does not decode
{
  const ref = reference("foxglove_msgs/msg/PoseInFrame");
  const swapped = ref.replace("string frame_id", "#").replace("builtin_interfaces/Time timestamp",
                                                               "string frame_id\nbuiltin_interfaces/Time timestamp");
  out.self_check.detects_swapped_fields = !sameSections(sections(ref, "root"), sections(swapped, "root"));
}

function compare(key) {
  if (!json.has(key) || !cdr.has(key)) return;
  const twin = key.slice(0, key.lastIndexOf("@"));
  const d = difference(json.get(key), cdr.get(key));
  if (d && out.value_mismatches.length < 10) out.value_mismatches.push({ topic: twin, at: d });
  if (!d) out.matched[twin] = (out.matched[twin] ?? 0) + 1;
  if (!d && twin === "/scene")
    for (const e of json.get(key).entities) if (!out.scene_entities.includes(e.id)) out.scene_entities.push(e.id);
  json.delete(key);
  cdr.delete(key);
}
const done = () => TWINS.every((t) => (out.matched[t] ?? 0) > 0) && out.self_check.detects_a_cut_message !== undefined &&
  ["terrain", "base", "rover", "predicted_path"].every((e) => out.scene_entities.includes(e));

client.on("error", (e) => finish(e.message ?? e));
client.on("advertise", (channels) => {
  const byTopic = new Map(channels.map((c) => [c.topic, c]));
  for (const twin of TWINS) {
    const j = byTopic.get(twin), c = byTopic.get(`/ros2${twin}`);
    if (!j || !c) { out.definition_mismatches.push({ topic: twin, error: "no JSON channel or no /ros2 twin" }); continue; }
    out.channels[c.topic] = { schema: c.schemaName, encoding: c.encoding, schema_encoding: c.schemaEncoding, messages: 0 };
    const ref = reference(c.schemaName);
    if (c.encoding !== "cdr" || c.schemaEncoding !== "ros2msg" || !ref ||
        !sameSections(sections(c.schema, c.schemaName), sections(ref, c.schemaName))) {
      out.definition_mismatches.push({ topic: c.topic, schema: c.schemaName, served: sections(c.schema, "root"),
                                       published: ref && sections(ref, "root") });
      continue;
    }
    const definitions = parse(c.schema, { ros2: true });
    subs.set(client.subscribe(j.id), { topic: j.topic, twin });
    subs.set(client.subscribe(c.id), { topic: c.topic, twin, reader: new MessageReader(definitions),
                                       writer: new MessageWriter(definitions) });
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const s = subs.get(subscriptionId);
  if (!s) return;
  const key = `${s.twin}@${timestamp}`;
  if (!s.reader) {
    json.set(key, JSON.parse(new TextDecoder().decode(data)));
  } else {
    ++out.channels[s.topic].messages;
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    let msg;
    try {
      msg = s.reader.readMessage(bytes);
    } catch (e) {
      if (out.decode_errors.length < 10) out.decode_errors.push({ topic: s.topic, error: String(e) });
      return;
    }
    const again = s.writer.writeMessage(msg);
    if (Buffer.compare(Buffer.from(again), Buffer.from(bytes)) !== 0 && out.reencode_mismatches.length < 10)
      out.reencode_mismatches.push({ topic: s.topic, sent: bytes.length, reencoded: again.length });
    if (out.self_check.detects_a_cut_message === undefined && bytes.length > 16) {
      try { s.reader.readMessage(bytes.subarray(0, bytes.length - 9)); out.self_check.detects_a_cut_message = false; }
      catch { out.self_check.detects_a_cut_message = true; }
    }
    cdr.set(key, asJson(msg));
  }
  compare(key);
  if (done()) finish(null);
});
