// Joystick input and the teleop mapping (velocity mode).
//
// Devices: the Linux evdev interface (/dev/input/event*: struct input_event,
// absolute axes with their min/max/flat from EVIOCGABS) and the joystick
// API (/dev/input/js*: struct js_event, axes already scaled to +-32767).
// Both feed one JoyState: axes in [-1, 1] (the device's flat region reads
// 0), buttons 0/1, numbered in increasing evdev code order -- the order the
// joystick API uses, so a mapping file works with either.
//
// Recordings: evemu text (evemu-record; the "A:" lines give each absolute
// axis' range, "E:" lines the events) parses into the same input events, so
// a recorded session replays through the evdev path.
//
// Mapping (teleop_twist_joy conventions): while the enable button is held
// (or always, when not required) the command is axis x scale, the turbo
// button switching to the turbo scales; a dead zone is removed and the rest
// rescaled to keep full deflection at full scale; releasing the deadman
// gives a zero command at once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace selene::hmi {

struct InputEvent {
  double t_s = 0;  // the event's timestamp
  uint16_t type = 0, code = 0;
  int32_t value = 0;
};

struct AbsAxis {
  uint16_t code = 0;
  int32_t min = -32768, max = 32767, fuzz = 0, flat = 0;
};

struct JoyDevice {
  std::string name;
  std::vector<AbsAxis> axes;     // in increasing code order
  std::vector<uint16_t> buttons;  // key codes, increasing
};

// An evemu recording. Throws selene::Error naming the file and line of
// anything malformed.
struct EvemuRecording {
  JoyDevice device;
  std::vector<InputEvent> events;
};
EvemuRecording ParseEvemu(const std::filesystem::path& file);
EvemuRecording ParseEvemuText(const std::string& text, const std::string& source = "evemu");

struct JoyState {
  std::vector<double> axes;   // [-1, 1]
  std::vector<int> buttons;   // 0/1
  double t_s = 0;             // of the last complete report (SYN_REPORT)
  int64_t reports = 0;
  int64_t dropped_reports = 0;  // SYN_DROPPED: the kernel's buffer overran
};

// Builds JoyState from evdev events; a state is complete at SYN_REPORT.
class EvdevJoystick {
 public:
  explicit EvdevJoystick(JoyDevice device);
  // Returns true when ev completed a report (the state is new).
  bool OnEvent(const InputEvent& ev);
  const JoyState& state() const { return state_; }
  const JoyDevice& device() const { return device_; }
  int64_t unknown_codes() const { return unknown_; }

 private:
  JoyDevice device_;
  std::map<uint16_t, size_t> axis_index_, button_index_;
  JoyState pending_, state_;
  bool dropping_ = false;
  int64_t unknown_ = 0;
};

// A live device: evdev (/dev/input/event*) or the joystick API
// (/dev/input/js*), opened non-blocking. Poll() reads what is there.
class JoystickDevice {
 public:
  // Throws selene::Error naming the path when it cannot be opened or is
  // not a joystick.
  explicit JoystickDevice(const std::filesystem::path& path);
  // Adopts an open file descriptor carrying struct input_event records
  // (evdev path) for a known device layout, e.g. a pipe in a test.
  JoystickDevice(int fd, JoyDevice device);
  ~JoystickDevice();
  JoystickDevice(const JoystickDevice&) = delete;
  JoystickDevice& operator=(const JoystickDevice&) = delete;
  // Reads every pending event; true when the state changed.
  bool Poll();
  const JoyState& state() const;
  const JoyDevice& device() const;
  bool is_js() const { return js_; }

 private:
  int fd_ = -1;
  bool js_ = false;
  std::unique_ptr<EvdevJoystick> evdev_;
  JoyState js_state_;
  JoyDevice js_device_;
};

struct TeleopParams {
  int enable_button = 0;
  int enable_turbo_button = -1;  // -1: none
  bool require_enable_button = true;
  int axis_linear = 1, axis_angular = 0;
  double scale_linear = 0.5, scale_linear_turbo = 1.0;
  double scale_angular = 0.5, scale_angular_turbo = 1.0;
  bool invert_linear = false, invert_angular = false;
  double dead_zone = 0.05;
};

// Reads a mapping file (hmi_bridge/config/teleop_xbox360.yaml is the
// default). Throws selene::Error naming the file, key and bad value.
TeleopParams LoadTeleop(const std::filesystem::path& file);
std::filesystem::path DefaultTeleopFile();

struct TeleopCommand {
  double v = 0, w = 0;
  bool enabled = false, turbo = false;
};
// An axis or button beyond the state's reads as 0.
TeleopCommand Teleop(const TeleopParams& p, const JoyState& s);

}  // namespace selene::hmi
