# A harsher campaign than nominal.yaml: every key 1.4-2x its nominal level, engine-out off.
# The robustness table's "harsh" column flies it whole (python -m softland.robustness).
wet_mass_pct: 7.5            # 1.5x
isp_pct: 4.5                 # 1.5x
thrust_bias_pct: 4.5         # 1.5x
thrust_noise_pct: 1.5        # 1.5x
misalignment_deg: 0.7        # 1.4x
com_offset_m: 0.075          # 1.5x
inertia_pct: 15.0            # 1.5x
engine_out: {probability: 0.0, time: [0.0, 30.0], mode: "off"}
nav_noise: {position_m: 1.5, velocity_mps: 0.15, attitude_deg: 0.75, rate_dps: 0.3}   # 1.5x
delay_steps: 0
wind_scale: 2.0              # 2x
