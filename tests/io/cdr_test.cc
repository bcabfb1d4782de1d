// runtime's CDR codec (selene/runtime/cdr.h) against an independent
// encoder: Cyclone DDS's own serialiser (dds_stream_writeLE, XCDR1) on the
// idlc-generated ROS 2 types, whose bytes are what rmw_cyclonedds puts on
// the wire. Strings of every length modulo 8 shift the alignment of what
// follows them, so padding errors show.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "ros2.h"
#include "selene/io/mcap.h"
#include "selene/runtime/cdr.h"
#include "selene/runtime/check.h"

namespace {

using selene::cdr::CdrReader;
using selene::cdr::CdrWriter;

constexpr uint32_t kXcdr1 = 1;

// Cyclone's XCDR1 little-endian body, with the CDR_LE encapsulation header.
std::string CycloneBytes(const void* sample, const dds_topic_descriptor_t& desc) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, kXcdr1);
  dds_stream_writeLE(&os, static_cast<const char*>(sample), desc.m_ops);
  std::string out{'\x00', '\x01', '\x00', '\x00'};
  out.append(reinterpret_cast<const char*>(os.x.m_buffer), os.x.m_index);
  dds_ostreamLE_fini(&os);
  return out;
}

TEST(Cdr, WriterMatchesCycloneOnTransformsWithEveryStringAlignment) {
  for (size_t len = 0; len < 9; ++len) {
    const std::string parent(len, 'p'), child(len + 3, 'c');
    geometry_msgs_msg_dds__TransformStamped_ t[2] = {};
    for (int k = 0; k < 2; ++k) {
      t[k].header.stamp = {1700000000 + k, 123456789u + static_cast<uint32_t>(k)};
      t[k].header.frame_id = const_cast<char*>(parent.c_str());
      t[k].child_frame_id = const_cast<char*>(child.c_str());
      t[k].transform.translation = {1.5 + k, -2.25, 3e-9};
      t[k].transform.rotation = {0.1, -0.2, 0.3, 0.9};
    }
    tf2_msgs_msg_dds__TFMessage_ msg{};
    msg.transforms._length = msg.transforms._maximum = 2;
    msg.transforms._buffer = t;

    CdrWriter w;
    w.SequenceLength(2);
    for (int k = 0; k < 2; ++k) {
      w.Time(uint64_t{1700000000u + k} * 1000000000u + 123456789u + k);
      w.String(parent);
      w.String(child);
      for (double v : {1.5 + k, -2.25, 3e-9, 0.1, -0.2, 0.3, 0.9}) w.F64(v);
    }
    EXPECT_EQ(w.data(), CycloneBytes(&msg, tf2_msgs_msg_dds__TFMessage__desc)) << "frame id length " << len;
  }
}

TEST(Cdr, WriterMatchesCycloneOnAnImageAndTheReaderReadsItBack) {
  for (size_t n : {0u, 1u, 5u, 1000u}) {
    std::vector<uint8_t> jpeg(n);
    for (size_t k = 0; k < n; ++k) jpeg[k] = static_cast<uint8_t>(k * 37);
    sensor_msgs_msg_dds__CompressedImage_ im{};
    im.header.stamp = {12, 500};
    im.header.frame_id = const_cast<char*>("mast_optical");
    im.format = const_cast<char*>("jpeg");
    im.data._length = im.data._maximum = static_cast<uint32_t>(n);
    im.data._buffer = jpeg.data();
    const std::string cyclone = CycloneBytes(&im, sensor_msgs_msg_dds__CompressedImage__desc);

    CdrWriter w;  // sensor_msgs' field order: header, format, data
    w.Time(12'000'000'500ull);
    w.String("mast_optical");
    w.String("jpeg");
    w.Bytes(std::string(jpeg.begin(), jpeg.end()));
    EXPECT_EQ(w.data(), cyclone) << n << " bytes";

    CdrReader r(cyclone, "a CompressedImage");
    EXPECT_EQ(r.TimeNs(), 12'000'000'500ull);
    EXPECT_EQ(r.String(), "mast_optical");
    EXPECT_EQ(r.String(), "jpeg");
    ASSERT_EQ(r.SequenceLength(), n);
    for (size_t k = 0; k < n; ++k) ASSERT_EQ(r.U8(), jpeg[k]);
    EXPECT_EQ(r.remaining(), 0u);
  }
}

TEST(Cdr, ReaderReadsBigEndianAsCycloneWritesIt) {
  geometry_msgs_msg_dds__Twist_ t{{0.75, 0, 0}, {0, 0, -0.125}};
  dds_ostreamBE_t os;
  dds_ostreamBE_init(&os, 0, kXcdr1);
  dds_stream_writeBE(&os, reinterpret_cast<const char*>(&t), geometry_msgs_msg_dds__Twist__desc.m_ops);
  std::vector<uint8_t> be(os.x.m_buffer, os.x.m_buffer + os.x.m_index);
  be.insert(be.begin(), 4, 0);  // the CDR_BE encapsulation header
  dds_ostreamBE_fini(&os);
  double v = 0, w = 0;
  selene::io::DecodeTwistCdr(be, &v, &w);
  EXPECT_EQ(v, 0.75);
  EXPECT_EQ(w, -0.125);
}

// A malformed message is an error naming what and where, never a read past
// the end.
TEST(Cdr, MalformedMessagesAreErrorsNamingTheOffset) {
  const auto message = [](auto f) -> std::string {
    try {
      f();
    } catch (const selene::Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message([] { CdrReader r(std::string("\x00\x01", 2), "m"); }).find("shorter than the 4-byte"),
            std::string::npos);
  EXPECT_NE(message([] { CdrReader r(std::string("\x00\x07\x00\x00", 4), "m"); }).find("not plain CDR"),
            std::string::npos);
  CdrWriter w;
  w.String("odom");
  std::string cut = w.data();
  cut.resize(cut.size() - 1);  // the NUL lost
  EXPECT_NE(message([&] { CdrReader(cut, "m").String(); }).find("a string needs 5 bytes at offset 8"),
            std::string::npos);
  std::string no_nul = w.data();
  no_nul.back() = 'x';
  EXPECT_NE(message([&] { CdrReader(no_nul, "m").String(); }).find("does not end in NUL"), std::string::npos);
  CdrWriter s;
  s.SequenceLength(1000000);
  s.F64(1);
  EXPECT_NE(message([&] { CdrReader(s.data(), "m").SequenceLength(8); }).find("runs past the message's end"),
            std::string::npos);
  CdrWriter b;
  b.U8(2);
  EXPECT_NE(message([&] { CdrReader(b.data(), "m").Bool(); }).find("not 0 or 1"), std::string::npos);
  EXPECT_NE(message([&] { CdrReader(b.data(), "m").F64(); }).find("a float64 needs 8 bytes at offset 4, only 1 left"),
            std::string::npos);
  EXPECT_NE(message([&] {
              CdrReader r(b.data(), "m");
              r.U8();
              r.F64();
            }).find("alignment needs 7 bytes at offset 5"),
            std::string::npos);
}

}  // namespace
