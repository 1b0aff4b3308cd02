# The training campaign of the adaptive trials (domain randomisation wider than the evaluation campaign):
# nominal.yaml with misalignment to 1 deg, the noise 1.5x, and each lander's actuation delay drawn from 0-2
# control periods per episode; every other key at nominal.yaml's level, engine-out off.
wet_mass_pct: 5.0
isp_pct: 3.0
thrust_bias_pct: 3.0
thrust_noise_pct: 1.5        # 1.5x
misalignment_deg: 1.0        # 2x: a tilt uniform in [0, 1] deg
com_offset_m: 0.05
inertia_pct: 10.0
engine_out: {probability: 0.0, time: [0.0, 30.0], mode: "off"}
nav_noise: {position_m: 1.5, velocity_mps: 0.15, attitude_deg: 0.75, rate_dps: 0.3}   # 1.5x
delay_steps: [0, 2]
wind_scale: 1.0
