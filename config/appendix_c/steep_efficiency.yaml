# Appendix C variant (overlay on config/iha_machine.yaml, see docs/control.md
# "Appendix C"): the optimiser's inverse model linearised on Table 2's 60 %
# stroke column, the stroke of a slow climb, instead of near 80 % stroke.
# Between 20 and 150 bar that column falls from 0.95 to about 0.70: 0.20 per
# 100 bar, 2.5 times the shipped slope. The efficiency path (pressure up ->
# assumed efficiency down -> stroke up -> flow up -> pressure up) is a
# positive pressure feedback whose loop gain is this slope.
#   wheel-loader simulate config/scenarios/appendix_c.yaml --overlay config/appendix_c/steep_efficiency.yaml --out …
/**/power_optimizer:
  ros__parameters:
    pump_efficiency_drop_per_100bar: 0.20   # derived: Table 2, 60 % stroke, 20-150 bar secant
