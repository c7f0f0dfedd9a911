# Fuel-aware power management (beyond the thesis): the optimiser picks, from
# the lowest-rpm choice up, the engine speed with the least fuel rate on
# machine.engine.bsfc. Overlay on config/iha_machine.yaml (docs/control.md).
/**/power_optimizer:
  ros__parameters:
    strategy: min_fuel                 # against the default lowest_rpm
