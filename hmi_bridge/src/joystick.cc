#include "selene/hmi/joystick.h"

#include <fcntl.h>
#include <linux/input.h>
#include <linux/joystick.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"

namespace selene::hmi {

EvemuRecording ParseEvemu(const std::filesystem::path& file) {
  std::ifstream in(file);
  SELENE_THROW_UNLESS(in.good(), "{}: cannot open the evemu recording", file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseEvemuText(ss.str(), file.string());
}

EvemuRecording ParseEvemuText(const std::string& text, const std::string& source) {
  EvemuRecording r;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  std::vector<uint8_t> key_bits;
  bool any_e = false;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    const std::string body = line.substr(0, hash);
    if (body.find_first_not_of(" \t\r") == std::string::npos) continue;
    SELENE_THROW_UNLESS(body.size() >= 2 && body[1] == ':', "{}:{}: expected 'X: ...', got '{}'", source, n, body);
    const char tag = body[0];
    std::istringstream f(body.substr(2));
    if (tag == 'N') {
      std::string name = body.substr(2);
      name.erase(0, name.find_first_not_of(' '));
      r.device.name = name;
    } else if (tag == 'B') {
      unsigned type = 0;
      f >> std::hex >> type;
      if (type == EV_KEY) {
        for (unsigned byte; f >> std::hex >> byte;) {
          SELENE_THROW_UNLESS(byte <= 0xff, "{}:{}: bitmask byte {:x} out of range", source, n, byte);
          key_bits.push_back(static_cast<uint8_t>(byte));
        }
      }
    } else if (tag == 'A') {
      AbsAxis a;
      unsigned code = 0;
      int res = 0;
      f >> std::hex >> code >> std::dec >> a.min >> a.max >> a.fuzz >> a.flat >> res;
      SELENE_THROW_UNLESS(!f.fail() && code <= ABS_MAX && a.max > a.min, "{}:{}: bad absolute axis line '{}'", source, n,
                          body);
      a.code = static_cast<uint16_t>(code);
      r.device.axes.push_back(a);
    } else if (tag == 'E') {
      InputEvent e;
      std::string t;
      unsigned type = 0, code = 0;
      f >> t >> std::hex >> type >> code >> std::dec >> e.value;
      SELENE_THROW_UNLESS(!f.fail() && type <= EV_MAX && code <= KEY_MAX, "{}:{}: bad event line '{}'", source, n, body);
      try {
        size_t used = 0;
        e.t_s = std::stod(t, &used);
        SELENE_THROW_UNLESS(used == t.size(), "{}:{}: bad timestamp '{}'", source, n, t);
      } catch (const std::logic_error&) {
        throw Error(fmt::format("{}:{}: bad timestamp '{}'", source, n, t));
      }
      SELENE_THROW_UNLESS(r.events.empty() || e.t_s >= r.events.back().t_s, "{}:{}: timestamp {} goes back in time",
                          source, n, t);
      e.type = static_cast<uint16_t>(type);
      e.code = static_cast<uint16_t>(code);
      r.events.push_back(e);
      any_e = true;
    } else if (tag != 'I' && tag != 'P' && tag != 'S') {
      throw Error(fmt::format("{}:{}: unknown evemu line '{}'", source, n, body));
    }
  }
  SELENE_THROW_UNLESS(any_e, "{}: no events (E: lines) in the recording", source);
  for (size_t byte = 0; byte < key_bits.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit)
      if (key_bits[byte] & (1u << bit)) r.device.buttons.push_back(static_cast<uint16_t>(byte * 8 + bit));
  std::sort(r.device.axes.begin(), r.device.axes.end(), [](const AbsAxis& a, const AbsAxis& b) { return a.code < b.code; });
  return r;
}

EvdevJoystick::EvdevJoystick(JoyDevice d) : device_(std::move(d)) {
  for (size_t k = 0; k < device_.axes.size(); ++k) axis_index_[device_.axes[k].code] = k;
  for (size_t k = 0; k < device_.buttons.size(); ++k) button_index_[device_.buttons[k]] = k;
  pending_.axes.assign(device_.axes.size(), 0.0);
  pending_.buttons.assign(device_.buttons.size(), 0);
  // triggers and other one-sided axes rest at their minimum
  for (size_t k = 0; k < device_.axes.size(); ++k)
    if (device_.axes[k].min == 0) pending_.axes[k] = -1.0;
  state_ = pending_;
}

bool EvdevJoystick::OnEvent(const InputEvent& ev) {
  if (ev.type == EV_SYN) {
    if (ev.code == SYN_DROPPED) {
      // the kernel lost events: ignore everything up to the next report
      dropping_ = true;
      ++state_.dropped_reports;
      return false;
    }
    if (ev.code == SYN_REPORT) {
      if (dropping_) {
        dropping_ = false;  // the next report starts clean (values may be stale until each axis moves)
        return false;
      }
      const int64_t reports = state_.reports + 1, dropped = state_.dropped_reports;
      state_ = pending_;
      state_.t_s = ev.t_s;
      state_.reports = reports;
      state_.dropped_reports = dropped;
      return true;
    }
    return false;
  }
  if (dropping_) return false;
  if (ev.type == EV_ABS) {
    auto it = axis_index_.find(ev.code);
    if (it == axis_index_.end()) {
      ++unknown_;
      return false;
    }
    const AbsAxis& a = device_.axes[it->second];
    const double centre = 0.5 * (static_cast<double>(a.min) + a.max), half = 0.5 * (static_cast<double>(a.max) - a.min);
    double x = (ev.value - centre) / half;
    if (a.min != 0 && std::abs(ev.value - centre) <= a.flat) x = 0.0;  // the device's flat region
    pending_.axes[it->second] = std::clamp(x, -1.0, 1.0);
  } else if (ev.type == EV_KEY) {
    auto it = button_index_.find(ev.code);
    if (it == button_index_.end()) {
      ++unknown_;
      return false;
    }
    pending_.buttons[it->second] = ev.value != 0;
  }
  return false;
}

namespace {

bool TestBit(const std::vector<uint8_t>& bits, unsigned k) { return k / 8 < bits.size() && (bits[k / 8] >> (k % 8)) & 1; }

}  // namespace

JoystickDevice::JoystickDevice(const std::filesystem::path& path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  SELENE_THROW_UNLESS(fd_ >= 0, "{}: cannot open the joystick: {}", path.string(), std::strerror(errno));
  const std::string name = path.filename().string();
  js_ = name.rfind("js", 0) == 0;
  char label[128] = {};
  if (js_) {
    uint8_t axes = 0, buttons = 0;
    if (ioctl(fd_, JSIOCGAXES, &axes) < 0 || ioctl(fd_, JSIOCGBUTTONS, &buttons) < 0) {
      ::close(fd_);
      throw Error(fmt::format("{}: not a joystick (JSIOCGAXES failed: {})", path.string(), std::strerror(errno)));
    }
    ioctl(fd_, JSIOCGNAME(sizeof label), label);
    js_device_.name = label;
    js_state_.axes.assign(axes, 0.0);
    js_state_.buttons.assign(buttons, 0);
    return;
  }
  std::vector<uint8_t> abs_bits((ABS_MAX + 8) / 8), key_bits((KEY_MAX + 8) / 8);
  if (ioctl(fd_, EVIOCGBIT(EV_ABS, abs_bits.size()), abs_bits.data()) < 0 ||
      ioctl(fd_, EVIOCGBIT(EV_KEY, key_bits.size()), key_bits.data()) < 0) {
    ::close(fd_);
    throw Error(fmt::format("{}: not an evdev device (EVIOCGBIT failed: {})", path.string(), std::strerror(errno)));
  }
  JoyDevice d;
  ioctl(fd_, EVIOCGNAME(sizeof label), label);
  d.name = label;
  for (unsigned c = 0; c <= ABS_MAX; ++c) {
    if (!TestBit(abs_bits, c)) continue;
    input_absinfo info{};
    if (ioctl(fd_, EVIOCGABS(c), &info) < 0) continue;
    d.axes.push_back({static_cast<uint16_t>(c), info.minimum, info.maximum, info.fuzz, info.flat});
  }
  for (unsigned c = BTN_MISC; c <= KEY_MAX; ++c)
    if (TestBit(key_bits, c)) d.buttons.push_back(static_cast<uint16_t>(c));
  if (d.axes.empty() && d.buttons.empty()) {
    ::close(fd_);
    throw Error(fmt::format("{}: an input device without joystick axes or buttons", path.string()));
  }
  evdev_ = std::make_unique<EvdevJoystick>(std::move(d));
}

JoystickDevice::JoystickDevice(int fd, JoyDevice device)
    : fd_(fd), evdev_(std::make_unique<EvdevJoystick>(std::move(device))) {}

JoystickDevice::~JoystickDevice() {
  if (fd_ >= 0) ::close(fd_);
}

const JoyState& JoystickDevice::state() const { return js_ ? js_state_ : evdev_->state(); }
const JoyDevice& JoystickDevice::device() const { return js_ ? js_device_ : evdev_->device(); }

bool JoystickDevice::Poll() {
  bool changed = false;
  if (js_) {
    js_event e[64];
    for (;;) {
      const ssize_t n = ::read(fd_, e, sizeof e);
      if (n <= 0) break;
      for (ssize_t k = 0; k < n / static_cast<ssize_t>(sizeof(js_event)); ++k) {
        const uint8_t type = e[k].type & ~JS_EVENT_INIT;
        if (type == JS_EVENT_AXIS && e[k].number < js_state_.axes.size()) {
          js_state_.axes[e[k].number] = std::clamp(e[k].value / 32767.0, -1.0, 1.0);
        } else if (type == JS_EVENT_BUTTON && e[k].number < js_state_.buttons.size()) {
          js_state_.buttons[e[k].number] = e[k].value != 0;
        }
        js_state_.t_s = e[k].time * 1e-3;
        ++js_state_.reports;
        changed = true;
      }
    }
    return changed;
  }
  input_event e[64];
  for (;;) {
    const ssize_t n = ::read(fd_, e, sizeof e);
    if (n <= 0) break;
    for (ssize_t k = 0; k < n / static_cast<ssize_t>(sizeof(input_event)); ++k) {
      InputEvent ev;
      ev.t_s = static_cast<double>(e[k].input_event_sec) + 1e-6 * static_cast<double>(e[k].input_event_usec);
      ev.type = e[k].type;
      ev.code = e[k].code;
      ev.value = e[k].value;
      changed |= evdev_->OnEvent(ev);
    }
  }
  return changed;
}

std::filesystem::path DefaultTeleopFile() { return DataFile("hmi_bridge/config/teleop_xbox360.yaml"); }

TeleopParams LoadTeleop(const std::filesystem::path& file) {
  YAML::Node y;
  try {
    y = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}: {}", file.string(), e.what()));
  }
  SELENE_THROW_UNLESS(y.IsMap(), "{}: expected a mapping of teleop keys", file.string());
  static const char* kKnown[] = {"enable_button", "enable_turbo_button", "require_enable_button", "axis_linear",
                                 "scale_linear", "scale_linear_turbo", "axis_angular", "scale_angular",
                                 "scale_angular_turbo", "invert", "dead_zone"};
  for (const auto& kv : y) {
    const std::string k = kv.first.as<std::string>();
    SELENE_THROW_UNLESS(std::find(std::begin(kKnown), std::end(kKnown), k) != std::end(kKnown),
                        "{}:{}: unknown teleop key '{}'", file.string(), kv.first.Mark().line + 1, k);
  }
  TeleopParams p;
  auto get = [&](const YAML::Node& n, const std::string& what, auto* out) {
    if (!n) return;
    try {
      *out = n.as<std::remove_pointer_t<decltype(out)>>();
    } catch (const YAML::Exception&) {
      throw Error(fmt::format("{}:{}: key '{}' has a value of the wrong type", file.string(), n.Mark().line + 1, what));
    }
  };
  get(y["enable_button"], "enable_button", &p.enable_button);
  get(y["enable_turbo_button"], "enable_turbo_button", &p.enable_turbo_button);
  get(y["require_enable_button"], "require_enable_button", &p.require_enable_button);
  if (y["axis_linear"]) get(y["axis_linear"]["x"], "axis_linear.x", &p.axis_linear);
  if (y["scale_linear"]) get(y["scale_linear"]["x"], "scale_linear.x", &p.scale_linear);
  if (y["scale_linear_turbo"]) get(y["scale_linear_turbo"]["x"], "scale_linear_turbo.x", &p.scale_linear_turbo);
  if (y["axis_angular"]) get(y["axis_angular"]["yaw"], "axis_angular.yaw", &p.axis_angular);
  if (y["scale_angular"]) get(y["scale_angular"]["yaw"], "scale_angular.yaw", &p.scale_angular);
  if (y["scale_angular_turbo"]) get(y["scale_angular_turbo"]["yaw"], "scale_angular_turbo.yaw", &p.scale_angular_turbo);
  if (y["invert"]) {
    get(y["invert"]["linear"], "invert.linear", &p.invert_linear);
    get(y["invert"]["angular"], "invert.angular", &p.invert_angular);
  }
  get(y["dead_zone"], "dead_zone", &p.dead_zone);
  SELENE_THROW_UNLESS(p.dead_zone >= 0 && p.dead_zone < 1, "{}: dead_zone {} must lie in [0, 1)", file.string(),
                      p.dead_zone);
  SELENE_THROW_UNLESS(p.axis_linear >= 0 && p.axis_angular >= 0 && p.enable_button >= 0,
                      "{}: axis and button numbers must be >= 0", file.string());
  return p;
}

TeleopCommand Teleop(const TeleopParams& p, const JoyState& s) {
  auto button = [&](int b) { return b >= 0 && b < static_cast<int>(s.buttons.size()) && s.buttons[b] != 0; };
  auto axis = [&](int a) {
    if (a < 0 || a >= static_cast<int>(s.axes.size())) return 0.0;
    const double x = s.axes[a], m = std::abs(x);
    if (m <= p.dead_zone) return 0.0;
    return std::copysign((m - p.dead_zone) / (1 - p.dead_zone), x);  // full deflection stays full
  };
  TeleopCommand c;
  c.enabled = !p.require_enable_button || button(p.enable_button);
  c.turbo = button(p.enable_turbo_button);
  if (!c.enabled && !c.turbo) return c;
  if (!c.enabled && c.turbo) c.enabled = true;  // teleop_twist_joy: the turbo button also enables
  const double lin = axis(p.axis_linear) * (p.invert_linear ? -1 : 1);
  const double ang = axis(p.axis_angular) * (p.invert_angular ? -1 : 1);
  c.v = lin * (c.turbo ? p.scale_linear_turbo : p.scale_linear);
  c.w = ang * (c.turbo ? p.scale_angular_turbo : p.scale_angular);
  return c;
}

}  // namespace selene::hmi
