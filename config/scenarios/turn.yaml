# Articulated-frame steering (thesis 2.25-2.33, 4.1-4.5): a constant 30 deg
# articulation on level ground. The outer wheels run on larger radii, so
# they turn faster and take more of the shared flow.
name: turn
description: Fixed 1500 rpm / 50 % stroke with a constant 30 deg articulation (left turn), level ground
duration_s: 30
model: elaborated
articulation_deg: [{t_s: 0, value: 30}]
commands:
  engine_rpm: [{t_s: 0, value: 1500}]
  stroke_percent: [{t_s: 0, value: 50}]
