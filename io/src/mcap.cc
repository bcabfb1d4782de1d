#include "selene/io/mcap.h"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cstring>
#include <fstream>

#include "selene/runtime/check.h"

namespace selene::io {
namespace {

// Opcodes of the MCAP records (spec, "Records").
enum : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kStatistics = 0x0B, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};
constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
// The largest chunk the reader inflates: MCAP writers use chunks of a few
// MiB (Selene's are 1 MiB); a size field past this is
// corrupt, and is refused before anything is allocated for it.
constexpr uint64_t kMaxChunkRecordsBytes = uint64_t{1} << 30;

// Little-endian builders.
void U8(std::string* s, uint8_t v) { s->push_back(static_cast<char>(v)); }
void U16(std::string* s, uint16_t v) {
  for (int k = 0; k < 2; ++k) s->push_back(static_cast<char>(v >> (8 * k)));
}
void U32(std::string* s, uint32_t v) {
  for (int k = 0; k < 4; ++k) s->push_back(static_cast<char>(v >> (8 * k)));
}
void U64(std::string* s, uint64_t v) {
  for (int k = 0; k < 8; ++k) s->push_back(static_cast<char>(v >> (8 * k)));
}
void Str(std::string* s, const std::string& v) {
  U32(s, static_cast<uint32_t>(v.size()));
  s->append(v);
}
std::string Record(uint8_t op, const std::string& content) {
  std::string r;
  U8(&r, op);
  U64(&r, content.size());
  r.append(content);
  return r;
}

std::string SchemaRecord(uint16_t id, const std::string& name, const std::string& enc, const std::string& data) {
  std::string c;
  U16(&c, id);
  Str(&c, name);
  Str(&c, enc);
  Str(&c, data);  // bytes: uint32 length + data
  return Record(kSchema, c);
}

std::string ChannelRecord(uint16_t id, uint16_t schema, const std::string& topic, const std::string& enc,
                          const std::map<std::string, std::string>& meta) {
  std::string c, m;
  U16(&c, id);
  U16(&c, schema);
  Str(&c, topic);
  Str(&c, enc);
  for (const auto& [k, v] : meta) {
    Str(&m, k);
    Str(&m, v);
  }
  Str(&c, m);  // map: uint32 byte length + entries
  return Record(kChannel, c);
}

const char* CompressionName(McapCompression c) {
  switch (c) {
    case McapCompression::kZstd: return "zstd";
    case McapCompression::kLz4: return "lz4";
    case McapCompression::kNone: return "";
  }
  return "";
}

uint32_t Crc32(const void* data, size_t n) {
  return static_cast<uint32_t>(crc32(0L, static_cast<const Bytef*>(data), static_cast<uInt>(n)));
}

}  // namespace

McapWriter::McapWriter(const std::filesystem::path& file, const std::string& profile, McapCompression compression,
                       size_t chunk_bytes)
    : path_(file), compression_(compression), chunk_bytes_(chunk_bytes) {
  SELENE_THROW_UNLESS(chunk_bytes >= 1024, "MCAP chunk size {} bytes is too small", chunk_bytes);
  file_ = std::fopen(file.string().c_str(), "wb");
  SELENE_THROW_UNLESS(file_ != nullptr, "{}: cannot create the recording: {}", file.string(), std::strerror(errno));
  Put(std::string(kMagic, 8));
  std::string h;
  Str(&h, profile);
  Str(&h, "selene");
  Put(Record(kHeader, h));
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (...) {
    // a destructor must not throw; Close() reports to callers that call it
  }
}

void McapWriter::Put(const std::string& bytes) {
  SELENE_THROW_UNLESS(std::fwrite(bytes.data(), 1, bytes.size(), file_) == bytes.size(), "{}: write failed: {}",
                      path_.string(), std::strerror(errno));
  offset_ += bytes.size();
}

uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  SELENE_THROW_UNLESS(!closed_ && schemas_.size() < 65534, "MCAP: cannot add schema '{}'", name);
  const auto id = static_cast<uint16_t>(schemas_.size() + 1);  // 0 means "no schema"
  schemas_.push_back({id, name, encoding, data});
  schema_in_chunk_.push_back(false);
  return id;
}

uint16_t McapWriter::AddChannel(uint16_t schema_id, const std::string& topic, const std::string& encoding,
                                const std::map<std::string, std::string>& metadata) {
  SELENE_THROW_UNLESS(!closed_ && schema_id <= schemas_.size() && channels_.size() < 65535,
                      "MCAP: cannot add channel '{}' (schema {})", topic, schema_id);
  const auto id = static_cast<uint16_t>(channels_.size());
  channels_.push_back({id, schema_id, topic, encoding, metadata});
  channel_in_chunk_.push_back(false);
  return id;
}

void McapWriter::Write(uint16_t channel, uint64_t log_time, uint64_t publish_time, const void* data, size_t size) {
  SELENE_THROW_UNLESS(!closed_ && channel < channels_.size(), "MCAP: no channel {}", channel);
  const Channel& ch = channels_[channel];
  // each chunk carries the schemas and channels its messages need, so that
  // it can be read on its own
  if (ch.schema_id != 0 && !schema_in_chunk_[ch.schema_id - 1]) {
    const Schema& s = schemas_[ch.schema_id - 1];
    chunk_ += SchemaRecord(s.id, s.name, s.encoding, s.data);
    schema_in_chunk_[ch.schema_id - 1] = true;
  }
  if (!channel_in_chunk_[channel]) {
    chunk_ += ChannelRecord(ch.id, ch.schema_id, ch.topic, ch.encoding, ch.metadata);
    channel_in_chunk_[channel] = true;
  }
  const bool first_in_chunk = chunk_index_.empty();
  if (first_in_chunk) chunk_opened_ = std::chrono::steady_clock::now();
  chunk_index_[channel].push_back({log_time, chunk_.size()});
  std::string m;
  U16(&m, channel);
  U32(&m, sequence_[channel]++);
  U64(&m, log_time);
  U64(&m, publish_time);
  m.append(static_cast<const char*>(data), size);
  chunk_ += Record(kMessage, m);
  chunk_start_ = first_in_chunk ? log_time : std::min(chunk_start_, log_time);
  chunk_end_ = first_in_chunk ? log_time : std::max(chunk_end_, log_time);
  first_time_ = std::min(first_time_, log_time);
  last_time_ = std::max(last_time_, log_time);
  ++channel_counts_[channel];
  ++message_count_;
  if (chunk_.size() >= chunk_bytes_) {
    FlushChunk();
  } else if (max_chunk_age_s_ > 0 &&
             std::chrono::steady_clock::now() - chunk_opened_ >= std::chrono::duration<double>(max_chunk_age_s_)) {
    Flush();
  }
}

void McapWriter::Flush() {
  SELENE_THROW_UNLESS(!closed_, "MCAP: {} is closed", path_.string());
  FlushChunk();
  SELENE_THROW_UNLESS(std::fflush(file_) == 0, "{}: write failed: {}", path_.string(), std::strerror(errno));
}

void McapWriter::FlushChunk() {
  if (chunk_.empty()) return;
  std::string compressed;
  if (compression_ == McapCompression::kZstd) {
    compressed.resize(ZSTD_compressBound(chunk_.size()));
    const size_t n = ZSTD_compress(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), 3);
    SELENE_THROW_UNLESS(!ZSTD_isError(n), "MCAP: zstd: {}", ZSTD_getErrorName(n));
    compressed.resize(n);
  } else if (compression_ == McapCompression::kLz4) {
    compressed.resize(LZ4F_compressFrameBound(chunk_.size(), nullptr));
    const size_t n = LZ4F_compressFrame(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), nullptr);
    SELENE_THROW_UNLESS(!LZ4F_isError(n), "MCAP: lz4: {}", LZ4F_getErrorName(n));
    compressed.resize(n);
  } else {
    compressed = chunk_;
  }
  std::string c;
  U64(&c, chunk_start_);
  U64(&c, chunk_end_);
  U64(&c, chunk_.size());
  U32(&c, Crc32(chunk_.data(), chunk_.size()));
  Str(&c, CompressionName(compression_));
  U64(&c, compressed.size());
  c.append(compressed);
  const uint64_t chunk_offset = offset_;
  const std::string chunk_record = Record(kChunk, c);
  Put(chunk_record);
  // a message index per channel, right after the chunk
  const uint64_t index_start = offset_;
  std::map<uint16_t, uint64_t> index_offsets;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string m, e;
    U16(&m, channel);
    for (const auto& [t, off] : entries) {
      U64(&e, t);
      U64(&e, off);
    }
    Str(&m, e);  // array: uint32 byte length + entries
    index_offsets[channel] = offset_;
    Put(Record(kMessageIndex, m));
  }
  std::string ci, offsets;
  U64(&ci, chunk_start_);
  U64(&ci, chunk_end_);
  U64(&ci, chunk_offset);
  U64(&ci, chunk_record.size());
  for (const auto& [channel, off] : index_offsets) {
    U16(&offsets, channel);
    U64(&offsets, off);
  }
  Str(&ci, offsets);
  U64(&ci, offset_ - index_start);
  Str(&ci, CompressionName(compression_));
  U64(&ci, compressed.size());
  U64(&ci, chunk_.size());
  chunk_indexes_.push_back(Record(kChunkIndex, ci));
  ++chunk_count_;
  chunk_.clear();
  chunk_index_.clear();
  chunk_start_ = chunk_end_ = 0;
  std::fill(schema_in_chunk_.begin(), schema_in_chunk_.end(), false);
  std::fill(channel_in_chunk_.begin(), channel_in_chunk_.end(), false);
}

void McapWriter::Close() {
  if (closed_) return;
  closed_ = true;
  FlushChunk();
  std::string de;
  U32(&de, 0);  // data section CRC: not computed (zero: "do not validate")
  Put(Record(kDataEnd, de));
  // summary: schemas, channels, chunk indexes, statistics; then the offsets
  const uint64_t summary_start = offset_;
  struct Group {
    uint8_t op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  const auto group = [&](uint8_t op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const uint64_t start = offset_;
    for (const auto& r : records) Put(r);
    groups.push_back({op, start, offset_ - start});
  };
  std::vector<std::string> s, c;
  for (const auto& x : schemas_) s.push_back(SchemaRecord(x.id, x.name, x.encoding, x.data));
  for (const auto& x : channels_) c.push_back(ChannelRecord(x.id, x.schema_id, x.topic, x.encoding, x.metadata));
  group(kSchema, s);
  group(kChannel, c);
  group(kChunkIndex, chunk_indexes_);
  std::string st, counts;
  U64(&st, message_count_);
  U16(&st, static_cast<uint16_t>(schemas_.size()));
  U32(&st, static_cast<uint32_t>(channels_.size()));
  U32(&st, 0);  // attachments
  U32(&st, 0);  // metadata
  U32(&st, chunk_count_);
  U64(&st, message_count_ ? first_time_ : 0);
  U64(&st, message_count_ ? last_time_ : 0);
  for (const auto& [channel, n] : channel_counts_) {
    U16(&counts, channel);
    U64(&counts, n);
  }
  Str(&st, counts);
  group(kStatistics, {Record(kStatistics, st)});
  const uint64_t offsets_start = offset_;
  for (const Group& g : groups) {
    std::string o;
    U8(&o, g.op);
    U64(&o, g.start);
    U64(&o, g.length);
    Put(Record(kSummaryOffset, o));
  }
  std::string f;
  U64(&f, summary_start);
  U64(&f, offsets_start);
  U32(&f, 0);  // summary CRC: not computed
  Put(Record(kFooter, f));
  Put(std::string(kMagic, 8));
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  SELENE_THROW_UNLESS(ok, "{}: closing the recording failed: {}", path_.string(), std::strerror(errno));
}

// ---- reading ----------------------------------------------------------------

namespace {

struct Cursor {
  const std::string* file;
  const uint8_t* p;
  const uint8_t* end;
  uint64_t base;  // file offset of p at the start (for messages)
  const uint8_t* start;
  uint64_t Offset() const { return base + static_cast<uint64_t>(p - start); }
  void Need(size_t n, const char* what) const {
    SELENE_THROW_UNLESS(static_cast<size_t>(end - p) >= n, "{}: offset {}: {} runs past its record", *file,
                        Offset(), what);
  }
  uint64_t Int(int bytes, const char* what) {
    Need(static_cast<size_t>(bytes), what);
    uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v |= static_cast<uint64_t>(p[k]) << (8 * k);
    p += bytes;
    return v;
  }
  std::string Bytes(const char* what) {
    const uint64_t n = Int(4, what);
    Need(n, what);
    std::string s(reinterpret_cast<const char*>(p), n);
    p += n;
    return s;
  }
};

// Returns the offset just past the DataEnd record, or 0 where the records
// ended without one.
uint64_t ReadRecords(Cursor c, McapContents* out, std::map<uint16_t, std::pair<std::string, std::string>>* schemas,
                     std::map<uint16_t, std::string>* schema_names, bool recover = false) {
  while (c.p < c.end) {
    const uint64_t at = c.Offset();
    if (recover) {
      // a record the file ends inside: the writer was stopped before it finished
      const size_t left = static_cast<size_t>(c.end - c.p);
      uint64_t len = 0;
      for (int k = 0; k < 8 && left >= 9; ++k) len |= static_cast<uint64_t>(c.p[1 + k]) << (8 * k);
      if (left < 9 || len > left - 9) {
        out->truncated = true;
        out->truncated_at = at;
        return 0;
      }
    }
    const uint8_t op = static_cast<uint8_t>(c.Int(1, "record opcode"));
    const uint64_t len = c.Int(8, "record length");
    c.Need(len, "record");
    Cursor r{c.file, c.p, c.p + len, at + 9, c.p};
    c.p += len;
    switch (op) {
      case kHeader:
        out->profile = r.Bytes("header profile");
        break;
      case kSchema: {
        const auto id = static_cast<uint16_t>(r.Int(2, "schema id"));
        const std::string name = r.Bytes("schema name"), enc = r.Bytes("schema encoding");
        (*schemas)[id] = {enc, r.Bytes("schema data")};
        (*schema_names)[id] = name;
        break;
      }
      case kChannel: {
        McapChannelInfo ch;
        ch.id = static_cast<uint16_t>(r.Int(2, "channel id"));
        const auto schema = static_cast<uint16_t>(r.Int(2, "channel schema id"));
        ch.topic = r.Bytes("channel topic");
        ch.message_encoding = r.Bytes("channel message encoding");
        if (schema != 0) {
          SELENE_THROW_UNLESS(schemas->count(schema), "{}: offset {}: channel '{}' names schema {}, not defined before",
                              *c.file, at, ch.topic, schema);
          ch.schema_name = (*schema_names)[schema];
          ch.schema_encoding = (*schemas)[schema].first;
          ch.schema_data = (*schemas)[schema].second;
        }
        out->channels[ch.id] = ch;
        break;
      }
      case kMessage: {
        McapMessage m;
        m.channel_id = static_cast<uint16_t>(r.Int(2, "message channel"));
        m.sequence = static_cast<uint32_t>(r.Int(4, "message sequence"));
        m.log_time_ns = r.Int(8, "message log time");
        m.publish_time_ns = r.Int(8, "message publish time");
        SELENE_THROW_UNLESS(out->channels.count(m.channel_id), "{}: offset {}: message on undefined channel {}",
                            *c.file, at, m.channel_id);
        m.data.assign(r.p, r.end);
        out->messages.push_back(std::move(m));
        break;
      }
      case kChunk: {
        r.Int(8, "chunk start");
        r.Int(8, "chunk end");
        const uint64_t size = r.Int(8, "chunk uncompressed size");
        const auto crc = static_cast<uint32_t>(r.Int(4, "chunk crc"));
        const std::string comp = r.Bytes("chunk compression");
        const uint64_t n = r.Int(8, "chunk records length");
        r.Need(n, "chunk records");
        // the size comes from the file: bounded before it is allocated (a
        // corrupt field once asked for 2^58 bytes)
        SELENE_THROW_UNLESS(size <= kMaxChunkRecordsBytes,
                            "{}: offset {}: chunk says it holds {} bytes uncompressed, more than this reader's limit "
                            "of {} MiB (a corrupt size field?)", *c.file, at, size, kMaxChunkRecordsBytes >> 20);
        SELENE_THROW_UNLESS(!comp.empty() || n == size, "{}: offset {}: uncompressed chunk of {} bytes says {}",
                            *c.file, at, n, size);
        std::string records(size, '\0');
        if (comp == "zstd") {
          const size_t got = ZSTD_decompress(records.data(), size, r.p, n);
          SELENE_THROW_UNLESS(!ZSTD_isError(got) && got == size, "{}: offset {}: zstd chunk does not decompress to "
                              "{} bytes", *c.file, at, size);
        } else if (comp == "lz4") {
          LZ4F_dctx* dctx = nullptr;
          LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION);
          size_t dst = size, srcn = n;
          const size_t rc = LZ4F_decompress(dctx, records.data(), &dst, r.p, &srcn, nullptr);
          LZ4F_freeDecompressionContext(dctx);
          SELENE_THROW_UNLESS(!LZ4F_isError(rc) && dst == size, "{}: offset {}: lz4 chunk does not decompress to "
                              "{} bytes", *c.file, at, size);
        } else {
          SELENE_THROW_UNLESS(comp.empty(), "{}: offset {}: unknown chunk compression '{}'", *c.file, at, comp);
          SELENE_THROW_UNLESS(n == size, "{}: offset {}: uncompressed chunk of {} bytes says {}", *c.file, at, n, size);
          std::memcpy(records.data(), r.p, n);
        }
        SELENE_THROW_UNLESS(crc == 0 || Crc32(records.data(), records.size()) == crc,
                            "{}: offset {}: chunk CRC mismatch", *c.file, at);
        const auto* b = reinterpret_cast<const uint8_t*>(records.data());
        ReadRecords(Cursor{c.file, b, b + records.size(), 0, b}, out, schemas, schema_names);
        break;
      }
      case kDataEnd:
        return c.Offset();  // the summary repeats what the data section said
      default:
        break;  // records this reader does not need (indexes, attachments, metadata)
    }
  }
  return 0;
}

}  // namespace

McapContents ReadMcap(const std::filesystem::path& file, bool recover) {
  std::ifstream in(file, std::ios::binary);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: recording not found", file.string());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string name = file.string();
  SELENE_THROW_UNLESS(bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0,
                      "{}: not an MCAP file (no magic at the start)", name);
  McapContents out;
  std::map<uint16_t, std::pair<std::string, std::string>> schemas;
  std::map<uint16_t, std::string> schema_names;
  const auto* b = reinterpret_cast<const uint8_t*>(bytes.data());
  const uint64_t data_end = ReadRecords(Cursor{&name, b + 8, b + bytes.size(), 8, b + 8}, &out, &schemas, &schema_names,
                                       recover);
  out.closed = data_end > 0 && bytes.size() >= data_end + 8 &&
               std::memcmp(bytes.data() + bytes.size() - 8, kMagic, 8) == 0;
  SELENE_THROW_UNLESS(out.closed || recover, "{}: {} at byte {}: its writer never closed it (read it with recovery)",
                      name, data_end > 0 ? "no closing magic" : "the data section ends without its DataEnd record",
                      bytes.size());
  return out;
}

}  // namespace selene::io
