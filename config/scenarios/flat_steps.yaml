# Setpoint steps on level ground through all three gain regions
# (motor speed 0-25, 25-50, 50-100 rpm = 0-6.1, 6.1-12.3, 12.3-24.5 km/h).
name: flat_steps
description: Speed setpoint steps 5 -> 9 -> 15 -> 20 -> 9 -> 3 km/h on level ground
duration_s: 90
mode: feedback_ff
setpoint:
  - {t_s: 0, speed_kmh: 5}
  - {t_s: 15, speed_kmh: 9}
  - {t_s: 30, speed_kmh: 15}
  - {t_s: 45, speed_kmh: 20}
  - {t_s: 60, speed_kmh: 9}
  - {t_s: 75, speed_kmh: 3}
