// netem_link: an impaired network link between two network namespaces of
// its own, for the network-fault tests (this machine's kernel has no netem
// qdisc). It makes namespaces A and B, each with its loopback and a TUN
// device netem0 (A 10.77.0.1, B 10.77.0.2, point to point, multicast),
// runs one shell command in each, and carries every IP packet between the
// two TUN devices itself, as netem would on a wire: each one dropped with
// probability --loss, delayed by --delay-ms plus a uniform jitter of
// +-(--jitter-ms), sent twice with probability --duplicate, and held back
// behind the packets after it with probability --reorder (by 2 x the delay
// plus the jitter, at least 10 ms). SIGUSR1 cuts the link (a partition:
// every packet dropped, counted apart), SIGUSR2 heals it. One seeded
// generator per direction: the same traffic meets the same faults. The
// flags set both directions; --ab KEY=VALUE and --ba KEY=VALUE set one
// (A -> B, B -> A; keys loss, delay_ms, jitter_ms, duplicate, reorder), as
// netem's qdisc sets each interface's way out.
//
// The commands see NETEM_LINK_PID (the pid to signal), NETEM_A and NETEM_B
// (the addresses) and NETEM_IFACE. When both have exited the link writes
// its counters to --json (per direction: packets in, dropped, dropped in a
// partition, duplicated, held back, delivered, delivered out of order) and
// exits with A's status (B's when A's is 0). Traffic stays inside the two
// namespaces: neither has a route anywhere else. Needs CAP_SYS_ADMIN and
// CAP_NET_ADMIN (root), or exits 77 saying why.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <net/route.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <queue>
#include <random>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

struct Impairment {
  double loss = 0, duplicate = 0, reorder = 0;  // probabilities
  double delay_ms = 0, jitter_ms = 0;
};

struct DirectionStats {
  uint64_t in = 0, dropped = 0, partition_dropped = 0, duplicated = 0, held_back = 0;
  uint64_t delivered = 0, out_of_order = 0;
  uint64_t write_failed = 0;
};

struct Packet {
  Clock::time_point due;
  uint64_t order;  // tie-break: packets due at once leave in arrival order
  uint64_t seq;    // arrival number in its direction
  int direction;   // 0: A -> B, 1: B -> A
  std::vector<uint8_t> bytes;
  bool operator>(const Packet& o) const { return due != o.due ? due > o.due : order > o.order; }
};

[[noreturn]] void Fail(int code, const std::string& what) {
  std::fprintf(stderr, "netem_link: %s: %s\n", what.c_str(), errno ? std::strerror(errno) : "");
  std::exit(code);
}

void Configure(int sock, const char* name, unsigned long request, const char* addr) {
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", name);
  auto* sin = reinterpret_cast<sockaddr_in*>(&ifr.ifr_addr);
  sin->sin_family = AF_INET;
  inet_pton(AF_INET, addr, &sin->sin_addr);
  if (ioctl(sock, request, &ifr) != 0) Fail(1, std::string("configuring ") + name + " with " + addr);
}

void Up(int sock, const char* name) {
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", name);
  if (ioctl(sock, SIOCGIFFLAGS, &ifr) != 0) Fail(1, std::string("reading the flags of ") + name);
  ifr.ifr_flags |= IFF_UP | IFF_RUNNING | (std::strcmp(name, "lo") ? IFF_MULTICAST : 0);
  if (ioctl(sock, SIOCSIFFLAGS, &ifr) != 0) Fail(1, std::string("bringing up ") + name);
}

// A new network namespace for the calling thread, with lo up and netem0 at
// `self` (peer `peer`), multicast routed through it. Returns the TUN fd
// and, in *ns, an fd of the namespace.
int MakeNamespace(const char* self, const char* peer, int* ns) {
  if (unshare(CLONE_NEWNET) != 0) Fail(77, "cannot create a network namespace (needs root)");
  const int tun = open("/dev/net/tun", O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (tun < 0) Fail(77, "cannot open /dev/net/tun");
  ifreq ifr{};
  ifr.ifr_flags = IFF_TUN | IFF_NO_PI;
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "netem0");
  if (ioctl(tun, TUNSETIFF, &ifr) != 0) Fail(77, "cannot create the TUN device netem0");
  const int sock = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (sock < 0) Fail(1, "socket");
  Up(sock, "lo");
  Configure(sock, "netem0", SIOCSIFADDR, self);
  Configure(sock, "netem0", SIOCSIFDSTADDR, peer);
  Up(sock, "netem0");
  // multicast (DDS discovery) leaves through netem0
  rtentry rt{};
  auto* dst = reinterpret_cast<sockaddr_in*>(&rt.rt_dst);
  auto* mask = reinterpret_cast<sockaddr_in*>(&rt.rt_genmask);
  dst->sin_family = mask->sin_family = AF_INET;
  inet_pton(AF_INET, "224.0.0.0", &dst->sin_addr);
  inet_pton(AF_INET, "240.0.0.0", &mask->sin_addr);
  rt.rt_flags = RTF_UP;
  char dev[] = "netem0";
  rt.rt_dev = dev;
  if (ioctl(sock, SIOCADDRT, &rt) != 0) Fail(1, "adding the multicast route");
  close(sock);
  *ns = open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  if (*ns < 0) Fail(1, "opening the namespace");
  return tun;
}

pid_t Spawn(int ns, const std::string& command, const sigset_t& blocked) {
  const pid_t pid = fork();
  if (pid < 0) Fail(1, "fork");
  if (pid == 0) {
    if (setns(ns, CLONE_NEWNET) != 0) Fail(1, "setns");
    sigprocmask(SIG_UNBLOCK, &blocked, nullptr);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

nlohmann::json Json(const DirectionStats& s) {
  return {{"in", s.in},
          {"dropped", s.dropped},
          {"partition_dropped", s.partition_dropped},
          {"duplicated", s.duplicated},
          {"held_back", s.held_back},
          {"delivered", s.delivered},
          {"out_of_order", s.out_of_order},
          {"write_failed", s.write_failed}};
}

// Applies "KEY=VALUE" to one direction's impairment; false with *error set
// on an unknown key or a value out of range.
bool Override(const std::string& kv, Impairment* imp, std::string* error) {
  const size_t eq = kv.find('=');
  const std::string key = kv.substr(0, eq);
  double v = 0;
  try {
    size_t used = 0;
    v = std::stod(kv.substr(eq == std::string::npos ? kv.size() : eq + 1), &used);
    if (eq + 1 + used != kv.size()) throw std::invalid_argument(kv);
  } catch (const std::exception&) {
    *error = "'" + kv + "': expected KEY=NUMBER";
    return false;
  }
  double* field = key == "loss"        ? &imp->loss
                  : key == "duplicate" ? &imp->duplicate
                  : key == "reorder"   ? &imp->reorder
                  : key == "delay_ms"  ? &imp->delay_ms
                  : key == "jitter_ms" ? &imp->jitter_ms
                                       : nullptr;
  if (field == nullptr) {
    *error = "'" + kv + "': unknown key (loss, delay_ms, jitter_ms, duplicate, reorder)";
    return false;
  }
  const bool probability = field != &imp->delay_ms && field != &imp->jitter_ms;
  if (!(v >= 0 && v <= (probability ? 1.0 : 10000.0))) {
    *error = "'" + kv + "': out of range " + (probability ? "[0, 1]" : "[0, 10000] ms");
    return false;
  }
  *field = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"netem_link: two network namespaces joined by an impaired link"};
  Impairment imp;
  uint64_t seed = 1;
  std::string cmd_a, cmd_b, json_file;
  double timeout_s = 120;
  app.add_option("--loss", imp.loss, "probability a packet is dropped")->check(CLI::Range(0.0, 1.0));
  app.add_option("--delay-ms", imp.delay_ms, "one-way delay (ms)")->check(CLI::Range(0.0, 10000.0));
  app.add_option("--jitter-ms", imp.jitter_ms, "uniform jitter around the delay (+- ms)")
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--duplicate", imp.duplicate, "probability a packet is sent twice")->check(CLI::Range(0.0, 1.0));
  app.add_option("--reorder", imp.reorder, "probability a packet is held back behind later ones")
      ->check(CLI::Range(0.0, 1.0));
  std::vector<std::string> over[2];
  app.add_option("--ab", over[0], "KEY=VALUE for the A -> B direction only (repeatable)");
  app.add_option("--ba", over[1], "KEY=VALUE for the B -> A direction only (repeatable)");
  app.add_option("--seed", seed, "the generators' seed");
  app.add_option("--timeout", timeout_s, "kill both commands after this many seconds")->check(CLI::Range(1.0, 3600.0));
  app.add_option("--a", cmd_a, "shell command run in namespace A (10.77.0.1)")->required();
  app.add_option("--b", cmd_b, "shell command run in namespace B (10.77.0.2)")->required();
  app.add_option("--json", json_file, "write the link's counters here")->required();
  CLI11_PARSE(app, argc, argv);
  Impairment dir[2] = {imp, imp};
  for (int d = 0; d < 2; ++d) {
    for (const std::string& kv : over[d]) {
      std::string error;
      if (!Override(kv, &dir[d], &error)) {
        std::fprintf(stderr, "netem_link: --%s %s\n", d == 0 ? "ab" : "ba", error.c_str());
        return 2;
      }
    }
    if (dir[d].jitter_ms > dir[d].delay_ms) {
      std::fprintf(stderr, "netem_link: %s: jitter %.3f ms is larger than the delay %.3f ms\n",
                   d == 0 ? "A -> B" : "B -> A", dir[d].jitter_ms, dir[d].delay_ms);
      return 2;
    }
  }

  // signals through a signalfd; the children get them back unblocked
  sigset_t sigs;
  sigemptyset(&sigs);
  for (int s : {SIGUSR1, SIGUSR2, SIGCHLD, SIGINT, SIGTERM}) sigaddset(&sigs, s);
  sigprocmask(SIG_BLOCK, &sigs, nullptr);
  const int sfd = signalfd(-1, &sigs, SFD_CLOEXEC | SFD_NONBLOCK);
  if (sfd < 0) Fail(1, "signalfd");

  const int host = open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  int ns[2];
  int tun[2];
  tun[0] = MakeNamespace("10.77.0.1", "10.77.0.2", &ns[0]);
  if (setns(host, CLONE_NEWNET) != 0) Fail(1, "setns");
  tun[1] = MakeNamespace("10.77.0.2", "10.77.0.1", &ns[1]);
  if (setns(host, CLONE_NEWNET) != 0) Fail(1, "setns");

  setenv("NETEM_LINK_PID", std::to_string(getpid()).c_str(), 1);
  setenv("NETEM_A", "10.77.0.1", 1);
  setenv("NETEM_B", "10.77.0.2", 1);
  setenv("NETEM_IFACE", "netem0", 1);
  pid_t child[2] = {Spawn(ns[0], cmd_a, sigs), Spawn(ns[1], cmd_b, sigs)};
  int status[2] = {-1, -1};

  std::mt19937_64 rng[2] = {std::mt19937_64(seed), std::mt19937_64(seed ^ 0x9e3779b97f4a7c15ull)};
  std::uniform_real_distribution<double> u01(0, 1);
  DirectionStats st[2];
  uint64_t highest[2] = {0, 0}, order = 0;
  bool partitioned = false;
  uint64_t partitions = 0;
  std::priority_queue<Packet, std::vector<Packet>, std::greater<>> queue;
  const Clock::time_point start = Clock::now();
  std::vector<uint8_t> buf(65536);
  const auto ms = [](double v) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(v));
  };

  while (child[0] > 0 || child[1] > 0) {
    // deliver what is due
    const Clock::time_point now = Clock::now();
    while (!queue.empty() && queue.top().due <= now) {
      const Packet& p = queue.top();
      DirectionStats& s = st[p.direction];
      if (write(tun[1 - p.direction], p.bytes.data(), p.bytes.size()) == static_cast<ssize_t>(p.bytes.size())) {
        ++s.delivered;
        if (p.seq < highest[p.direction]) ++s.out_of_order;
        highest[p.direction] = std::max(highest[p.direction], p.seq);
      } else {
        ++s.write_failed;
      }
      queue.pop();
    }
    int timeout_ms = 100;
    if (!queue.empty())
      timeout_ms =
          static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(queue.top().due - Clock::now()).count());
    pollfd fds[3] = {{tun[0], POLLIN, 0}, {tun[1], POLLIN, 0}, {sfd, POLLIN, 0}};
    if (poll(fds, 3, std::max(0, std::min(timeout_ms, 100))) < 0 && errno != EINTR) Fail(1, "poll");
    for (int d = 0; d < 2; ++d) {
      if (!(fds[d].revents & POLLIN)) continue;
      for (;;) {
        const ssize_t n = read(tun[d], buf.data(), buf.size());
        if (n <= 0) break;
        DirectionStats& s = st[d];
        const uint64_t seq = ++s.in;
        if (partitioned) {
          ++s.partition_dropped;
          continue;
        }
        // the draws in a fixed order per packet, whatever the settings
        const double drop = u01(rng[d]), dup = u01(rng[d]), hold = u01(rng[d]);
        const double jitter[2] = {u01(rng[d]), u01(rng[d])};
        const Impairment& imp_d = dir[d];
        if (drop < imp_d.loss) {
          ++s.dropped;
          continue;
        }
        const int copies = dup < imp_d.duplicate ? 2 : 1;
        if (copies == 2) ++s.duplicated;
        const bool held = hold < imp_d.reorder;
        if (held) ++s.held_back;
        for (int c = 0; c < copies; ++c) {
          double delay = imp_d.delay_ms + imp_d.jitter_ms * (2 * jitter[c] - 1);
          if (held) delay += std::max(10.0, 2 * imp_d.delay_ms + imp_d.jitter_ms);
          queue.push(
              Packet{Clock::now() + ms(delay), order++, seq, d, std::vector<uint8_t>(buf.begin(), buf.begin() + n)});
        }
      }
    }
    if (fds[2].revents & POLLIN) {
      signalfd_siginfo si;
      while (read(sfd, &si, sizeof si) == sizeof si) {
        if (si.ssi_signo == SIGUSR1 && !partitioned) {
          partitioned = true;
          ++partitions;
          std::fprintf(stderr, "netem_link: partition at %.3f s\n",
                       std::chrono::duration<double>(Clock::now() - start).count());
        } else if (si.ssi_signo == SIGUSR2 && partitioned) {
          partitioned = false;
          std::fprintf(stderr, "netem_link: healed at %.3f s\n",
                       std::chrono::duration<double>(Clock::now() - start).count());
        } else if (si.ssi_signo == SIGINT || si.ssi_signo == SIGTERM) {
          for (pid_t c : child)
            if (c > 0) kill(c, SIGTERM);
        }
      }
    }
    for (int k = 0; k < 2; ++k) {
      int ws = 0;
      if (child[k] > 0 && waitpid(child[k], &ws, WNOHANG) == child[k]) {
        status[k] = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + WTERMSIG(ws);
        child[k] = 0;
      }
    }
    if (std::chrono::duration<double>(Clock::now() - start).count() > timeout_s) {
      std::fprintf(stderr, "netem_link: --timeout %.0f s: killing the commands\n", timeout_s);
      for (pid_t& c : child)
        if (c > 0) kill(c, SIGKILL);
      timeout_s = 1e9;
    }
  }
  const auto settings = [](const Impairment& i) {
    return nlohmann::json{{"loss", i.loss},
                          {"delay_ms", i.delay_ms},
                          {"jitter_ms", i.jitter_ms},
                          {"duplicate", i.duplicate},
                          {"reorder", i.reorder}};
  };
  nlohmann::json j = {{"a_to_b", Json(st[0])},
                      {"b_to_a", Json(st[1])},
                      {"partitions", partitions},
                      {"status_a", status[0]},
                      {"status_b", status[1]},
                      {"wall_s", std::chrono::duration<double>(Clock::now() - start).count()},
                      {"seed", seed}};
  j["a_to_b"]["settings"] = settings(dir[0]);
  j["b_to_a"]["settings"] = settings(dir[1]);
  std::ofstream(json_file) << j.dump(2) << "\n";
  return status[0] != 0 ? status[0] : status[1];
}
