# Appendix C variant: the raw measured pressure on the pump/efficiency and
# engine-demand paths (no G1, no G2), the thesis's unfiltered optimiser.
# Use after steep_efficiency.yaml to show the oscillation the filters remove.
/**/power_optimizer:
  ros__parameters:
    filters:
      enabled: false                        # thesis Appendix C, the unfiltered variant
