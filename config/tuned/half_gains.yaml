# Retuned cruise-controller gains for this project's plant (beyond the
# thesis): the thesis's Table 4 controller scaled by one half in every region,
# so C(s) keeps the thesis's zeros (docs/control.md "Tuned gains"). With the
# thesis's gains (the default, which reproduce the thesis's linear figures)
# the simplified model limit-cycles on the 10 deg ramp (182-305 bar at
# 13 km/h) and the loop on the linearised plant has 4-10 dB and 17-30 deg of
# margin; with these 10-16 dB and 51-58 deg (wheel-loader analyze --overlay).
# Overlay on config/iha_machine.yaml: --overlay config/tuned/half_gains.yaml.
cruise_controller:
  ros__parameters:
    regions:
      low:
        kp_per_mps: 0.36335            # derived: thesis Table 4 Kp x 0.5
        ti_s: 1.5269                  # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.1598                  # derived: thesis Table 4 "Td" (Kd) x 0.5
      intermediate:
        kp_per_mps: 0.431335            # derived: thesis Table 4 Kp x 0.5
        ti_s: 2.32769                  # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.12698                  # derived: thesis Table 4 "Td" (Kd) x 0.5
      high:
        kp_per_mps: 0.485            # derived: thesis Table 4 Kp x 0.5
        ti_s: 2.42528                  # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.1548                  # derived: thesis Table 4 "Td" (Kd) x 0.5
