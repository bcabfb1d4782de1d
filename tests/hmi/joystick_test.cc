// Joystick input: the evemu recording of a real Xbox 360 pad replayed
// through the evdev path, and the teleop mapping.
#include <gtest/gtest.h>

#include <linux/input.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "selene/hmi/joystick.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::hmi {
namespace {

std::string Recording() { return selene_test::DataFile("joystick/MadCatz_Wired_Xbox360_Controller.evemu").string(); }

TEST(Evemu, ParsesTheRecordedPad) {
  const EvemuRecording r = ParseEvemu(Recording());
  EXPECT_EQ(r.device.name, "Mad Catz Wired Xbox 360 Controller");
  ASSERT_EQ(r.device.axes.size(), 8u);  // X Y Z RX RY RZ HAT0X HAT0Y
  EXPECT_EQ(r.device.axes[0].min, -32768);
  EXPECT_EQ(r.device.axes[0].flat, 128);
  EXPECT_EQ(r.device.axes[2].max, 255);  // a trigger
  EXPECT_EQ(r.device.axes[7].code, ABS_HAT0Y);
  ASSERT_EQ(r.device.buttons.size(), 11u);
  EXPECT_EQ(r.device.buttons[0], BTN_SOUTH);
  EXPECT_EQ(r.device.buttons[4], BTN_TL);
  EXPECT_EQ(r.events.size(), 500u);
  EXPECT_NEAR(r.events.back().t_s, 3.484125, 1e-9);
}

TEST(Evemu, MalformedLinesNameTheLine) {
  try {
    ParseEvemuText("N: pad\nA: 00 -10 10 0 0 0\nE: 0.1 0003 0000 5\nE: 0.2 zz\n", "rec.evemu");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rec.evemu:4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseEvemuText("N: pad\nE: 0.5 0003 0000 5\nE: 0.1 0003 0000 5\n"), Error);  // back in time
  EXPECT_THROW(ParseEvemuText("N: pad\n"), Error);                                        // no events
}

// The recording's events as struct input_event through a pipe into the
// live-device reader: the same states as feeding them directly, and the
// pad's one button press (B) and D-pad press seen.
TEST(Evdev, RecordingReplaysThroughTheDevicePath) {
  const EvemuRecording r = ParseEvemu(Recording());
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  std::vector<input_event> raw;
  for (const InputEvent& e : r.events) {
    input_event ie{};
    ie.input_event_sec = static_cast<long>(e.t_s);
    ie.input_event_usec = static_cast<long>(std::llround((e.t_s - static_cast<double>(ie.input_event_sec)) * 1e6));
    ie.type = e.type;
    ie.code = e.code;
    ie.value = e.value;
    raw.push_back(ie);
  }
  ASSERT_EQ(write(fds[1], raw.data(), raw.size() * sizeof(input_event)),
            static_cast<ssize_t>(raw.size() * sizeof(input_event)));
  close(fds[1]);
  JoystickDevice dev(fds[0], r.device);
  EXPECT_TRUE(dev.Poll());
  EvdevJoystick direct(r.device);
  bool b_pressed = false, hat_moved = false;
  TeleopParams map = LoadTeleop(DefaultTeleopFile());
  TeleopParams on_b = map;
  on_b.enable_button = 1;  // B as the deadman
  int enabled_reports = 0, moving_reports = 0;
  for (const InputEvent& e : r.events) {
    if (!direct.OnEvent(e)) continue;
    const JoyState& s = direct.state();
    b_pressed |= s.buttons[1] == 1;
    hat_moved |= std::abs(s.axes[7]) == 1.0;
    // LB is never held in this recording: the default mapping never drives
    const TeleopCommand c = Teleop(map, s);
    EXPECT_FALSE(c.enabled);
    EXPECT_EQ(c.v, 0.0);
    const TeleopCommand cb = Teleop(on_b, s);
    enabled_reports += cb.enabled;
    moving_reports += cb.v != 0 || cb.w != 0;
  }
  EXPECT_TRUE(b_pressed);
  EXPECT_TRUE(hat_moved);
  EXPECT_GT(enabled_reports, 0);
  EXPECT_EQ(moving_reports, 0);  // the sticks rest inside the dead zone while B is held
  EXPECT_EQ(dev.state().reports, direct.state().reports);
  EXPECT_EQ(dev.state().axes, direct.state().axes);
  EXPECT_EQ(dev.state().buttons, direct.state().buttons);
  EXPECT_NEAR(dev.state().t_s, direct.state().t_s, 1e-6);
  EXPECT_EQ(direct.unknown_codes(), 0);
}

TEST(Evdev, DroppedEventsDiscardTheBrokenReport) {
  JoyDevice d;
  d.axes = {{ABS_X, -100, 100, 0, 0}};
  EvdevJoystick j(d);
  EXPECT_FALSE(j.OnEvent({0.0, EV_ABS, ABS_X, 50}));
  EXPECT_TRUE(j.OnEvent({0.0, EV_SYN, SYN_REPORT, 0}));
  EXPECT_DOUBLE_EQ(j.state().axes[0], 0.5);
  j.OnEvent({0.1, EV_ABS, ABS_X, -100});
  j.OnEvent({0.1, EV_SYN, SYN_DROPPED, 0});
  j.OnEvent({0.1, EV_ABS, ABS_X, 100});
  EXPECT_FALSE(j.OnEvent({0.1, EV_SYN, SYN_REPORT, 0}));  // the report after a drop is discarded
  EXPECT_DOUBLE_EQ(j.state().axes[0], 0.5);
  EXPECT_EQ(j.state().dropped_reports, 1);
  j.OnEvent({0.2, EV_ABS, ABS_X, 100});
  EXPECT_TRUE(j.OnEvent({0.2, EV_SYN, SYN_REPORT, 0}));
  EXPECT_DOUBLE_EQ(j.state().axes[0], 1.0);
}

TEST(Teleop, DeadmanDeadZoneTurboAndInversion) {
  TeleopParams p;
  p.enable_button = 0;
  p.enable_turbo_button = 1;
  p.axis_linear = 1;
  p.axis_angular = 0;
  p.scale_linear = 0.5;
  p.scale_linear_turbo = 1.0;
  p.scale_angular = 0.4;
  p.invert_linear = true;
  p.dead_zone = 0.1;
  JoyState s;
  s.axes = {0.0, -1.0};  // stick fully up (negative on evdev)
  s.buttons = {0, 0};
  EXPECT_EQ(Teleop(p, s).v, 0.0);  // deadman released
  s.buttons = {1, 0};
  EXPECT_DOUBLE_EQ(Teleop(p, s).v, 0.5);
  s.buttons = {1, 1};
  EXPECT_DOUBLE_EQ(Teleop(p, s).v, 1.0);
  s.buttons = {1, 0};
  s.axes = {0.05, -0.55};  // inside the dead zone sideways; half way past it forward
  const TeleopCommand c = Teleop(p, s);
  EXPECT_DOUBLE_EQ(c.w, 0.0);
  EXPECT_NEAR(c.v, 0.5 * 0.5, 1e-12);
  p.require_enable_button = false;
  s.buttons = {0, 0};
  EXPECT_NEAR(Teleop(p, s).v, 0.25, 1e-12);
}

TEST(Teleop, BadMappingFilesAreClearErrors) {
  const auto dir = std::filesystem::temp_directory_path() / ("selene_teleop_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  auto load_error = [&](const std::string& text) {
    std::ofstream(dir / "t.yaml") << text;
    try {
      LoadTeleop(dir / "t.yaml");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(load_error("enable_button: 4\nscale_linaer: {x: 1}\n").find(":2: unknown teleop key 'scale_linaer'"),
            std::string::npos);
  EXPECT_NE(load_error("enable_button: four\n").find("wrong type"), std::string::npos);
  EXPECT_NE(load_error("dead_zone: 1.5\n").find("dead_zone 1.5"), std::string::npos);
  EXPECT_NE(load_error("{{{").find("t.yaml"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace selene::hmi
