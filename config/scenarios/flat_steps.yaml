# Setpoint steps on level ground through all three gain regions
# (motor speed 0-25, 25-50, 50-100 rpm = 0-6.1, 6.1-12.3, 12.3-24.5 km/h).
# Each setpoint holds 20 s: with the thesis's integral times (3-5 s) the
# loop needs 10-13 s to settle within 2 %, and the summary's steady window
# is the last 5 s of each phase.
name: flat_steps
description: Speed setpoint steps 5 -> 9 -> 15 -> 20 -> 9 -> 3 km/h on level ground, 20 s each
duration_s: 120
mode: feedback_ff
setpoint:
  - {t_s: 0, speed_kmh: 5}
  - {t_s: 20, speed_kmh: 9}
  - {t_s: 40, speed_kmh: 15}
  - {t_s: 60, speed_kmh: 20}
  - {t_s: 80, speed_kmh: 9}
  - {t_s: 100, speed_kmh: 3}
