// Checks used throughout Selene (STYLE.md, habit 6).
//
//   SELENE_THROW_UNLESS(cond, fmt, args...)  user input and configuration:
//       throws selene::Error with a formatted message that names what was
//       wrong and where. Always on.
//   SELENE_DEMAND(cond)  internal invariants: prints the condition and the
//       source location to stderr and aborts. Always on, also in Release.
//   SELENE_DASSERT(cond)  hot-path invariants: like SELENE_DEMAND in debug
//       builds, compiled out when NDEBUG is defined.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace selene {

// The one exception type for bad input. Its message is meant for the user
// and is printed as is by the command line.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {
[[noreturn]] void DemandFailed(const char* condition, const char* file, int line,
                               const std::string& detail);
}  // namespace internal

}  // namespace selene

#define SELENE_THROW_UNLESS(cond, ...)                     \
  do {                                                     \
    if (!(cond)) [[unlikely]] {                            \
      throw ::selene::Error(::fmt::format(__VA_ARGS__));   \
    }                                                      \
  } while (false)

#define SELENE_DEMAND(cond)                                                  \
  do {                                                                       \
    if (!(cond)) [[unlikely]] {                                              \
      ::selene::internal::DemandFailed(#cond, __FILE__, __LINE__, {});       \
    }                                                                        \
  } while (false)

#define SELENE_DEMAND_MSG(cond, ...)                                         \
  do {                                                                       \
    if (!(cond)) [[unlikely]] {                                              \
      ::selene::internal::DemandFailed(#cond, __FILE__, __LINE__,            \
                                       ::fmt::format(__VA_ARGS__));          \
    }                                                                        \
  } while (false)

#ifdef NDEBUG
#define SELENE_DASSERT(cond) \
  do {                       \
  } while (false)
#else
#define SELENE_DASSERT(cond) SELENE_DEMAND(cond)
#endif
