#include "selene/vehicle/navigator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"

namespace selene::vehicle {

void ValidateNavigatorParams(const NavigatorParams& p) {
  SELENE_THROW_UNLESS(p.capture_radius > 0, "navigator capture_radius {} must be positive", p.capture_radius);
  SELENE_THROW_UNLESS(p.max_speed > 0 && p.max_yaw_rate > 0, "navigator speed limits must be positive");
  SELENE_THROW_UNLESS(p.heading_gain > 0 && p.approach_gain > 0, "navigator gains must be positive");
  SELENE_THROW_UNLESS(p.slow_heading > 0 && p.slow_heading <= std::numbers::pi,
                      "navigator slow_heading {} must lie in (0, pi]", p.slow_heading);
  for (size_t k = 0; k < p.points.size(); ++k)
    SELENE_THROW_UNLESS(p.points[k].dwell_s >= 0 && std::isfinite(p.points[k].x) && std::isfinite(p.points[k].y),
                        "navigation point {} is not finite or has a negative dwell", k);
}

void StepNavigator(const NavigatorParams& p, const Pose2& pose, double dt, NavigatorState* s, NavigatorOutput* out) {
  *out = {};
  if (s->done || s->next >= p.points.size()) {
    s->done = true;
    return;
  }
  if (s->dwelling) {
    s->dwell_left -= dt;
    if (s->dwell_left > 0) return;  // a science stop: stand still
    s->dwelling = false;
    if (++s->next >= p.points.size()) {
      s->done = true;
      return;
    }
  }
  const Waypoint& w = p.points[s->next];
  const double dx = w.x - pose.x, dy = w.y - pose.y, dist = std::hypot(dx, dy);
  out->distance_to_point = dist;
  if (dist <= p.capture_radius) {
    ++s->reached;
    s->dwelling = true;
    s->dwell_left = w.dwell_s;
    return;  // stop here this step; the dwell (possibly zero) follows
  }
  double err = std::atan2(dy, dx) - pose.heading;
  err = std::remainder(err, 2 * std::numbers::pi);
  out->heading_error = err;
  out->w = std::clamp(p.heading_gain * err, -p.max_yaw_rate, p.max_yaw_rate);
  // full speed when pointing at the point, none beyond slow_heading; and
  // ease in so as to arrive, not orbit
  const double along = std::abs(err) < p.slow_heading ? std::cos(err) : 0.0;
  out->v = std::min({p.max_speed * along, p.approach_gain * dist + 0.1 * p.max_speed, p.max_speed});
  out->v = std::max(0.0, out->v);
}

}  // namespace selene::vehicle
