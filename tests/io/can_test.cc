// Selene's CAN protocol: the codec against the DBC (parsed here), the
// checksum against its published check value, the candump log format, and
// the command validator: a clean log, and one crafted log per rule.
#include "selene/io/can.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "selene/io/can_flood.h"
#include "selene/io/command_validation.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::io {
namespace {

namespace fs = std::filesystem;
const fs::path kDbc = fs::path(selene_test::SourceDir()) / "io/can/selene.dbc";
const fs::path kRules = fs::path(selene_test::SourceDir()) / "io/can/rules.yaml";

// ---- a small DBC parser: BO_, SG_ and the GenMsgCycleTime attribute ----
struct DbcSignal {
  int start = 0, length = 0;
  bool intel = true, is_signed = false;
  double factor = 1, offset = 0, min = 0, max = 0;
  std::string unit;
};
struct DbcMessage {
  std::string name;
  int dlc = 0, cycle_ms = 0;
  std::map<std::string, DbcSignal> signals;
};

std::map<uint32_t, DbcMessage> ParseDbc(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(static_cast<bool>(in)) << file;
  std::map<uint32_t, DbcMessage> out;
  const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) \w+)");
  const std::regex sg(
      R"re(^ SG_ (\w+) : (\d+)\|(\d+)@([01])([+-]) \(([-\d.eE]+),([-\d.eE]+)\) \[([-\d.eE]+)\|([-\d.eE]+)\] "([^"]*)")re");
  const std::regex cycle(R"(^BA_ "GenMsgCycleTime" BO_ (\d+) (\d+);)");
  std::string line;
  uint32_t current = 0;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, bo)) {
      current = static_cast<uint32_t>(std::stoul(m[1]));
      out[current].name = m[2];
      out[current].dlc = std::stoi(m[3]);
    } else if (std::regex_search(line, m, sg)) {
      DbcSignal s;
      s.start = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.intel = m[4] == "1";
      s.is_signed = m[5] == "-";
      s.factor = std::stod(m[6]);
      s.offset = std::stod(m[7]);
      s.min = std::stod(m[8]);
      s.max = std::stod(m[9]);
      s.unit = m[10];
      out[current].signals[m[1]] = s;
    } else if (std::regex_search(line, m, cycle)) {
      out[static_cast<uint32_t>(std::stoul(m[1]))].cycle_ms = std::stoi(m[2]);
    }
  }
  return out;
}

TEST(CanCodec, TheCodecAndTheDbcAgreeSignalBySignal) {
  const auto dbc = ParseDbc(kDbc);
  ASSERT_EQ(dbc.size(), SeleneCanMessages().size());
  for (const CanMessageSpec& m : SeleneCanMessages()) {
    ASSERT_TRUE(dbc.count(m.id)) << m.name;
    const DbcMessage& d = dbc.at(m.id);
    EXPECT_EQ(d.name, m.name);
    EXPECT_EQ(d.dlc, m.dlc) << m.name;
    EXPECT_EQ(d.cycle_ms, m.cycle_ms) << m.name;
    ASSERT_EQ(d.signals.size(), m.signals.size()) << m.name;
    for (const CanSignal& s : m.signals) {
      ASSERT_TRUE(d.signals.count(s.name)) << m.name << "." << s.name;
      const DbcSignal& ds = d.signals.at(s.name);
      EXPECT_EQ(ds.start, s.start_bit) << s.name;
      EXPECT_EQ(ds.length, s.length) << s.name;
      EXPECT_TRUE(ds.intel) << s.name;  // the codec packs little-endian only
      EXPECT_EQ(ds.is_signed, s.is_signed) << s.name;
      EXPECT_DOUBLE_EQ(ds.factor, s.factor) << s.name;
      EXPECT_DOUBLE_EQ(ds.offset, s.offset) << s.name;
      EXPECT_DOUBLE_EQ(ds.min, s.min) << s.name;
      EXPECT_DOUBLE_EQ(ds.max, s.max) << s.name;
      EXPECT_EQ(ds.unit, s.unit) << s.name;
      EXPECT_LE(s.start_bit + s.length, 8 * m.dlc) << s.name;
    }
  }
}

TEST(CanCodec, ChecksumSignalsAndLogLines) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc8SaeJ1850(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0x4B);
  CmdVel c;
  c.linear_velocity = -1.234;
  c.yaw_rate = 0.4321;
  c.ride_height = 0.55;
  c.mode = 1;
  c.counter = 9;
  const CanFrame f = EncodeCmdVel(c);
  const CmdVel d = DecodeCmdVel(f);
  EXPECT_NEAR(d.linear_velocity, -1.234, 5e-4);
  EXPECT_NEAR(d.yaw_rate, 0.4321, 5e-5);
  EXPECT_NEAR(d.ride_height, 0.55, 2.5e-3);
  EXPECT_EQ(d.mode, 1);
  EXPECT_EQ(d.counter, 9);
  EXPECT_EQ(f.data[7], Crc8SaeJ1850(f.data.data(), 7));
  // encode clamps to the range
  c.linear_velocity = 99;
  EXPECT_NEAR(DecodeCmdVel(EncodeCmdVel(c)).linear_velocity, 5.0, 1e-9);
  // candump -l lines round-trip
  CanFrame g = f;
  g.timestamp_s = 1700000000.123456;
  std::string err;
  const auto back = ParseCandumpLine(FormatCandumpLine(g, "vcan0"), &err);
  ASSERT_TRUE(back) << err;
  EXPECT_EQ(back->id, f.id);
  EXPECT_EQ(back->dlc, 8);
  EXPECT_EQ(back->data, f.data);
  EXPECT_NEAR(back->timestamp_s, g.timestamp_s, 1e-6);
  const auto e = ParseCandumpLine("(1.000000) vcan0 20000080#0000000000000000", &err);
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->error);
  for (const char* bad : {"vcan0 100#00", "(x) vcan0 100#00", "(1.0) vcan0 1000#00", "(1.0) vcan0 100#0",
                          "(1.0) vcan0 100#GG", "(1.0) vcan0 100#001122334455667788"}) {
    EXPECT_FALSE(ParseCandumpLine(bad, &err)) << bad;
    EXPECT_FALSE(err.empty());
  }
}

// ---- validation ------------------------------------------------------------

// A clean session: heartbeats at 10 Hz, arm at standstill, then CMD_VEL at
// 50 Hz taking the speed smoothly (3 s^2 - 2 s^3 over 2 s: at most
// 0.75 m/s^2 and 1.5 m/s^3) to 1 m/s.
std::vector<CanFrame> CleanSession(double seconds = 3) {
  std::vector<CanFrame> out;
  int counter = 0;
  for (int k = 0; k * 0.01 < seconds; ++k) {
    const double t = 100.0 + k * 0.01;
    if (k % 10 == 0) {
      CanFrame h = EncodeHeartbeat(0x05);
      h.timestamp_s = t;
      out.push_back(h);
    }
    if (k == 5) {
      CanFrame a = EncodeArm(ArmRequest::kArm, 0);
      a.timestamp_s = t + 0.001;
      out.push_back(a);
    }
    if (k % 2 == 1) {
      CmdVel c;
      c.mode = 1;
      c.counter = counter++;
      const double u = std::clamp((t - 100.1) / 2.0, 0.0, 1.0);
      c.linear_velocity = u * u * (3 - 2 * u);
      CanFrame f = EncodeCmdVel(c);
      f.timestamp_s = t + 0.002;
      out.push_back(f);
    }
  }
  return out;
}

ValidationReport Validate(const std::vector<CanFrame>& frames, const std::string& extra_lines = "") {
  const fs::path p = selene_test::TempPath("frames.log");
  {
    std::ofstream out(p);
    for (const CanFrame& f : frames) out << FormatCandumpLine(f, "vcan0") << "\n";
    out << extra_lines;
  }
  return ValidateCandumpLog(p, LoadValidationRules(kRules));
}

uint64_t Count(const ValidationReport& r, ValidationRule rule) { return r.counts[static_cast<int>(rule)]; }

TEST(CanValidation, ACleanLogHasNoViolations) {
  const ValidationReport r = Validate(CleanSession());
  EXPECT_GT(r.frames, 150u);
  EXPECT_EQ(r.violations, 0u) << (r.kept.empty() ? "" : r.kept[0].detail);
  EXPECT_EQ(r.decoded, r.frames);
  EXPECT_EQ(r.rejected, 0u);
}

// Each rule: the clean session with one crafted fault, which that rule and
// only that rule reports.
void ExpectOnly(ValidationRule rule, const std::function<void(std::vector<CanFrame>*)>& fault, uint64_t n = 1,
                const std::string& extra = "") {
  std::vector<CanFrame> frames = CleanSession();
  fault(&frames);
  const ValidationReport r = Validate(frames, extra);
  EXPECT_EQ(Count(r, rule), n) << RuleName(rule);
  std::string all;
  for (const Violation& v : r.kept) all += std::string(RuleName(v.rule)) + ": " + v.detail + "; ";
  EXPECT_EQ(r.violations, n) << RuleName(rule) << ": " << all;
  if (!r.kept.empty()) {
    EXPECT_EQ(r.kept[0].rule, rule) << r.kept[0].detail;
  }
}

size_t NthCmd(const std::vector<CanFrame>& f, int n) {
  for (size_t k = 0; k < f.size(); ++k)
    if (f[k].id == kCanCmdVel && n-- == 0) return k;
  return 0;
}

// A frame whose DLC says more than 8 had its text formatted from bytes
// beyond its 8 (out of bounds; found by the can_fuzz target under UBSan).
// Seen in the same code while fixing it: stamps that are not finite, or
// far apart, made the latency conversion to int64 ns undefined, and a NaN
// stamp passed the stale and future rules.
TEST(CanValidation, ImpossibleDlcsAndStampsAreFlaggedNotMisread) {
  CanFrame f = EncodeCmdVel({0.5, 0, 0, 0, 1});
  f.timestamp_s = 1.0;
  f.dlc = 49;
  const std::string text = FormatCandumpLine(f, "x");
  EXPECT_EQ(text.substr(text.find('#') + 1).size(), 16u) << text;  // the 8 bytes there are
  CommandValidator v(ValidationRules{});
  v.OnFrame(f, 1.0);
  EXPECT_EQ(v.count(ValidationRule::kDlc), 1u);

  std::string err;
  for (const char* bad : {"(nan) vcan0 100#00", "(inf) vcan0 100#00", "(-inf) vcan0 100#00", "(1e999) vcan0 100#00"}) {
    EXPECT_FALSE(ParseCandumpLine(bad, &err)) << bad;
    EXPECT_EQ(err.rfind("bad timestamp", 0), 0u) << err;
  }

  CanFrame g = EncodeHeartbeat(0x05);
  g.timestamp_s = std::nan("");
  v.OnFrame(g, 2.0);
  EXPECT_EQ(v.count(ValidationRule::kStale), 1u);
  g.timestamp_s = -1e300;  // 1e309 ns old: beyond int64
  v.OnFrame(g, 2.0);
  EXPECT_EQ(v.count(ValidationRule::kStale), 2u);
  v.OnVelocityCommand(0, 0, 0, 1.8e10, 1);  // a recording's publish time 0, log time 2^64 ns
  EXPECT_EQ(v.count(ValidationRule::kStale), 3u);

  // a log whose clock jumps to 1e300 s and back
  const ValidationReport r = Validate({}, "(1e300) vcan0 710#05\n(1.000000) vcan0 710#05\n");
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(Count(r, ValidationRule::kStale), 1u);
}

TEST(CanValidation, EachRuleCatchesItsFault) {
  ExpectOnly(ValidationRule::kErrorFrame, [](auto* f) {
    CanFrame e;
    e.error = true;
    e.id = 0x80;
    e.dlc = 8;
    e.timestamp_s = 100.5;
    f->insert(f->begin() + 40, e);
  });
  ExpectOnly(ValidationRule::kUnknownId, [](auto* f) {
    CanFrame u;
    u.id = 0x123;
    u.dlc = 2;
    u.timestamp_s = (*f)[40].timestamp_s;
    f->insert(f->begin() + 40, u);
  });
  ExpectOnly(ValidationRule::kDlc, [](auto* f) {
    CanFrame h = EncodeHeartbeat(5);
    h.dlc = 3;
    h.timestamp_s = (*f)[40].timestamp_s;
    f->insert(f->begin() + 40, h);
  });
  // a flipped bit: the checksum catches it (and the dropped frame then
  // leaves a gap in the counter and the period)
  {
    std::vector<CanFrame> frames = CleanSession();
    frames[NthCmd(frames, 50)].data[0] ^= 0x04;
    const ValidationReport r = Validate(frames);
    EXPECT_EQ(Count(r, ValidationRule::kChecksum), 1u);
    EXPECT_EQ(Count(r, ValidationRule::kCounter), 1u);
    EXPECT_EQ(Count(r, ValidationRule::kPeriod), 1u);
  }
  // 6 m/s in the raw bits, resealed: beyond the DBC's 5 m/s (the frame is
  // dropped, which leaves a gap in the period)
  {
    std::vector<CanFrame> frames = CleanSession();
    CanFrame& c = frames[NthCmd(frames, 80)];
    const CanSignal& s = FindCanSignal(*FindCanMessage(kCanCmdVel), "linear_velocity");
    SetRawSignal(c.data.data(), s.start_bit, s.length, 6000);
    c.data[7] = Crc8SaeJ1850(c.data.data(), 7);
    const ValidationReport r = Validate(frames);
    EXPECT_EQ(Count(r, ValidationRule::kRange), 1u);
    EXPECT_EQ(Count(r, ValidationRule::kPeriod), 1u);
    EXPECT_EQ(r.violations, 2u);
  }
  ExpectOnly(ValidationRule::kStale, [](auto* f) {
    CanFrame h = EncodeHeartbeat(5);
    h.timestamp_s = (*f)[100].timestamp_s - 0.5;  // late by 0.5 s
    f->insert(f->begin() + 100, h);
  });
  ExpectOnly(ValidationRule::kCounter, [](auto* f) {
    CanFrame& c = (*f)[NthCmd(*f, 60)];
    SetRawSignal(c.data.data(), 44, 4, (GetRawSignal(c.data.data(), 44, 4) + 5) & 15);
    c.data[7] = Crc8SaeJ1850(c.data.data(), 7);
  }, 2);  // the jump, and the step back into sequence
  // one 32 ms gap: the period, and the acceleration computed over the gap
  // changes faster than the jerk limit allows
  {
    std::vector<CanFrame> frames = CleanSession();
    for (size_t k = NthCmd(frames, 70); k < frames.size(); ++k) frames[k].timestamp_s += 0.012;
    const ValidationReport r = Validate(frames);
    EXPECT_EQ(Count(r, ValidationRule::kPeriod), 1u);
    EXPECT_EQ(Count(r, ValidationRule::kJerk), 1u);
    EXPECT_EQ(r.violations, 2u);
    ASSERT_FALSE(r.kept.empty());
    EXPECT_EQ(r.kept[0].rule, ValidationRule::kPeriod);
  }
  // the speed jumps by 0.1 m/s in 20 ms (5 m/s^2) and stays: one
  // acceleration violation, and the jerk of going into and out of it
  {
    std::vector<CanFrame> frames = CleanSession();
    for (size_t k = NthCmd(frames, 40); k < frames.size(); ++k) {
      if (frames[k].id != kCanCmdVel) continue;
      CmdVel c = DecodeCmdVel(frames[k]);
      const double t = frames[k].timestamp_s;
      c.linear_velocity = std::min(1.0, c.linear_velocity + 0.1);
      frames[k] = EncodeCmdVel(c);
      frames[k].timestamp_s = t;
    }
    const ValidationReport r = Validate(frames);
    EXPECT_EQ(Count(r, ValidationRule::kAcceleration), 1u);
    EXPECT_GE(Count(r, ValidationRule::kJerk), 2u);
    EXPECT_EQ(r.violations, Count(r, ValidationRule::kAcceleration) + Count(r, ValidationRule::kJerk));
    ASSERT_FALSE(r.kept.empty());
    EXPECT_EQ(r.kept[0].rule, ValidationRule::kAcceleration);
  }
  {
    // no arm frame: every moving command is refused
    std::vector<CanFrame> frames = CleanSession();
    std::erase_if(frames, [](const CanFrame& f) { return f.id == kCanArm; });
    uint64_t moving = 0;
    for (const CanFrame& f : frames) moving += f.id == kCanCmdVel && DecodeCmdVel(f).linear_velocity != 0;
    const ValidationReport r = Validate(frames);
    EXPECT_EQ(Count(r, ValidationRule::kArming), moving);
    EXPECT_EQ(r.violations, moving);
    EXPECT_GT(moving, 100u);
  }
  // heartbeats stop for good after 1.5 s: one timeout, a safe stop
  ExpectOnly(ValidationRule::kHeartbeat, [](auto* f) {
    for (size_t k = f->size(); k-- > 0;)
      if ((*f)[k].id == kCanHeartbeat && (*f)[k].timestamp_s > 101.5) f->erase(f->begin() + static_cast<long>(k));
  });
  ExpectOnly(ValidationRule::kMalformed, [](auto*) {}, 1, "(100.5) vcan0 100#00112\n");
}

TEST(CanValidation, JerkFutureAndTheSafeStop) {
  ValidationRules rules = LoadValidationRules(kRules);
  CommandValidator v(rules);
  const auto feed = [&](const CanFrame& f, double now) {
    v.Tick(now);
    v.OnFrame(f, now);
  };
  double t = 10;
  CanFrame h = EncodeHeartbeat(5);
  h.timestamp_s = t;
  feed(h, t);
  CanFrame a = EncodeArm(ArmRequest::kArm, 0);
  a.timestamp_s = t;
  feed(a, t);
  // within the acceleration limit but the acceleration flips sign at once:
  // +0.9 then -0.9 m/s^2 -> 90 m/s^3
  const double vs[] = {0, 0.018, 0.036, 0.018};
  for (int k = 0; k < 4; ++k) {
    CmdVel c;
    c.mode = 1;
    c.counter = k;
    c.linear_velocity = vs[k];
    CanFrame f = EncodeCmdVel(c);
    t += 0.02;
    f.timestamp_s = t;
    feed(f, t);
  }
  EXPECT_EQ(v.count(ValidationRule::kJerk), 1u);
  EXPECT_EQ(v.count(ValidationRule::kAcceleration), 0u);
  EXPECT_TRUE(v.command().fresh);
  EXPECT_NEAR(v.command().linear_velocity, 0.018, 1e-3);
  // a frame stamped 50 ms ahead of the application clock
  CanFrame h2 = EncodeHeartbeat(5);
  h2.timestamp_s = t + 0.05;
  feed(h2, t);
  EXPECT_EQ(v.count(ValidationRule::kFuture), 1u);
  // the heartbeat falls silent: a safe stop
  v.Tick(t + 1.0);
  EXPECT_TRUE(v.command().safe_stop);
  EXPECT_EQ(v.command().linear_velocity, 0.0);
  EXPECT_EQ(v.count(ValidationRule::kHeartbeat), 1u);
  // the emergency stop latches until a disarm
  CanFrame e = EncodeArm(ArmRequest::kEstop, 1);
  e.timestamp_s = t + 1.0;
  feed(e, t + 1.0);
  EXPECT_TRUE(v.command().estop);
}

// The flood mix is what it says it is, checked frame by frame against the
// DBC and the checksum, independently of the validator.
TEST(CanFlood, EachKindOfTheMixIsWhatItsNameSays) {
  CanFloodMix mix(true);
  std::array<int, static_cast<int>(FloodKind::kCount)> seen{};
  int last_counter = -1;
  for (int k = 0; k < 240; ++k) {
    FloodKind kind;
    const CanFrame f = mix.Next(&kind);
    ++seen[static_cast<int>(kind)];
    const bool cmd = !f.error && !f.extended && f.id == kCanCmdVel;
    const bool sealed = cmd && f.dlc == 8 && Crc8SaeJ1850(f.data.data(), 7) == f.data[7];
    const int counter = static_cast<int>((f.data[5] >> 4) & 15);
    switch (kind) {
      case FloodKind::kValid:
      case FloodKind::kBadCounter:
      case FloodKind::kOutOfRange: {
        ASSERT_TRUE(sealed) << FloodKindName(kind) << " " << FormatCandumpLine(f, "x");
        const int expected = (last_counter + (kind == FloodKind::kBadCounter ? 2 : 1)) & 15;
        if (last_counter >= 0) {
          EXPECT_EQ(counter, expected) << FloodKindName(kind) << " at " << k;
        }
        last_counter = counter;
        const CmdVel c = DecodeCmdVel(f);
        EXPECT_EQ(c.linear_velocity, 0.0);
        EXPECT_EQ(c.yaw_rate, kind == FloodKind::kOutOfRange ? 2.0 : 0.0);
        break;
      }
      case FloodKind::kWrongDlc:
        EXPECT_TRUE(cmd && f.dlc >= 1 && f.dlc <= 7) << FormatCandumpLine(f, "x");
        break;
      case FloodKind::kUnknownId:
        EXPECT_TRUE(!f.error && (f.extended || FindCanMessage(f.id) == nullptr)) << FormatCandumpLine(f, "x");
        break;
      case FloodKind::kBadChecksum:
        EXPECT_TRUE(cmd && f.dlc == 8 && Crc8SaeJ1850(f.data.data(), 7) != f.data[7]) << FormatCandumpLine(f, "x");
        break;
      case FloodKind::kErrorFrame:
        EXPECT_TRUE(f.error) << FormatCandumpLine(f, "x");
        break;
      case FloodKind::kCount:
        FAIL();
    }
  }
  // per 12 frames: 6 valid, one of each other kind
  EXPECT_EQ(seen[static_cast<int>(FloodKind::kValid)], 120);
  for (int k = 1; k < static_cast<int>(FloodKind::kCount); ++k) EXPECT_EQ(seen[k], 20) << k;
  CanFloodMix valid(false);
  for (int k = 0; k < 50; ++k) {
    FloodKind kind;
    valid.Next(&kind);
    EXPECT_EQ(kind, FloodKind::kValid);
  }
}

// The paced sender on a fake clock: every frame of the mix, in order, none
// before it is due, none later than a batch after; batches of at most 64.
TEST(CanFlood, TheSenderPacesBatchesToTheRateAndOffersRefusedFramesAgain) {
  CanFloodPlan plan;
  plan.seconds = 1;
  FakeClock clock(5'000'000'000);
  std::vector<CanFrame> taken;
  std::vector<int64_t> taken_at;
  int64_t calls = 0, short_calls = 0;
  const auto record = [&](const CanFrame* f, size_t n, size_t take) {
    ++calls;
    EXPECT_LE(n, kCanFloodMaxBatch);
    take = std::min(take, n);
    for (size_t k = 0; k < take; ++k) {
      taken.push_back(f[k]);
      taken_at.push_back(clock.NowNs());
    }
    return take;
  };
  const CanFloodResult r = SendCanFlood(plan, [&](const CanFrame* f, size_t n) {
    if (n < static_cast<size_t>(plan.min_batch)) ++short_calls;
    return record(f, n, n);
  }, &clock);
  ASSERT_EQ(r.sent, 9000);
  ASSERT_EQ(taken.size(), 9000u);
  EXPECT_EQ(r.batches, calls);
  EXPECT_EQ(r.refused, 0);
  EXPECT_LE(short_calls, 1);  // only the last may be short
  EXPECT_LE(calls, 9000 / plan.min_batch + 1);
  const double period_ns = 1e9 / plan.rate_hz;
  CanFloodMix reference(true);
  std::array<uint64_t, static_cast<int>(FloodKind::kCount)> kinds{};
  for (size_t k = 0; k < taken.size(); ++k) {
    FloodKind kind;
    const CanFrame expected = reference.Next(&kind);
    ++kinds[static_cast<int>(kind)];
    ASSERT_EQ(FormatCandumpLine(taken[k], "x"), FormatCandumpLine(expected, "x")) << k;
    const double t = static_cast<double>(taken_at[k] - 5'000'000'000);
    EXPECT_GE(t, std::floor(static_cast<double>(k) * period_ns)) << k;                    // not before it is due
    EXPECT_LE(t, static_cast<double>(k + static_cast<size_t>(plan.min_batch)) * period_ns) << k;  // nor a batch late
  }
  EXPECT_EQ(kinds, r.by_kind);
  EXPECT_NEAR(static_cast<double>(r.wall_ns), 8999 * period_ns, 1.0);

  // a bus that takes only part of each batch, and now and then nothing:
  // the same frames, in the same order, none twice, none lost
  FakeClock clock2(0);
  taken.clear();
  taken_at.clear();
  int turn = 0;
  const CanFloodResult r2 = SendCanFlood(plan, [&](const CanFrame* f, size_t n) {
    return record(f, n, ++turn % 5 == 0 ? 0 : (n + 1) / 2);
  }, &clock2);
  ASSERT_EQ(r2.sent, 9000);
  EXPECT_GT(r2.refused, 1000);
  CanFloodMix reference2(true);
  for (size_t k = 0; k < taken.size(); ++k) {
    FloodKind kind;
    ASSERT_EQ(FormatCandumpLine(taken[k], "x"), FormatCandumpLine(reference2.Next(&kind), "x")) << k;
  }

  // a bus that takes nothing: an error after a second, not a hang
  FakeClock clock3(0);
  try {
    SendCanFlood(plan, [](const CanFrame*, size_t) { return size_t{0}; }, &clock3);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("took no frame for a second (0 of 9000 sent)"), std::string::npos) << e.what();
  }
  // plans out of range name the value
  for (const auto& [bad, what] : std::vector<std::pair<CanFloodPlan, std::string>>{
           {{.rate_hz = 0}, "flood rate 0 frames/s"},
           {{.seconds = -1}, "flood duration -1 s"},
           {{.min_batch = 65}, "flood batch of 65 frames: expected 1 .. 64"},
           {{.rate_hz = 1, .seconds = 0.1}, "not a single frame"}}) {
    try {
      CheckCanFloodPlan(bad);
      ADD_FAILURE() << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
}

// Ten seconds of a saturated 1 Mbit/s bus (kCanFullBusFramesPerS, the
// frame-length arithmetic is in can_flood.h) with the stress mix, taken as
// the run loop takes it: kernel timestamps 1/9000 s apart, every 10 ms tick
// all frames that arrived since the last. Nothing crashes, and every frame
// is counted, exactly, under what it is.
TEST(CanValidation, TenSecondsOfFloodAtTheBusRateAreCountedExactly) {
  CommandValidator v(LoadValidationRules(kRules), 1000);
  CanFloodMix mix(true);
  const double rate = kCanFullBusFramesPerS, t0 = 1000.0, tick_s = 0.01;
  const auto n = static_cast<int64_t>(10 * rate);
  std::array<uint64_t, static_cast<int>(FloodKind::kCount)> sent{};
  int64_t k = 0;
  for (int tick = 1; tick <= 1000; ++tick) {
    const double now = t0 + tick * tick_s;
    for (; k < n && t0 + static_cast<double>(k) / rate <= now; ++k) {
      FloodKind kind;
      CanFrame f = mix.Next(&kind);
      f.timestamp_s = t0 + static_cast<double>(k) / rate;
      ++sent[static_cast<int>(kind)];
      v.OnFrame(f, now);
    }
    v.Tick(now);
  }
  ASSERT_EQ(k, n);
  const auto S = [&](FloodKind x) { return sent[static_cast<int>(x)]; };
  const auto C = [&](ValidationRule r) { return v.count(r); };
  EXPECT_EQ(S(FloodKind::kValid), 45000u);
  EXPECT_EQ(v.frames(), static_cast<uint64_t>(n));
  // dropped, each under its one reason
  EXPECT_EQ(C(ValidationRule::kErrorFrame), S(FloodKind::kErrorFrame));
  EXPECT_EQ(C(ValidationRule::kUnknownId), S(FloodKind::kUnknownId));
  EXPECT_EQ(C(ValidationRule::kDlc), S(FloodKind::kWrongDlc));
  EXPECT_EQ(C(ValidationRule::kChecksum), S(FloodKind::kBadChecksum));
  EXPECT_EQ(C(ValidationRule::kRange), S(FloodKind::kOutOfRange));
  EXPECT_EQ(C(ValidationRule::kStale), 0u);   // at most one tick (10 ms) old
  EXPECT_EQ(C(ValidationRule::kFuture), 0u);  // none arrives after its tick
  EXPECT_EQ(v.rejected(), S(FloodKind::kErrorFrame) + S(FloodKind::kUnknownId) + S(FloodKind::kWrongDlc) +
                              S(FloodKind::kBadChecksum) + S(FloodKind::kOutOfRange));
  // decoded and applied: valid commands and those with a counter skip; the
  // skip flagged once each; every command after the first comes 0.1..0.4
  // ms after the one before, not 20 +- 5 ms
  EXPECT_EQ(v.decoded(), S(FloodKind::kValid) + S(FloodKind::kBadCounter));
  EXPECT_EQ(v.frames(), v.decoded() + v.rejected());
  EXPECT_EQ(C(ValidationRule::kCounter), S(FloodKind::kBadCounter));
  EXPECT_EQ(C(ValidationRule::kPeriod), S(FloodKind::kValid) + S(FloodKind::kBadCounter) - 1);
  // standstill commands: no rate, no arming violation; no heartbeat ever
  // came, so none timed out (and the command is a safe stop)
  for (ValidationRule r : {ValidationRule::kAcceleration, ValidationRule::kJerk, ValidationRule::kArming,
                           ValidationRule::kHeartbeat, ValidationRule::kMalformed})
    EXPECT_EQ(C(r), 0u) << RuleName(r);
  uint64_t sum = 0;
  for (int r = 0; r < static_cast<int>(ValidationRule::kCount); ++r) sum += v.count(static_cast<ValidationRule>(r));
  EXPECT_EQ(v.total(), sum);
  EXPECT_EQ(v.violations().size(), 1000u);  // the first kept, no more
  EXPECT_TRUE(v.command().safe_stop);
  EXPECT_EQ(v.command().linear_velocity, 0.0);
  // arrival to application: at most one tick
  EXPECT_EQ(v.latency().count(), n);
  EXPECT_LE(v.latency().max(), static_cast<int64_t>(tick_s * 1e9) + 1000);
}

TEST(CanValidation, BadRuleFilesNameTheKey) {
  const fs::path p = selene_test::TempPath("rules.yaml");
  std::ofstream(p) << "validation:\n  cmd_period: 0.02\n";
  try {
    LoadValidationRules(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'validation.cmd_period'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace selene::io
