// `selene can flood` as a small executable of its own, for the vcan test:
// the user-mode-linux guest takes 3-5 s to load selene's ~150 shared
// libraries (every mmap and open is a slow system call under ptrace), this
// links only selene::io. Same options, same code, same JSON.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/can_command.h"
#include "selene/runtime/check.h"

int main(int argc, char** argv) {
  CLI::App app{"can_flood_sender: selene can flood, linked lean"};
  selene::cli::CanFloodOptions o;
  app.add_option("--iface", o.interface, "CAN interface")->capture_default_str();
  app.add_option("--rate", o.rate_hz, "frames per second")->capture_default_str();
  app.add_option("--seconds", o.seconds, "how long")->capture_default_str();
  app.add_option("--mix", o.mix, "garbage or valid")->capture_default_str();
  app.add_option("--min-batch", o.min_batch, "frames due before a sendmmsg() goes (1..64)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    std::cout << selene::cli::CanFlood(o).dump(2) << "\n";
  } catch (const selene::Error& e) {
    std::fprintf(stderr, "can_flood_sender: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
