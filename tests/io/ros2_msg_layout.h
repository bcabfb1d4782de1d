// ROS 2 message layouts read from the official .msg files
// (tests/data/ros2_msgs, see SOURCES.md), and a CDR decoder driven by them:
// what a test uses to check Selene's types against ROS 2's own definitions
// rather than against Selene's IDL. Shared by tests/io/ros2_layout_test.cc
// and the Fast DDS peer (tests/interop).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support.h"

namespace selene_test {
// ---- the .msg files -----------------------------------------------------------

// One field of a message: base type (a primitive, or "pkg/Type"), array
// kind and bound, string bound.
struct MsgField {
  std::string base, name;
  enum Array { kNone, kFixed, kUnbounded, kBounded } array = kNone;
  int array_size = 0;
  int string_bound = 0;  // string<=N; 0: unbounded
};
using MsgLayout = std::vector<MsgField>;

inline const std::set<std::string>& Primitives() {
  static const std::set<std::string> p = {"bool",  "byte",   "char",   "int8",    "uint8",   "int16",  "uint16",
                                          "int32", "uint32", "int64",  "uint64",  "float32", "float64", "string"};
  return p;
}

// Reads pkg/Type from tests/data/ros2_msgs/<pkg>_msg_<Type>[.<distro>].msg.
// A field type without a package is of the message's own package.
inline MsgLayout ReadMsg(const std::string& type, const std::string& distro = "") {
  const auto slash = type.find('/');
  const std::string pkg = type.substr(0, slash), name = type.substr(slash + 1);
  const std::filesystem::path file =
      DataFile("ros2_msgs/" + pkg + "_msg_" + name + (distro.empty() ? "" : "." + distro) + ".msg");
  std::ifstream in(file);
  MsgLayout out;
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));  // a comment (no string constants in these files)
    std::istringstream words(line);
    std::string t, n;
    if (!(words >> t >> n)) continue;
    std::string rest;
    std::getline(words, rest);
    if (n.find('=') != std::string::npos || rest.find('=') != std::string::npos) continue;  // a constant
    MsgField f;
    f.name = n;
    std::smatch m;
    if (std::regex_match(t, m, std::regex(R"((.+)\[(\d+)\])"))) {
      f.array = MsgField::kFixed;
      f.array_size = std::stoi(m[2]);
      t = m[1];
    } else if (std::regex_match(t, m, std::regex(R"((.+)\[<=(\d+)\])"))) {
      f.array = MsgField::kBounded;
      f.array_size = std::stoi(m[2]);
      t = m[1];
    } else if (std::regex_match(t, m, std::regex(R"((.+)\[\])"))) {
      f.array = MsgField::kUnbounded;
      t = m[1];
    }
    if (std::regex_match(t, m, std::regex(R"(string<=(\d+))"))) {
      f.string_bound = std::stoi(m[1]);
      t = "string";
    }
    if (!Primitives().count(t) && t.find('/') == std::string::npos) t = pkg + "/" + t;
    f.base = t;
    out.push_back(f);
  }
  EXPECT_FALSE(out.empty()) << file << ": no fields";
  return out;
}


// ---- CDR decoded by the .msg layout --------------------------------------------

// XCDR1 (what rmw_cyclonedds and rmw_fastrtps write for ROS types): after a
// 4-byte encapsulation header, each primitive aligned to its size (8 at
// most) from the start of the payload; strings and sequences a uint32
// count first (strings count their NUL); fixed arrays just the elements.
class CdrByMsg {
 public:
  explicit CdrByMsg(const std::vector<uint8_t>& bytes, std::string gid_distro = "humble")
      : b_(bytes), distro_(std::move(gid_distro)) {
    EXPECT_GE(b_.size(), 4u);
    EXPECT_EQ(b_[0], 0);
    EXPECT_EQ(b_[1], 1) << "little-endian CDR";
  }
  // Decodes the whole sample as pkg/Type: "a.b[2].c" -> value (numbers as
  // doubles, strings as they are, bytes of char/uint8 arrays as numbers).
  std::map<std::string, std::string> Decode(const std::string& type) {
    std::map<std::string, std::string> out;
    at_ = 4;
    Message(type, "", &out);
    EXPECT_LE(at_, b_.size());
    EXPECT_GE(at_ + 3, b_.size()) << "bytes left over after " << type;  // only padding may follow
    return out;
  }

 private:
  void Align(size_t n) { at_ = 4 + (at_ - 4 + n - 1) / n * n; }
  uint64_t Raw(size_t n) {
    Align(n);
    if (at_ + n > b_.size()) throw std::runtime_error("CDR runs out at " + std::to_string(at_));
    uint64_t v = 0;
    for (size_t k = 0; k < n; ++k) v |= static_cast<uint64_t>(b_[at_ + k]) << (8 * k);
    at_ += n;
    return v;
  }
  std::string Primitive(const std::string& t) {
    if (t == "string") {
      const uint64_t n = Raw(4);
      if (n == 0 || at_ + n > b_.size()) throw std::runtime_error("bad string length " + std::to_string(n));
      std::string s(reinterpret_cast<const char*>(&b_[at_]), n - 1);
      at_ += n;
      return s;
    }
    if (t == "float64") {
      const uint64_t u = Raw(8);
      double d;
      std::memcpy(&d, &u, 8);
      return fmt(d);
    }
    if (t == "float32") {
      const auto u = static_cast<uint32_t>(Raw(4));
      float f;
      std::memcpy(&f, &u, 4);
      return fmt(f);
    }
    static const std::map<std::string, std::pair<int, bool>> ints = {
        {"bool", {1, false}},  {"byte", {1, false}},   {"char", {1, false}},  {"uint8", {1, false}},
        {"int8", {1, true}},   {"int16", {2, true}},   {"uint16", {2, false}}, {"int32", {4, true}},
        {"uint32", {4, false}}, {"int64", {8, true}},  {"uint64", {8, false}}};
    const auto [n, is_signed] = ints.at(t);
    uint64_t u = Raw(static_cast<size_t>(n));
    if (is_signed && n < 8 && (u >> (8 * n - 1)) & 1) u |= ~uint64_t{0} << (8 * n);
    return is_signed ? std::to_string(static_cast<int64_t>(u)) : std::to_string(u);
  }
  static std::string fmt(double d) {
    std::ostringstream s;
    s.precision(17);
    s << d;
    return s.str();
  }
  void Element(const MsgField& f, const std::string& path, std::map<std::string, std::string>* out) {
    if (Primitives().count(f.base))
      (*out)[path] = Primitive(f.base);
    else
      Message(f.base, path + ".", out);
  }
  void Message(const std::string& type, const std::string& prefix, std::map<std::string, std::string>* out) {
    for (const MsgField& f : ReadMsg(type, type == "rmw_dds_common/Gid" ? distro_ : "")) {
      const std::string path = prefix + f.name;
      if (f.array == MsgField::kNone) {
        Element(f, path, out);
        continue;
      }
      const uint64_t n = f.array == MsgField::kFixed ? static_cast<uint64_t>(f.array_size) : Raw(4);
      if (n > b_.size()) throw std::runtime_error(path + ": " + std::to_string(n) + " elements");
      (*out)[path + ".size"] = std::to_string(n);
      for (uint64_t k = 0; k < n; ++k) Element(f, path + "[" + std::to_string(k) + "]", out);
    }
  }
  const std::vector<uint8_t>& b_;
  std::string distro_;
  size_t at_ = 4;
};

}  // namespace selene_test
