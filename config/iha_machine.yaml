# Parameters of the IHA wheel loader drive, in ROS 2 parameter-file form.
#
# One entry per fact. Every value states its unit (in the key name) and its
# source in a comment:
#   thesis  - stated in N. Rashvand, "Modelling & cruise control of a mobile
#             machine with hydrostatic power transmission", MSc thesis, TUT 2012
#   derived - computed from thesis facts; the calculation is in docs/model.md
#   assumed - typical for the machine class; the reason is given
#
# Units at this edge: bar, rpm, km/h, deg, cm3/rev, L, L/min; everything is
# converted to SI once, when loaded. Tables are flattened row-major (ROS 2
# parameters are scalars or 1-D arrays), rows first axis, columns second.
#
# `/**` holds the machine itself, shared by every node; each node section
# holds that node's own settings, `/**/<node>` so that it applies in any
# namespace (`launch --namespace /loader1`, `-r __ns:=/loader1`).

/**:
  ros__parameters:
    use_sim_time: false                # ROS 2 convention: true takes stamps and timers from /clock (rosgraph_msgs/Clock, published by plant_sim) instead of the system clock
    lockstep: false                    # assumed: false runs on the wall clock; true (launch --lockstep) makes plant_sim advance /clock one control period only after the command for the current one has arrived, as fast as the machine allows
    lockstep_operator: scenario        # assumed: in lockstep, the operator's setpoint is the scenario's profile (scenario) or the /cmd_vel whose DDS source timestamp is the state's time (cmd_vel: launch --lockstep --cmd-vel-bag replays a bag so)
    parameter_service_mapping: cyclone  # assumed: cyclone (request header in the payload, as rmw_cyclonedds_cpp) | enhanced (header in inline QoS, as rmw_fastrtps_cpp); how ros2 param reaches the node's parameter services
    foreign_publishers: refuse         # assumed: refuse | warn; a second writer of an input the node has locked onto (/joint_states, /odom, /imu, a command topic, the followed node's /parameter_events) is an ERROR naming its GUID and its samples are refused (warn: a WARN, samples taken); docs/safety.md
    stamp_ahead_s: 1.0                 # assumed: a state stamped more than 1 s ahead of the stream's newest is refused (the plant's stamps go one control period at a time, also after a stall)
    stamp_back_s: 1.0                  # assumed: a state stamped more than 1 s back is refused; after 50 in a row the new timeline is taken (a restarted plant starts again at 0)
    machine:
      engine:
        speed_min_rpm: 1000.0          # thesis: governed range 1000-2200 rpm
        speed_max_rpm: 2200.0          # thesis
        torque_curve:                  # full-load curve; assumed shape, 100 kW near 2000 rpm (thesis)
          speed_rpm: [800.0, 1000.0, 1200.0, 1600.0, 2000.0, 2200.0]
          torque_nm: [360.0, 420.0, 480.0, 480.0, 477.0, 400.0]
        inertia_kg_m2: 0.8             # assumed: 4-cylinder 100 kW diesel with flywheel and pump
        rate_limit_rpm_per_s: 500.0    # derived: thesis fig. 34, 1000 -> 2000 rpm in about 2 s
        governor_lag_s: 0.15           # assumed: injection/turbo response of a governed diesel
        droop: 0.04                    # assumed: 4 % speed droop at rated torque (typical 3-8 %)
        friction_torque_nm: 20.0       # assumed: friction, fan and charge pump drag
        motoring_torque:               # assumed: the engine's own drag with the fuel cut (what hydrostatic braking can put into it besides friction_torque_nm):
          # friction mean effective pressure of a DI diesel, fmep = 75 kPa + 48 kPa·(n/1000 rpm) + 0.4 kPa·(S_p/(m/s))^2
          # (J. B. Heywood, Internal Combustion Engine Fundamentals, McGraw-Hill 1988, ch. 13, after Millington and Hartles),
          # for an assumed 4.4 L four-cylinder of 127 mm stroke (the 75-100 kW class); torque = fmep·V_d/(4 pi)
          speed_rpm: [600.0, 1000.0, 1400.0, 1800.0, 2200.0, 2600.0, 3000.0]
          torque_nm: [37.2, 45.6, 54.7, 64.6, 75.4, 86.9, 99.3]
        stall_speed_rpm: 600.0         # assumed: below this the engine dies
        bsfc:                          # assumed: brake-specific fuel consumption [g/kWh] over speed and brake torque (friction included);
          # the usual shape of a turbocharged DI diesel map (J. B. Heywood, Internal Combustion Engine
          # Fundamentals, McGraw-Hill 1988, ch. 15): best ~209 g/kWh at 1400-1600 rpm and 80 % load,
          # rising toward high speed (friction) and steeply at light load (idle at 20 N·m: ~1.5 kg/h).
          # Used for the fuel figures and power_optimizer.strategy: min_fuel; it does not act on the physics.
          speed_rpm: [1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0, 2200.0]
          torque_nm: [20.0, 50.0, 100.0, 200.0, 300.0, 400.0, 480.0]
          values_g_per_kwh: [720.0, 360.0, 265.0, 228.0, 218.0, 216.0, 220.0,
                             740.0, 370.0, 268.0, 226.0, 214.0, 211.0, 214.0,
                             770.0, 385.0, 272.0, 227.0, 213.0, 209.0, 212.0,
                             800.0, 400.0, 279.0, 231.0, 215.0, 210.0, 213.0,
                             840.0, 420.0, 289.0, 237.0, 220.0, 214.0, 217.0,
                             890.0, 445.0, 302.0, 245.0, 227.0, 221.0, 224.0,
                             950.0, 475.0, 318.0, 255.0, 236.0, 229.0, 232.0]
      pump:
        displacement_cc: 69.0          # derived: 25 km/h at full stroke and 2200 rpm (docs/model.md)
        swash_time_constant_s: 0.1     # assumed: servo-controlled swash plate (model.md: order 0.1 s)
        swash_rate_limit_per_s: 2.0    # assumed: full stroke in 0.5 s
        pressure_cutoff_bar: 335.0     # assumed: pressure compensator (cut-off) of a hydrostatic drive pump, 15 bar below the relief (machine.circuit.relief_bar) so the relief only takes peaks; a 13 deg climb at 5 km/h needs about 337 bar and still gets 83 % stroke (docs/model.md)
        pressure_cutoff_band_bar: 12.0 # assumed: the compensator takes the stroke from full to zero over 335-347 bar, still below the relief
        hydromechanical_efficiency: 0.92  # assumed: not in the thesis; axial-piston pump class
        volumetric_efficiency:         # thesis Table 2 (measured at 1200 rpm; used at every speed)
          pressure_bar: [20.0, 100.0, 200.0, 300.0, 400.0]
          stroke_percent: [0.0, 30.0, 60.0, 100.0]
          values: [0.40, 0.9000, 0.9500, 0.9700,
                   0.30, 0.5868, 0.7581, 0.8661,
                   0.20, 0.3658, 0.6422, 0.8007,
                   0.10, 0.1689, 0.5001, 0.7304,
                   0.05, 0.0901, 0.4500, 0.6401]
        volumetric_efficiency_bands:   # thesis Appendix B; first band includes its lower edge
          stroke_percent_edges: [0.0, 25.0, 50.0, 100.0]
          pressure_bar_edges: [-5.0, 100.0, 200.0, 300.0, 100000.0]   # last band open ("above 300")
          values: [0.4572, 0.5009, 0.4317, 0.4155,
                   0.6500, 0.7088, 0.5801, 0.5582,
                   0.8000, 0.8400, 0.7500, 0.7300]
          outside: 0.98
      motor:
        displacement_cc: 350.0         # derived: about 250 bar on a 10 deg ramp at cruise (thesis fig. 35, docs/model.md)
        volumetric_efficiency:         # thesis Table 1, full displacement
          pressure_bar: [20.0, 100.0, 200.0, 300.0, 400.0]
          speed_rpm: [0.0, 25.0, 50.0, 100.0]
          values: [0.90, 0.9700, 0.9874, 0.9800,
                   0.85, 0.9489, 0.9744, 0.9872,
                   0.81, 0.9148, 0.9574, 0.9787,
                   0.77, 0.8723, 0.9361, 0.9680,
                   0.75, 0.8297, 0.9148, 0.9581]
        hydromechanical_efficiency:    # thesis Table 3, full displacement
          pressure_bar: [20.0, 100.0, 200.0, 300.0, 400.0]
          speed_rpm: [0.0, 25.0, 50.0, 100.0]
          values: [0.48, 0.81, 0.85, 0.8600,
                   0.52, 0.83, 0.89, 0.8850,
                   0.60, 0.85, 0.90, 0.9207,
                   0.64, 0.87, 0.92, 0.9238,
                   0.68, 0.88, 0.91, 0.9200]
        hydromechanical_efficiency_bands:  # thesis Appendix B
          speed_rpm_edges: [-5.0, 25.0, 50.0, 100.0]
          pressure_bar_edges: [0.0, 100.0, 200.0, 300.0, 100000.0]
          values: [0.6600, 0.7000, 0.7400, 0.7600,
                   0.8450, 0.8675, 0.8850, 0.8950,
                   0.8712, 0.8989, 0.9161, 0.9184]
          outside: 0.66
      circuit:
        line_volume_l: 2.0             # assumed: model.md, gives a hydraulic mode of a few rad/s
        bulk_modulus_mpa: 1200.0       # assumed: mineral oil with hoses and some air
        charge_bar: 20.0               # thesis: lowest differential pressure seen, 20 bar
        relief_bar: 350.0              # thesis: highest differential pressure, 350 bar
        relief_gain_lpm_per_bar: 20.0  # assumed: full pump flow passes at about 7 bar override
        charge_valve_gain_lpm_per_bar: 50.0  # assumed: stiff charge/flushing circuit
        volumetric_loss: efficiency_maps     # efficiency_maps (Tables 1-2) | lumped_leakage (Appendix B C_t)
        map_source: tables                   # tables (bilinear, Tables 1-3) | appendix_b (piecewise bands)
        leakage_coefficient_bands:     # thesis Appendix B, total leakage coefficient, m3/(s Pa)
          speed_rpm_edges: [-5.0, 25.0, 50.0, 100.0]
          pressure_bar_edges: [0.0, 100.0, 200.0, 300.0, 100000.0]
          values_m3_s_pa: [2.1730e-11, 1.4819e-11, 1.2208e-11, 1.0707e-11,
                           3.8861e-11, 2.9737e-11, 2.4793e-11, 2.2091e-11,
                           3.8250e-11, 3.0347e-11, 2.5235e-11, 2.3426e-11]
          outside_m3_s_pa: 2.1730e-11
      limits:                          # what a state can physically hold: beyond it a /joint_states sample is refused as a broken sensor or a forgery (docs/safety.md)
        engine_speed_max_rpm: 4500.0   # assumed: no running diesel of this class gets there (it destroys itself well below: valve float, rods); the simulated engine, driven by the motors, reached 3000.8 rpm in the seeded soak, and such a real overspeed must reach the controllers
        motor_speed_max_rpm: 400.0     # assumed: 4x the wheel-motor speed at the top speed (about 100 rpm at 25 km/h, thesis range 0-100 rpm), beyond any downhill overrun
        dp_max_bar: 500.0              # assumed: peak-pressure rating class of the pump and hoses, above machine.circuit.relief_bar (350) and its override
      vehicle:
        mass_kg: 4000.0                # thesis: "nearly 4 tons"
        wheel_radius_m: 0.65           # assumed: loader tire class; ~100 rpm motor speed at 25 km/h (thesis range 0-100 rpm)
        wheel_inertia_kg_m2: 20.0      # assumed: wheel, tire and motor rotor
        rolling_resistance: 0.02       # thesis: 0.01-0.04
        rolling_smoothing_speed_mps: 0.05  # assumed: numerical, rolling resistance builds up over 5 cm/s
        drag_area_m2: 0.0              # thesis 2.11.1: aerodynamic drag negligible at loader speeds
        air_density_kg_m3: 1.2         # assumed: standard air
        cog_height_m: 1.0              # assumed: model.md
        cog_to_front_axle_m: 1.0       # assumed: thesis says the weight is shared equally by the wheels
        cog_to_rear_axle_m: 1.0        # assumed: as above
        front_axle_to_joint_m: 1.0     # assumed: joint midway between the axles
        rear_axle_to_joint_m: 1.0      # assumed: as above
        track_width_m: 1.6             # assumed: loader class
        tire:
          b: 17.0                      # assumed: magic-formula stiffness; with c = 1.5 the peak is at slip 0.10 (thesis fig. 16: about 0.1)
          c: 1.5                       # assumed: magic-formula shape; a sliding tire keeps 71 % of its peak force (soil, gravel)
          d: 1.0                       # assumed: peak factor, scales the surface friction
          slip_speed_floor_mps: 0.5    # assumed: numerical, slip ratio denominator floor near standstill
        service_brake:                 # the wheels' friction brakes (docs/model.md); the controller applies them only where hydrostatic braking is at its bound (docs/control.md)
          front_axle_torque_max_nm: 6000.0  # assumed: wet multi-disc brake in each axle of a 4-6 t loader; the two axles' 12 kN·m give 18.5 kN at the 0.65 m tire, 0.47 g of the 4 t machine, about a gravel surface's grip, so full braking can lock the wheels
          rear_axle_torque_max_nm: 6000.0   # assumed: as the front; the weight is shared equally by the axles (machine.vehicle.cog_to_*_axle_m)
          time_constant_s: 0.15        # assumed: first-order build-up of the brake pressure in a hydraulically applied wet brake (0.1-0.2 s)

/**/plant_sim:
  ros__parameters:
    model: elaborated                  # elaborated | simplified
    step_s: 0.001                      # assumed: fixed integration step (docs/model.md: convergence)
    max_articulation_deg: 40.0         # assumed: articulation stop of a loader of this class (typically 35-45 deg); bounds the /cmd_vel yaw-rate steering
    max_articulation_rate_deg_s: 30.0  # assumed: loader steering, lock to lock (80 deg) in under 3 s; the /cmd_vel yaw-rate steering moves the articulation no faster

/**/power_optimizer:
  ros__parameters:
    period_s: 0.01                     # assumed: 100 Hz, the control rate of the node set
    stroke_max: 0.8                    # thesis 2.12: open-loop stroke saturated below full, feedback supplies up to 0.2
    pump_volumetric_efficiency: 0.90   # assumed: constant inverse model (thesis 2.12.2); catalogue value near zero pressure
    pump_efficiency_drop_per_100bar: 0.06  # fitted: the open-loop ramp (thesis 5.2: 29 s, feedback 25 s; docs/control.md "The inverse fit"); Table 2's fall with pressure near 80 % stroke is 0.08
    pump_efficiency_rise_per_stroke: 0.0  # assumed: the inverse's pump efficiency constant in stroke below stroke_max (the thesis's linearised inverse); > 0 lowers it by this × (stroke_max − stroke), as Table 2 leaks relatively more at small stroke (config/fitted/inverse.yaml)
    motor_volumetric_efficiency: 0.95  # assumed: constant inverse model (thesis); catalogue value
    pump_hydromechanical_efficiency: 0.92  # assumed: as machine.pump.hydromechanical_efficiency
    power_reserve: 0.85                # assumed: the pump may draw 85 % of the full-load power (torque) before rpm is raised (stroke is capped)
    strategy: lowest_rpm               # lowest_rpm (thesis 5.3: rpm as low, stroke as high as possible) | min_fuel (least fuel rate on machine.engine.bsfc; docs/control.md)
    torque_limit: true                 # thesis Appendix C "minimizer": cap the stroke at the engine's torque reserve (the thesis removed it; with the filters it can stay)
    filters:
      enabled: true                    # thesis Appendix C; false feeds raw pressure to both paths (shows the oscillation)
      sample_time_s: 0.001             # assumed: the thesis does not state it; 1 ms, a usual Simulink fixed step (with 10 ms the filtered torque cap lags and the engine stalls at 13 deg, 7 km/h); G1, G2 are re-discretised to period_s
      pump_num: 0.00554                # thesis Appendix C, G1(z) = 0.00554/(z - 0.9945)
      pump_pole: 0.9945                # thesis
      engine_num: 0.2212               # thesis Appendix C, G2(z) = 0.2212/(z - 0.7788)
      engine_pole: 0.7788              # thesis
      engine_active_above_bar: 200.0   # thesis: G2 path switched in at 200 bar

/**/cruise_controller:
  ros__parameters:
    period_s: 0.01                     # assumed: 100 Hz
    feedback_authority: 0.2            # thesis: feedback supplies up to 0.2 of stroke
    stroke_min: -1.0                   # assumed: the pump goes over centre (negative drives backwards), as the swash plate allows
    stroke_max: 1.0                    # thesis: pump limit 0..1 forwards
    anti_windup: back_calculation      # back_calculation | conditional | none
    tracking_time_s: 1.0               # assumed: back-calculation tracking time, about sqrt(Ti*Td)
    reference_time_constant_s: 1.0     # assumed: speed-reference low-pass (thesis 5.1 proposes one)
    reference_max_accel_mps2: 1.0      # assumed: a loader's comfortable acceleration (0 -> 13 km/h in about 4 s); keeps start-up off the relief valve
    reference_max_jerk_mps3: 2.0       # assumed: operator comfort, the shaped reference reaches full acceleration in 0.5 s
    feed_forward: model_inverse        # model_inverse | region_constants
    guard:                             # input validation and fault reactions (docs/safety.md)
      setpoint_min_kmh: -25.0          # assumed: the reverse speed limit; the thesis gives none, so the forward range (the pump and motors are symmetric); lower /cmd_vel values are rejected
      setpoint_max_kmh: 25.0           # derived: top speed at full stroke and 2200 rpm (machine.pump.displacement_cc, docs/model.md)
      deadman_timeout_s: 0.5           # assumed: no valid /cmd_vel for 0.5 s ramps to standstill (docs/safety.md)
      imu_timeout_s: 0.25              # assumed: 25 missed /imu readings at 100 Hz; shorter trips on scheduling delays of a loaded host
      ff_fade_time_s: 1.0              # assumed: feed-forward fades out (and back in) over 1 s, slower than the loop's settling of a pitch step
      state_timeout_s: 0.5             # assumed: 50 missed /joint_states at 100 Hz; shorter trips on scheduling stalls of a loaded host (the plant then publishes one late state)
      safe_stroke: 0.0                 # assumed: pump to zero while blind (docs/safety.md)
      safe_stroke_rate_per_s: 0.25     # assumed: full stroke to zero in 4 s, so the hydrostatic braking does not overspeed the engine
      safe_stroke_ease_s: 1.6          # derived: the period of the closed circuit's oil spring against the machine's mass, 2 pi sqrt(m r^2 C / (4 D_m)^2) = 1.5 s (machine.circuit, machine.motor, machine.vehicle; 1.6 s measured with the wheels' inertia): the safe stop's rate falls to zero over it, so the machine comes to rest without rolling back (docs/safety.md)
      droop_fraction: 0.1              # assumed: 2.5x the governor droop at rated torque (machine.engine.droop 4 %); at 1000 rpm it trips at 900, above the torque curve's fall toward the stall
      droop_backoff_per_s: 2.0         # assumed: the stroke backs off at the swash rate limit (machine.pump.swash_rate_limit_per_s) while drooping, and is released as fast
      relief_margin_bar: 10.0          # assumed: within 10 bar of machine.circuit.relief_bar counts as relief open
      relief_warn_s: 1.0               # assumed: longer than a start-up or ramp-entry pressure peak
      overspeed_start_rpm: 2200.0      # assumed: just above the governed maximum (machine.engine.speed_max_rpm); engine braking starts to be cut here
      overspeed_hold_rpm: 2280.0       # assumed: no deceleration at all at this engine speed (a diesel of this class has its high idle near 2400 rpm)
    service_brake:                     # when the controller applies the service brake (machine.vehicle.service_brake; docs/control.md "The service brake"): only where hydrostatic braking is at a bound, so level driving never brakes
      engine_speed_on_rpm: 2350.0      # assumed: above the governed range (machine.engine.speed_max_rpm 2200) and the overspeed guard's hold (guard.overspeed_hold_rpm 2280), below the 2600 rpm the engine must stay under; an engine driven past it by the pump cannot absorb more
      engine_kp_nm_per_rpm: 40.0       # assumed: 1 kN·m of brake per 25 rpm over; at 10-20 km/h and 2350 rpm a kN·m at the wheels takes 17-35 N·m off the engine (the ratio of wheel to engine speed)
      engine_ki_nm_per_rpm_s: 80.0     # assumed: integral time 0.5 s (kp/ki), slower than the actuator (machine.vehicle.service_brake.time_constant_s 0.15 s)
      pressure_on_bar: 310.0           # assumed: 40 bar below the relief (machine.circuit.relief_bar 350), beyond which the braking oil would pass the relief and the machine run away
      pressure_kp_nm_per_bar: 5.0      # assumed: a quarter of what a bar of braking pressure gives at the wheels (4 motors of 350 cc/rev: 22 N·m per bar), so the ±30 bar, 6 Hz ripple the speed loop leaves on a steep descent barely reaches the brake
      pressure_ki_nm_per_bar_s: 40.0   # assumed: the integral does the holding; 1 kN·m in 0.5 s at 50 bar over
    pid_form: parallel                 # thesis Table 4: parallel form Kp + Ki/s + Kd s/(Tf s + 1), its "Ti" column is Ki and "Td" is Kd (C(s)'s zeros are the thesis's closed-loop zeros, docs/control.md) | standard: Kp (1 + 1/(Ti s) + Td s/(Tf s + 1))
    error_unit: kmh                    # thesis: the gains act on the speed error in km/h (the plant gains its transfer functions imply, 8.8 and 15.4 per unit stroke, fit km/h only) | mps
    region_hysteresis_rpm: 1.0         # assumed: keeps noise from chattering between gain sets
    predictive:                        # mode predictive (beyond the thesis, its 5.3 proposal; docs/control.md)
      horizon_s: 3.0                   # derived: engine spin-up 1000 -> 2200 rpm at 500 rpm/s (2.4 s) plus governor lag and margin
      sample_s: 0.1                    # assumed: spacing of the engine plan's points along the horizon
      stroke_lead_s: 0.1               # assumed: how far ahead the stroke feed-forward reads the pitch (swash lag 0.1 s and the pressure build-up); tuned on ramp_10deg
      engine_margin_s: 0.5             # assumed: extra time the engine is given beyond its rate limit and lag
      nominal_friction: 0.8            # assumed: surface friction the slip estimate uses (the scenarios' default surface)
    regions:                           # thesis Table 4, read by pid_form and error_unit (the key names are those of the standard form on m/s); scheduling variable: wheel-motor speed
      low:
        motor_speed_min_rpm: 0.0
        motor_speed_max_rpm: 25.0
        kp_per_mps: 0.7267             # thesis Table 4 Kp: stroke per unit of speed error (error_unit)
        ti_s: 3.0538                   # thesis Table 4 "Ti": Ki, stroke per unit error per s (pid_form parallel); Ti in s (standard)
        td_s: 0.3196                   # thesis Table 4 "Td": Kd, stroke s per unit error (pid_form parallel); Td in s (standard)
        tf_s: 0.04                     # thesis ("filter coefficient")
        ff_stroke_per_deg: 0.0281      # derived: `wheel-loader analyze`, model inverse at the region centre (3.1 km/h, 994 rpm), 0 -> 10 deg; used with feed_forward: region_constants
      intermediate:
        motor_speed_min_rpm: 25.0
        motor_speed_max_rpm: 50.0
        kp_per_mps: 0.86267            # thesis
        ti_s: 4.65538                  # thesis
        td_s: 0.25396                  # thesis
        tf_s: 0.04                     # thesis
        ff_stroke_per_deg: 0.0238      # derived: as above at 9.2 km/h, 1104 rpm
      high:
        motor_speed_min_rpm: 50.0
        motor_speed_max_rpm: 100.0
        kp_per_mps: 0.97               # thesis
        ti_s: 4.8505538                # thesis
        td_s: 0.3096                   # thesis
        tf_s: 0.04                     # thesis
        ff_stroke_per_deg: 0.0212      # derived: as above at 18.4 km/h, 2192 rpm
    gain_check:                        # derived: the plants the gain stability check (rule gain-stability, docs/control.md) closes the loop on: per region, stroke -> measured speed [m/s] linearised at the region's centre speed, held at period_s, reduced to 4 states; G(z) = num/den, highest power first
      # generated by scripts/reference-docs.sh from machine.*: do not edit by hand
      period_s: 0.01
      elaborated:
        low:
          num: [0.00011504339718487974, 0.0002470200590031563, 2.7758438503193033e-5, -4.905021039413575e-6]
          den: [1.0, -2.5890692219423617, 2.006115166258553, -0.2329061120311391, -0.18401640916029005]
        intermediate:
          num: [0.00033232112897109775, 0.0004384317316369567, -0.00019115863060644985, -3.843525327885899e-5]
          den: [1.0, -2.6323359706709284, 2.168139035046775, -0.42345947359756275, -0.11219776157678985]
        high:
          num: [0.0010561262260974482, 0.0009541726690427295, -0.0012109519807947046, 5.422670768735017e-5]
          den: [1.0, -2.766968576538062, 2.6141871832931525, -0.906703524670359, 0.05960467029356951]
      simplified:
        low:
          num: [5.625298995857524e-5, 0.00017524265096288688, -8.775554788796747e-5, -3.008531536252723e-5]
          den: [1.0, -3.4518924039605783, 4.432943047629215, -2.5065749422757357, 0.5255607418737355]
        intermediate:
          num: [8.515016898369688e-5, 0.00026994899396583325, -9.931299805065937e-5, -3.709507273347794e-5]
          den: [1.0, -3.3149081693918685, 4.0615430046974925, -2.1719678266600284, 0.42539192330115627]
        high:
          num: [0.00017062931659785123, 0.0005247319293161647, -0.00019705243271477118, -7.033704370892492e-5]
          den: [1.0, -3.226299195780973, 3.845399067885121, -2.00156967989992, 0.3825298502158905]
      # end of generated block

/**/terrain_pitch:
  ros__parameters:
    # The measured pitch (/imu). The defaults are an ideal sensor, so the node
    # set reproduces the batch simulator (which feeds the true pitch); a MEMS
    # inclinometer of this class is about noise 0.1-0.3 deg, bias < 0.5 deg,
    # delay 0.01-0.05 s (filtered output).
    noise_std_deg: 0.0                 # assumed: ideal (see above); standard deviation of white noise per reading
    bias_deg: 0.0                      # assumed: ideal (see above); constant offset, e.g. a mounting error
    delay_s: 0.0                       # assumed: ideal (see above); age of the pitch a reading reports
    seed: 1                            # assumed: seed of the noise generator (integer >= 0), so a run repeats
    path_horizon_m: 50.0               # assumed: length of the terrain ahead published on /terrain_ahead
    path_spacing_m: 1.0                # assumed: spacing of the poses of /terrain_ahead
