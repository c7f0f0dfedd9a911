# The interop suite's world: a short level run-up, then a long 6 deg climb,
# so the IMU check sees both grades. The speed comes from /cmd_vel (the
# suite's `ros2 topic pub`); the setpoint below is only what the plant's
# recorded samples carry.
name: interop_slope
description: Level run-up of 6 m, then a 6 deg climb; speed from /cmd_vel
duration_s: 120
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 6, slope_deg: 0}
    - {name: climb, length_m: 400, slope_deg: 6}
setpoint:
  - {t_s: 0, speed_kmh: 9}
