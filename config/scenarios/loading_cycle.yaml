# The short loading cycle (V-cycle) wheel loaders are judged by, three times
# on level ground: forward to the pile, penetration (the pile's resistance
# builds as the bucket fills), reverse out, forward to the truck, reverse
# back. The operator's setpoints come from the cycle's phases (batch and
# lockstep; live, from /cmd_vel). The summary reports each cycle: time,
# distance, fuel, engine energy, peak pressure, time on the relief and the
# tracking error of each phase (docs/control.md, "The loading cycle").
name: loading_cycle
description: the short loading cycle (V-cycle) three times on level ground
duration_s: 92
mode: feedback_ff
cycle:
  count: 3
  phases:
    - {name: to_pile, speed_kmh: 8, duration_s: 6}
    # assumed: 8 kN with the bucket full, three quarters of the drive's tractive force at the relief (10.8 kN: four 350 cc/rev motors at 350 bar, about 0.9 hydro-mechanical efficiency, 0.65 m tire), so penetration runs at a high pressure as a loader's does; the bucket fills over 1.5 m of pushing in
    - {name: penetrate, speed_kmh: 3, duration_s: 4, pile: {force_kn: 8, fill_m: 1.5}}
    - {name: reverse_out, speed_kmh: -8, duration_s: 7}
    - {name: to_truck, speed_kmh: 8, duration_s: 7}
    - {name: reverse_back, speed_kmh: -8, duration_s: 6}
