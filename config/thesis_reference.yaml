# Results the thesis reports, used only to print "thesis vs this project"
# beside our own figures (wheel-loader analyze, docs/control.md). Transcribed
# from N. Rashvand's MSc thesis (TUT 2012); parameters are in iha_machine.yaml.

# Section 3.3: step responses of the linearised closed loop, per gain region.
closed_loop_step:
  - {region: low, overshoot_percent: 5.87, settling_time_2pct_s: 2.28,
     poles: ["-19.1383", "-7.9196", "-1.1441+2.1175i", "-1.1441-2.1175i"],
     zeros: ["-1.2173+2.6975i", "-1.2173-2.6975i"]}
  - {region: intermediate, overshoot_percent: 6.4, settling_time_2pct_s: 1.04,
     poles: ["-14.8899+24.0406i", "-14.8899-24.0406i", "-1.4961+3.4407i", "-1.4961-3.4407i"],
     zeros: ["-1.8180+3.5823i", "-1.8180-3.5823i"]}
  - {region: high, overshoot_percent: 19.5, settling_time_2pct_s: 0.996,
     poles: ["-14.7874+37.5049i", "-14.7874-37.5049i", "-1.5376+3.2731i", "-1.5376-3.2731i"],
     zeros: ["-1.6705+3.3364i", "-1.6705-3.3364i"]}

# Section 5.2: the 10 deg, 90 m ramp.
ramp:
  closed_loop_traverse_s: 25
  open_loop_traverse_s: 29

# Fig. 41: open-loop tracking error at low speed on level ground.
flat_open_loop_tracking_error_kmh: 1.5
