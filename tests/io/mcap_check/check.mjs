// Reads an MCAP file with @mcap/core's indexed reader (summary, chunk
// indexes, message indexes) and its stream reader (every record in order),
// and prints what it found as JSON: profile, schemas, channels, statistics,
// message counts per topic, first and last log times, and the first bytes of
// the first message per topic.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { readFileSync } from "node:fs";
import { decompress as zstdDecompress } from "fzstd";
import lz4 from "lz4js";

const file = process.argv[2];
const bytes = readFileSync(file);
const decompressHandlers = {
  zstd: (buffer, size) => zstdDecompress(buffer, new Uint8Array(Number(size))),
  lz4: (buffer) => new Uint8Array(lz4.decompress(buffer)),
};
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
const out = {
  profile: reader.header.profile,
  library: reader.header.library,
  schemas: [...reader.schemasById.values()].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding })),
  channels: [...reader.channelsById.values()].map((c) => ({
    id: c.id, topic: c.topic, messageEncoding: c.messageEncoding, schemaId: c.schemaId, metadata: Object.fromEntries(c.metadata),
  })),
  statistics: reader.statistics && {
    messageCount: Number(reader.statistics.messageCount),
    chunkCount: reader.statistics.chunkCount,
    messageStartTime: reader.statistics.messageStartTime.toString(),
    messageEndTime: reader.statistics.messageEndTime.toString(),
  },
  chunkIndexes: reader.chunkIndexes.length,
  topics: {},
};
const byId = reader.channelsById;
for await (const m of reader.readMessages()) {
  const topic = byId.get(m.channelId).topic;
  const t = (out.topics[topic] ??= { count: 0, first: m.logTime.toString(), last: "0", head: [...m.data.slice(0, 4)] });
  t.count += 1;
  t.last = m.logTime.toString();
}
// the stream reader walks every record without the index: it must agree
const stream = new McapStreamReader({ decompressHandlers });
stream.append(bytes);
let streamed = 0;
for (let r; (r = stream.nextRecord()); ) if (r.type === "Message") streamed += 1;
out.streamedMessages = streamed;
out.streamDone = stream.done();
console.log(JSON.stringify(out));
