# Thesis static test 1 (fig. 36): engine held at 1200 rpm, pump stroke
# stepped from 0 to 100 % on smooth level ground. Steady speed should be
# almost linear in stroke.
name: static_rpm_1200
description: Engine at 1200 rpm, pump stroke stepped 0 -> 100 % in 10 % steps, level ground
duration_s: 88
commands:
  engine_rpm: [{t_s: 0, value: 1200}]
  stroke_percent:
    - {t_s: 0, value: 0}
    - {t_s: 8, value: 10}
    - {t_s: 16, value: 20}
    - {t_s: 24, value: 30}
    - {t_s: 32, value: 40}
    - {t_s: 40, value: 50}
    - {t_s: 48, value: 60}
    - {t_s: 56, value: 70}
    - {t_s: 64, value: 80}
    - {t_s: 72, value: 90}
    - {t_s: 80, value: 100}
