// runtime's CDR codec (selene/runtime/cdr.h, which reads recorded Twists and
// writes the console's ROS 2 channels) against Cyclone DDS's own, on raw
// bytes of two ROS 2 types that exercise every construct it has: a
// tf2_msgs/msg/TFMessage (a sequence of structs with strings, int32,
// uint32 and float64 fields) and a sensor_msgs/msg/CompressedImage (strings
// and a byte sequence), in either byte order.
//
// First input byte: bit 0 picks the type. The rest is a message with its
// encapsulation header. Properties:
//  - CdrReader only ever throws selene::Error (never reads out of bounds);
//  - where Cyclone's normaliser accepts the bytes, CdrReader accepts them
//    too and reads the same values as Cyclone's decoder;
//  - CdrWriter writes those values to the bytes Cyclone's encoder writes.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstring>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "ros2.h"
#include "selene/runtime/cdr.h"
#include "selene/runtime/check.h"

namespace {
using selene::cdr::CdrReader;
using selene::cdr::CdrWriter;
constexpr uint32_t kXcdr1 = 1;

struct Transform {
  int32_t sec = 0;
  uint32_t nsec = 0;
  std::string parent, child;
  double v[7] = {};
};

std::vector<Transform> ReadTf(CdrReader& r) {
  std::vector<Transform> out(r.SequenceLength(8));
  for (Transform& t : out) {
    t.sec = r.I32();
    t.nsec = r.U32();
    t.parent = r.String();
    t.child = r.String();
    for (double& x : t.v) x = r.F64();
  }
  return out;
}

struct Image {
  int32_t sec = 0;
  uint32_t nsec = 0;
  std::string frame, format, data;
};

Image ReadImage(CdrReader& r) {
  Image im;
  im.sec = r.I32();
  im.nsec = r.U32();
  im.frame = r.String();
  im.format = r.String();
  const uint32_t n = r.SequenceLength(1);
  for (uint32_t k = 0; k < n; ++k) im.data.push_back(static_cast<char>(r.U8()));
  return im;
}

std::string CycloneLE(const void* sample, const uint32_t* ops) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, kXcdr1);
  dds_stream_writeLE(&os, static_cast<const char*>(sample), ops);
  std::string out{'\x00', '\x01', '\x00', '\x00'};
  out.append(reinterpret_cast<const char*>(os.x.m_buffer), os.x.m_index);
  dds_ostreamLE_fini(&os);
  return out;
}

bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
// Cyclone holds a string as a C string: up to its first NUL
std::string CString(const std::string& s) { return s.substr(0, s.find('\0')); }
bool Str(const char* c, const std::string& s) { return c != nullptr && CString(s) == c; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const bool image = data[0] & 1;
  const std::string msg(reinterpret_cast<const char*>(data + 1), size - 1);

  bool own_ok = true;
  std::vector<Transform> tf;
  Image im;
  try {
    CdrReader r(msg, "fuzz input");
    if (image) {
      im = ReadImage(r);
    } else {
      tf = ReadTf(r);
    }
  } catch (const selene::Error&) {
    own_ok = false;
  }

  // Cyclone: plain CDR only, and a body it can normalise
  if (msg.size() < 5 || msg.size() > 4096 || msg[0] != 0 || (msg[1] != 0 && msg[1] != 1)) return 0;
  const bool little = msg[1] == 1;
  std::vector<char> body(msg.begin() + 4, msg.end());
  const dds_topic_descriptor_t& desc = image ? sensor_msgs_msg_dds__CompressedImage__desc : tf2_msgs_msg_dds__TFMessage__desc;
  uint32_t off = 0;
  const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  if (!dds_stream_normalize_data(body.data(), &off, static_cast<uint32_t>(body.size()), bswap, kXcdr1, desc.m_ops))
    return 0;
  if (!own_ok) selene::fuzz::Finding("CdrReader rejects a message that Cyclone accepts");

  void* sample = dds_alloc(desc.m_size);
  dds_istream_t is;
  dds_istream_init(&is, static_cast<uint32_t>(body.size()), body.data(), kXcdr1);
  dds_stream_read(&is, static_cast<char*>(sample), desc.m_ops);
  dds_istream_fini(&is);

  CdrWriter w;
  if (image) {
    const auto* c = static_cast<const sensor_msgs_msg_dds__CompressedImage_*>(sample);
    const bool same = c->header.stamp.sec == im.sec && c->header.stamp.nanosec == im.nsec &&
                      Str(c->header.frame_id, im.frame) && Str(c->format, im.format) &&
                      c->data._length == im.data.size() &&
                      (im.data.empty() || std::memcmp(c->data._buffer, im.data.data(), im.data.size()) == 0);
    if (!same) selene::fuzz::Finding("CdrReader and Cyclone read different CompressedImage fields");
    w.I32(im.sec);
    w.U32(im.nsec);
    w.String(CString(im.frame));
    w.String(CString(im.format));
    w.Bytes(im.data);
  } else {
    const auto* c = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(sample);
    if (c->transforms._length != tf.size()) selene::fuzz::Finding("CdrReader and Cyclone read different lengths");
    for (size_t k = 0; k < tf.size(); ++k) {
      const auto& t = c->transforms._buffer[k];
      const double v[7] = {t.transform.translation.x, t.transform.translation.y, t.transform.translation.z,
                           t.transform.rotation.x,    t.transform.rotation.y,    t.transform.rotation.z,
                           t.transform.rotation.w};
      bool same = t.header.stamp.sec == tf[k].sec && t.header.stamp.nanosec == tf[k].nsec &&
                  Str(t.header.frame_id, tf[k].parent) && Str(t.child_frame_id, tf[k].child);
      for (int i = 0; i < 7; ++i) same = same && Same(v[i], tf[k].v[i]);
      if (!same) selene::fuzz::Finding("CdrReader and Cyclone read different TransformStamped fields");
    }
    w.SequenceLength(tf.size());
    for (const Transform& t : tf) {
      w.I32(t.sec);
      w.U32(t.nsec);
      w.String(CString(t.parent));
      w.String(CString(t.child));
      for (double x : t.v) w.F64(x);
    }
  }
  if (w.data() != CycloneLE(sample, desc.m_ops)) selene::fuzz::Finding("CdrWriter and Cyclone write different bytes");
  dds_sample_free(sample, &desc, DDS_FREE_ALL);
  return 0;
}
