# The nominal campaign without the thruster misalignment: the dispersions a policy can act against,
# for training (sac-precision-robust). A misaligned lander's yaw torque is mostly beyond any
# thrust pattern (docs/controllability.md), so its failures only add noise to what a policy learns.
wet_mass_pct: 5.0
isp_pct: 3.0
thrust_bias_pct: 3.0
thrust_noise_pct: 1.0
com_offset_m: 0.05
inertia_pct: 10.0
nav_noise: {position_m: 1.0, velocity_mps: 0.1, attitude_deg: 0.5, rate_dps: 0.2}
