# The plant fitted jointly to the thesis's facts (wheel-loader plant-fit,
# docs/model.md "The joint fit"): motor and pump displacement, line volume and
# rolling resistance, so that the machine has 20 bar on level ground and
# 250 bar climbing the 10 deg ramp at 13 km/h, 25 and 50 km/h top speeds,
# 9 km/h at stroke 0.8 and 1000 rpm, and the natural frequency of the
# thesis's own plant in the intermediate and high regions. Not the default:
# on it the thesis's gains lose the high region (simplified model, negative
# margins), the tuned gains raise a false engine-droop alarm on the 9 km/h
# ramp, and the look-ahead no longer halves the 9 km/h ramp-entry dip nor
# keeps moving on 13 deg (docs/model.md). A test keeps these values at the
# fit's (three significant figures).
# Overlay on config/iha_machine.yaml: --overlay config/fitted/plant.yaml.
/**:
  ros__parameters:
    machine:
      pump:
        displacement_cc: 65.1          # derived: wheel-loader plant-fit (sizes and rolling resistance)
      motor:
        displacement_cc: 330.0         # derived: wheel-loader plant-fit
      circuit:
        line_volume_l: 2.15            # derived: wheel-loader plant-fit
      vehicle:
        rolling_resistance: 0.0139     # derived: wheel-loader plant-fit; inside the thesis's 0.01-0.04
