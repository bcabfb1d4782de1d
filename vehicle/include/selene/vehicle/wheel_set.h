// Per-wheel data of a rover with any number of wheels up to kMaxWheels:
// fixed-capacity arrays, so that a rover's state stays plain data (copied
// and restored without allocating). Wheels are numbered axle by axle from
// the front, left before right: wheel k sits on axle k / 2, on the left
// (y > 0) when k is even.
#pragma once

#include <array>

namespace selene::vehicle {

inline constexpr int kMaxWheels = 8;  // four axles

template <class T>
using PerWheel = std::array<T, kMaxWheels>;

}  // namespace selene::vehicle
