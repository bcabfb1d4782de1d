#include "session/pilot.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"

namespace selene::session {

Pilot::Pilot(PilotParams p) : p_(std::move(p)), rng_(p_.seed) {
  SELENE_THROW_UNLESS(p_.route.size() >= 2, "pilot: a route needs at least two points, got {}", p_.route.size());
  SELENE_THROW_UNLESS(p_.cruise_m_s > 0 && p_.max_yaw_rate_rad_s > 0 && p_.lookahead_m > 0 && p_.stick_period_s > 0 &&
                          p_.stick_steps > 0,
                      "pilot: speeds, lookahead, stick period and steps must be > 0");
}

double Pilot::Normal() {
  // Box-Muller on the engine's raw output (the standard fixes mt19937_64's
  // sequence, not std::normal_distribution's), so traces are the same everywhere
  const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

std::pair<double, double> Pilot::Command(double t, double x, double y, double yaw) {
  // a captured point: stop there for its dwell, then on to the next
  // (a point without a stop also counts once it is within the lookahead and
  // behind the rover: steering toward the next leg cuts the corner, and
  // turning back to a missed point would circle it)
  while (!done()) {
    const vehicle::Waypoint& p = p_.route[next_];
    const double d = std::hypot(p.x - x, p.y - y);
    const bool behind = std::cos(std::atan2(p.y - y, p.x - x) - yaw) < 0;
    if (!(d < p_.capture_m || (p.dwell_s <= 0 && d < p_.lookahead_m && behind))) break;
    if (p.dwell_s > 0) pause_until_s_ = t + p.dwell_s;
    ++next_;
  }
  if (t + 1e-9 < next_stick_s_) return {v_, w_};
  next_stick_s_ += p_.stick_period_s;
  if (done() || t < pause_until_s_) {
    v_ = w_ = 0;
    return {v_, w_};
  }
  // the point lookahead_m ahead: on the next leg once the current point is closer
  double tx = p_.route[next_].x, ty = p_.route[next_].y;
  const double to_point = std::hypot(tx - x, ty - y);
  const bool stop_ahead = p_.route[next_].dwell_s > 0;
  if (to_point < p_.lookahead_m && next_ + 1 < p_.route.size() && !stop_ahead) {
    const vehicle::Waypoint& a = p_.route[next_];
    const vehicle::Waypoint& b = p_.route[next_ + 1];
    const double f = std::min(1.0, (p_.lookahead_m - to_point) / std::max(1e-6, std::hypot(b.x - a.x, b.y - a.y)));
    tx = a.x + f * (b.x - a.x);
    ty = a.y + f * (b.y - a.y);
  }
  const double alpha = std::remainder(std::atan2(ty - y, tx - x) - yaw, 2 * std::numbers::pi);
  double w = 2.0 * p_.cruise_m_s * std::sin(alpha) / p_.lookahead_m + p_.noise_w_rad_s * Normal();
  double v = p_.cruise_m_s * (1.0 - 0.6 * std::min(1.0, std::abs(w) / p_.max_yaw_rate_rad_s)) + p_.noise_v_m_s * Normal();
  if (stop_ahead) v *= std::min(1.0, to_point / (2 * p_.lookahead_m));  // ease in to a stop
  if (std::abs(alpha) > 1.2) v = 0;  // facing away: turn on the spot first
  // an 8-bit stick: full deflection is 1.2 x cruise and the full yaw rate
  const auto stick = [&](double value, double full) {
    const double s = std::clamp(value / full, -1.0, 1.0);
    return std::round(s * p_.stick_steps) / p_.stick_steps * full;
  };
  v_ = stick(std::max(0.0, v), 1.2 * p_.cruise_m_s);
  w_ = stick(w, p_.max_yaw_rate_rad_s);
  return {v_, w_};
}

}  // namespace selene::session

#include <fstream>

#include <fmt/format.h>

#include "selene/runtime/log.h"

namespace selene::session {

int RecordPilotTrace(RunOptions run, const std::filesystem::path& route, const std::filesystem::path& trace,
                     PilotParams params) {
  params.route = vehicle::LoadWaypoints(route);
  Pilot pilot(params);
  struct Row {
    double t, v, w;
  };
  std::vector<Row> rows;
  rows.reserve(1 << 16);
  run.batch = true;
  run.pilot = [&](double t, const vehicle::RoverState& s) {
    const auto [v, w] = pilot.Command(t, s.position.x(), s.position.y(), s.yaw);
    rows.push_back({t, v, w});
    return std::pair{v, w};
  };
  const int code = RunScenario(run);
  std::ofstream out(trace);
  out << fmt::format(
      "# joystick-style command trace recorded by `selene pilot` (tools/cli/pilot.h): a modelled operator drove "
      "the multibody rover of {} along {} (cruise {} m/s, stick every {} s, seed {}); do not edit, re-record\n",
      run.scenario.filename().string(), route.filename().string(), params.cruise_m_s, params.stick_period_s,
      params.seed);
  out << "t_s,linear_m_s,yaw_rate_rad_s\n";
  // every digit of the commands (a replay of the multibody rover retraces the
  // path only with exactly the same commands); times to 0.1 ms, which the
  // replay matches to its ticks
  for (const Row& r : rows) out << fmt::format("{:.4f},{:.17g},{:.17g}\n", r.t, r.v, r.w);
  SELENE_THROW_UNLESS(static_cast<bool>(out), "{}: cannot write the trace", trace.string());
  log::Info("pilot: {} commands over {:.1f} s to {}{}", rows.size(), rows.empty() ? 0.0 : rows.back().t,
            trace.string(), pilot.done() ? "" : " (the route was not finished)");
  return code;
}

}  // namespace selene::session
