# Retuned cruise-controller gains for this project's plant (beyond the
# thesis): the thesis's Table 4 controller with Kp and Ki halved and Kd cut
# to a fifth in every region (docs/control.md "Tuned gains"). With the
# thesis's gains (the default, which reproduce the thesis's linear figures)
# the loop on the linearised plant has 4-10 dB and 18-30 deg of margin, the
# simplified model limit-cycles on the 10 deg ramp, and Kd (1.15 stroke per
# m/s^2 on km/h) passes every jerk of the measured speed to the pump: a
# direction reversal after a state loss moves the stroke command 0.14 in one
# tick, seven times what the swash plate can follow (2/s). Here 15-21 dB and
# 35-58 deg (wheel-loader analyze --overlay config/tuned/gains.yaml).
# Overlay on config/iha_machine.yaml: --overlay config/tuned/gains.yaml.
/**/cruise_controller:
  ros__parameters:
    regions:
      low:
        kp_per_mps: 0.36335            # derived: thesis Table 4 Kp x 0.5
        ti_s: 1.5269                   # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.06392                  # derived: thesis Table 4 "Td" (Kd) x 0.2
      intermediate:
        kp_per_mps: 0.431335           # derived: thesis Table 4 Kp x 0.5
        ti_s: 2.32769                  # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.050792                 # derived: thesis Table 4 "Td" (Kd) x 0.2
      high:
        kp_per_mps: 0.485              # derived: thesis Table 4 Kp x 0.5
        ti_s: 2.42528                  # derived: thesis Table 4 "Ti" (Ki) x 0.5
        td_s: 0.06192                  # derived: thesis Table 4 "Td" (Kd) x 0.2
