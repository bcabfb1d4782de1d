// OMG CDR (plain CDR, "XCDR1"), the serialisation ROS 2 puts on the wire
// (rmw_cyclonedds, rmw_fastrtps) and Foxglove's "cdr" message encoding.
//
// A message is a 4-byte encapsulation header (0x00 0x01 for little endian,
// 0x00 0x00 for big endian, then two option bytes) followed by the fields
// in declaration order. Each primitive is aligned to its own size (8 for
// 64-bit values), counted from the end of the header; a string is a uint32
// length that includes its terminating NUL, the bytes and the NUL; a
// sequence is a uint32 element count and the elements. (OMG DDS-XTypes
// 1.3, 7.4.3; ROS 2's rosidl types map one to one: bool and uint8 one byte,
// float64 eight, builtin_interfaces/Time int32 sec then uint32 nanosec.)
//
// CdrWriter writes little endian. CdrReader reads either byte order and
// throws selene::Error naming the offset when the message is shorter than
// its fields, a length runs past the end or a string lacks its NUL, so a
// malformed message from the network is an error, never a read out of
// bounds.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace selene::cdr {

class CdrWriter {
 public:
  CdrWriter();  // starts with the little-endian encapsulation header

  void Bool(bool v) { U8(v ? 1 : 0); }
  void U8(uint8_t v);
  void U32(uint32_t v);
  void I32(int32_t v);
  void F64(double v);
  void String(std::string_view s);
  // a sequence's element count; the caller then writes the elements
  void SequenceLength(size_t n);
  // uint8[]: the count and the bytes
  void Bytes(std::string_view bytes);
  // builtin_interfaces/Time and Duration: whole seconds and nanoseconds
  void Time(uint64_t t_ns);

  const std::string& data() const { return buf_; }
  std::string Take() { return std::move(buf_); }

 private:
  void Align(size_t n);
  template <class T>
  void Raw(T v);
  std::string buf_;
};

class CdrReader {
 public:
  // `what` names the message in errors (e.g. "geometry_msgs/msg/Twist").
  CdrReader(std::string_view bytes, std::string what);

  bool little_endian() const { return little_; }
  bool Bool();
  uint8_t U8();
  uint32_t U32();
  int32_t I32();
  double F64();
  std::string String();
  // a sequence's element count, checked against what is left: every element
  // takes at least `min_element_bytes`
  uint32_t SequenceLength(size_t min_element_bytes = 1);
  uint64_t TimeNs();  // builtin_interfaces/Time, as nanoseconds (seconds must not be negative)
  size_t remaining() const { return bytes_.size() - at_; }
  size_t offset() const { return at_; }

 private:
  void Align(size_t n);
  void Need(size_t n, const char* field) const;
  template <class T>
  T Raw(const char* field);
  std::string_view bytes_;
  std::string what_;
  size_t at_ = 4;
  bool little_ = true;
};

}  // namespace selene::cdr
