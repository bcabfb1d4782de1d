#include "selene/runtime/cdr.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <utility>

#include "selene/runtime/check.h"

namespace selene::cdr {
namespace {
constexpr size_t kHeader = 4;  // encapsulation kind (2 bytes) and options (2)

template <class T>
T ByteSwapped(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  std::memcpy(&v, b, sizeof(T));
  return v;
}
}  // namespace

static_assert(std::endian::native == std::endian::little, "CdrWriter writes the host's bytes as little endian");

CdrWriter::CdrWriter() : buf_{'\x00', '\x01', '\x00', '\x00'} {}

void CdrWriter::Align(size_t n) {
  const size_t pos = buf_.size() - kHeader;
  if (pos % n) buf_.append(n - pos % n, '\0');
}

template <class T>
void CdrWriter::Raw(T v) {
  Align(sizeof(T));
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  buf_.append(b, sizeof(T));
}

void CdrWriter::U8(uint8_t v) { buf_.push_back(static_cast<char>(v)); }
void CdrWriter::U32(uint32_t v) { Raw(v); }
void CdrWriter::I32(int32_t v) { Raw(v); }
void CdrWriter::F64(double v) { Raw(v); }

void CdrWriter::String(std::string_view s) {
  SELENE_DEMAND(s.size() < std::numeric_limits<uint32_t>::max());
  U32(static_cast<uint32_t>(s.size() + 1));
  buf_.append(s);
  buf_.push_back('\0');
}

void CdrWriter::SequenceLength(size_t n) {
  SELENE_DEMAND(n <= std::numeric_limits<uint32_t>::max());
  U32(static_cast<uint32_t>(n));
}

void CdrWriter::Bytes(std::string_view bytes) {
  SequenceLength(bytes.size());
  buf_.append(bytes);
}

void CdrWriter::Time(uint64_t t_ns) {
  const uint64_t sec = t_ns / 1'000'000'000ull;
  SELENE_DEMAND(sec <= static_cast<uint64_t>(std::numeric_limits<int32_t>::max()));
  I32(static_cast<int32_t>(sec));
  U32(static_cast<uint32_t>(t_ns % 1'000'000'000ull));
}

CdrReader::CdrReader(std::string_view bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {
  SELENE_THROW_UNLESS(bytes_.size() >= kHeader, "{}: {} bytes, shorter than the 4-byte CDR encapsulation header",
                      what_, bytes_.size());
  const auto b0 = static_cast<uint8_t>(bytes_[0]), b1 = static_cast<uint8_t>(bytes_[1]);
  SELENE_THROW_UNLESS(b0 == 0 && b1 <= 1, "{}: encapsulation 0x{:02x}{:02x} is not plain CDR (0x0000 or 0x0001)", what_,
                      b0, b1);
  little_ = b1 == 1;
}

void CdrReader::Need(size_t n, const char* field) const {
  SELENE_THROW_UNLESS(n <= bytes_.size() - at_, "{}: {} needs {} bytes at offset {}, only {} left", what_, field, n,
                      at_, bytes_.size() - at_);
}

void CdrReader::Align(size_t n) {
  const size_t pos = at_ - kHeader;
  if (pos % n) {
    const size_t pad = n - pos % n;
    Need(pad, "alignment");
    at_ += pad;
  }
}

template <class T>
T CdrReader::Raw(const char* field) {
  Align(sizeof(T));
  Need(sizeof(T), field);
  T v;
  std::memcpy(&v, bytes_.data() + at_, sizeof(T));
  at_ += sizeof(T);
  return little_ ? v : ByteSwapped(v);
}

bool CdrReader::Bool() {
  const uint8_t v = U8();
  SELENE_THROW_UNLESS(v <= 1, "{}: a bool at offset {} is {}, not 0 or 1", what_, at_ - 1, v);
  return v == 1;
}
uint8_t CdrReader::U8() { return Raw<uint8_t>("a uint8"); }
uint32_t CdrReader::U32() { return Raw<uint32_t>("a uint32"); }
int32_t CdrReader::I32() { return Raw<int32_t>("an int32"); }
double CdrReader::F64() { return Raw<double>("a float64"); }

std::string CdrReader::String() {
  const uint32_t n = U32();
  SELENE_THROW_UNLESS(n >= 1, "{}: a string at offset {} has length 0 (CDR counts its NUL)", what_, at_ - 4);
  Need(n, "a string");
  SELENE_THROW_UNLESS(bytes_[at_ + n - 1] == '\0', "{}: the string at offset {} does not end in NUL", what_, at_);
  std::string s(bytes_.substr(at_, n - 1));
  at_ += n;
  return s;
}

uint32_t CdrReader::SequenceLength(size_t min_element_bytes) {
  const uint32_t n = U32();
  SELENE_THROW_UNLESS(static_cast<uint64_t>(n) * std::max<size_t>(min_element_bytes, 1) <= remaining(),
                      "{}: a sequence of {} elements at offset {} runs past the message's end ({} bytes left)", what_,
                      n, at_ - 4, remaining());
  return n;
}

uint64_t CdrReader::TimeNs() {
  const int32_t sec = I32();
  const uint32_t nsec = U32();
  SELENE_THROW_UNLESS(sec >= 0 && nsec < 1'000'000'000u, "{}: time {} s {} ns at offset {} is out of range", what_,
                      sec, nsec, at_ - 8);
  return static_cast<uint64_t>(sec) * 1'000'000'000ull + nsec;
}

}  // namespace selene::cdr
