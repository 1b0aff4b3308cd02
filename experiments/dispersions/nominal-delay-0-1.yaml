# The second step of the adaptive trials' widening campaign: nominal.yaml with each
# lander's actuation delay drawn from 0-1 control periods per episode (experiments/trials/sac-adaptive-e.yaml).
wet_mass_pct: 5.0            # m0 uniform within +-5% (the fuel load stays as configured)
isp_pct: 3.0                 # I_sp uniform within +-3%
thrust_bias_pct: 3.0         # each thruster's gain, fixed for the episode, uniform within +-3%
thrust_noise_pct: 1.0        # each thruster, each control period, Gaussian sigma in % of its command
misalignment_deg: 0.5        # each thruster's direction, a random tilt up to 0.5 deg
com_offset_m: 0.05           # centre of mass offset, uniform within +-0.05 m per axis
inertia_pct: 10.0            # each principal inertia uniform within +-10%
engine_out: {probability: 0.0, time: [0.0, 30.0], mode: "off"}
nav_noise: {position_m: 1.0, velocity_mps: 0.1, attitude_deg: 0.5, rate_dps: 0.2}
delay_steps: [0, 1]         # each lander draws 0 or 1 control period of delay per episode
wind_scale: 1.0
