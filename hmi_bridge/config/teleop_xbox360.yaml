# Joystick to velocity command, teleop_twist_joy conventions (ROS 2
# teleop_twist_joy: enable_button, enable_turbo_button, axis_linear.x,
# scale_linear.x, scale_linear_turbo.x, axis_angular.yaw, scale_angular.yaw,
# scale_angular_turbo.yaw, require_enable_button), plus a dead zone and
# axis inversion. Axis and button numbers are evdev order: the device's
# absolute axes and keys in increasing code order (as the Linux joystick
# API, /dev/input/js*, numbers them).
#
# Xbox 360 pad (evdev): axes 0 ABS_X (left stick, left -), 1 ABS_Y (left
# stick, up -), 2 ABS_Z (left trigger), 3 ABS_RX, 4 ABS_RY, 5 ABS_RZ,
# 6 ABS_HAT0X, 7 ABS_HAT0Y; buttons 0 BTN_SOUTH (A), 1 BTN_EAST (B),
# 2 BTN_NORTH, 3 BTN_WEST, 4 BTN_TL (LB), 5 BTN_TR (RB), 6 SELECT, 7 START,
# 8 MODE, 9 THUMBL, 10 THUMBR.
enable_button: 4            # LB: the deadman, held to drive
enable_turbo_button: 5      # RB: faster
require_enable_button: true
axis_linear: {x: 1}         # left stick up/down
scale_linear: {x: 0.5}      # m/s at full deflection
scale_linear_turbo: {x: 1.0}
axis_angular: {yaw: 0}      # left stick left/right
scale_angular: {yaw: 0.4}   # rad/s
scale_angular_turbo: {yaw: 0.6}
invert: {linear: true, angular: true}   # stick up is negative on evdev; left is negative
dead_zone: 0.08             # of full deflection, after the device's own flat
