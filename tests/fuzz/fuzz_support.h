// Shared by the libFuzzer targets: bad input is reported by throwing
// selene::Error, which is an expected outcome; any other exception escapes
// the target, and libFuzzer reports it (like a crash, a leak or UB) as a
// finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "selene/runtime/check.h"

namespace selene::fuzz {

template <class F>
void ExpectError(F&& f) {
  try {
    f();
  } catch (const selene::Error&) {
  }
}

// A finding of the target's own checks (an invariant the code under test
// broke); abort() makes libFuzzer save the input.
[[noreturn]] inline void Finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

// A file for loaders that take a path, named after the process so that
// parallel fuzzers (-jobs) do not share it; rewritten for every input.
class TempFile {
 public:
  explicit TempFile(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "-" + name)) {}
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::filesystem::path& Write(const uint8_t* data, size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path_;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace selene::fuzz
