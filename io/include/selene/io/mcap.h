// MCAP recording files (https://mcap.dev/spec), written and read here:
// magic, header, chunked data (zstd, lz4 or none) with a message index per
// channel after each chunk, then a summary section (schemas, channels,
// chunk indexes, statistics) with summary offsets and the footer, so that
// Foxglove and ROS 2 tools open the file and seek in it. With the "ros2"
// profile, schemas are "ros2msg" definitions and messages "cdr" bytes.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace selene::io {

enum class McapCompression { kNone, kZstd, kLz4 };

class McapWriter {
 public:
  // Throws selene::Error naming the file when it cannot be created.
  McapWriter(const std::filesystem::path& file, const std::string& profile,
             McapCompression compression = McapCompression::kZstd, size_t chunk_bytes = 1 << 20);
  ~McapWriter();  // closes if still open
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata = {});
  void Write(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns, const void* data, size_t size);
  // Flushes the last chunk and writes the summary and the footer.
  void Close();
  uint64_t message_count() const { return message_count_; }
  // Crash safety: a chunk is closed and handed to the kernel once its first
  // message is this old (wall clock), so a process killed outright leaves a
  // file readable (ReadMcap with recover) up to within about this time.
  // 0: only by size.
  void set_max_chunk_age(double seconds) { max_chunk_age_s_ = seconds; }
  // Closes the open chunk and hands the file's bytes to the kernel.
  void Flush();

 private:
  void FlushChunk();
  void Put(const std::string& bytes);

  std::filesystem::path path_;
  FILE* file_ = nullptr;
  uint64_t offset_ = 0;
  McapCompression compression_;
  size_t chunk_bytes_;
  struct Schema {
    uint16_t id;
    std::string name, encoding, data;
  };
  struct Channel {
    uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<bool> schema_in_chunk_, channel_in_chunk_;
  // the open chunk
  std::string chunk_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log time, offset)
  std::vector<std::string> chunk_indexes_;  // ChunkIndex records for the summary
  std::map<uint16_t, uint64_t> channel_counts_;
  std::map<uint16_t, uint32_t> sequence_;
  uint64_t message_count_ = 0, first_time_ = UINT64_MAX, last_time_ = 0;
  uint32_t chunk_count_ = 0;
  bool closed_ = false;
  double max_chunk_age_s_ = 1.0;
  std::chrono::steady_clock::time_point chunk_opened_;
};

struct McapChannelInfo {
  uint16_t id = 0;
  std::string topic, message_encoding, schema_name, schema_encoding, schema_data;
};

struct McapMessage {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::vector<uint8_t> data;
};

struct McapContents {
  std::string profile;
  std::map<uint16_t, McapChannelInfo> channels;
  std::vector<McapMessage> messages;  // in file order
  // the data section ended with its DataEnd record and the file with the
  // closing magic: the writer closed it (always so without recover)
  bool closed = false;
  // recover only: the file ends inside a record (a writer that never
  // closed it); what came before that offset was read
  bool truncated = false;
  uint64_t truncated_at = 0;
};

// Reads the whole data section (chunks decompressed, CRCs checked). Throws
// selene::Error naming the file, the byte offset and what is wrong, also
// for a file that was never closed (no DataEnd record or closing magic).
// With recover, such a file (as a killed writer leaves it) is read up to
// its last whole record: `closed` is false, and `truncated` says whether it
// ends inside a record; damage inside complete records is still an error.
McapContents ReadMcap(const std::filesystem::path& file, bool recover = false);

// A geometry_msgs/Twist from its CDR bytes (with the 4-byte encapsulation
// header): linear.x and angular.z. Throws selene::Error on a short or
// non-CDR buffer.
void DecodeTwistCdr(const std::vector<uint8_t>& bytes, double* linear_x, double* angular_z);

// The velocity commands of an MCAP recording: every message on a
// geometry_msgs/msg/Twist channel, in file order, decoded; one that does not
// decode keeps its place with `error` naming file, topic and message.
struct RecordedTwist {
  double log_time_s = 0, publish_time_s = 0;
  double linear_x = 0, angular_z = 0;
  uint16_t channel_id = 0;
  std::string error;  // empty: decoded
};
std::vector<RecordedTwist> ReadMcapTwists(const std::filesystem::path& recording);

}  // namespace selene::io
