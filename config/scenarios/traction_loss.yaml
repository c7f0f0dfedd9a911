# The parallel-motor weakness (thesis 2.34-2.38): all four motors share one
# pressure, so a wheel that loses grip takes the flow. Climbing a 5 deg
# grade with fixed commands, the front-left wheel reaches an icy patch:
# it spins up, the pressure collapses and the machine stalls.
name: traction_loss
description: Fixed 1500 rpm / 60 % stroke up a 5 deg grade; front-left wheel on ice (mu 0.05) from 30 m
duration_s: 40
model: elaborated
terrain:
  friction: 0.8
  segments:
    - {name: approach, length_m: 10, slope_deg: 0}
    - {name: grade, length_m: 200, slope_deg: 5}
friction_patches:
  - {wheel: front_left, from_m: 30, to_m: 1000, friction: 0.05}
commands:
  engine_rpm: [{t_s: 0, value: 1500}]
  stroke_percent: [{t_s: 0, value: 60}]
