#include "selene/runtime/check.h"

#include <cstdio>
#include <cstdlib>

namespace selene::internal {

void DemandFailed(const char* condition, const char* file, int line,
                  const std::string& detail) {
  // stderr directly: the logger may be the thing that is broken.
  std::fprintf(stderr, "selene: internal error: %s:%d: SELENE_DEMAND(%s) failed%s%s\n",
               file, line, condition, detail.empty() ? "" : ": ", detail.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace selene::internal
