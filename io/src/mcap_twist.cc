// The velocity commands of a recording: geometry_msgs/msg/Twist messages
// (CDR, as DdsRecorder stores what arrived on the wire) read back from MCAP.
#include <fmt/format.h>

#include "selene/io/mcap.h"
#include "selene/runtime/cdr.h"
#include "selene/runtime/check.h"
#include "selene/runtime/log.h"

namespace selene::io {

std::vector<RecordedTwist> ReadMcapTwists(const std::filesystem::path& recording) {
  const McapContents rec = ReadMcap(recording, /*recover=*/true);
  if (rec.truncated) {
    log::Warn("{}: the recording ends inside a record at offset {} (its writer never closed it): the {} messages "
              "before it are used", recording.string(), rec.truncated_at, rec.messages.size());
  } else if (!rec.closed) {
    log::Warn("{}: the recording was never closed (its writer stopped after a whole record): its {} messages are "
              "used", recording.string(), rec.messages.size());
  }
  std::vector<RecordedTwist> out;
  for (const McapMessage& m : rec.messages) {
    const McapChannelInfo& ch = rec.channels.at(m.channel_id);
    if (ch.schema_name != "geometry_msgs/msg/Twist") continue;
    RecordedTwist t;
    t.log_time_s = 1e-9 * static_cast<double>(m.log_time_ns);
    t.publish_time_s = 1e-9 * static_cast<double>(m.publish_time_ns);
    t.channel_id = m.channel_id;
    try {
      DecodeTwistCdr(m.data, &t.linear_x, &t.angular_z);
    } catch (const Error& e) {
      t.error = fmt::format("{}: message {} on {}: {}", recording.string(), m.sequence, ch.topic, e.what());
    }
    out.push_back(std::move(t));
  }
  return out;
}

void DecodeTwistCdr(const std::vector<uint8_t>& b, double* linear_x, double* angular_z) {
  cdr::CdrReader r(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()), "a Twist");
  double v[6];
  for (double& x : v) x = r.F64();  // linear x, y, z, then angular x, y, z
  *linear_x = v[0];
  *angular_z = v[5];
}

}  // namespace selene::io
