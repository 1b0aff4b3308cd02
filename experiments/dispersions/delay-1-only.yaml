# The nominal lander with every command acting one control period (0.2 s) late and nothing else
# dispersed: the adaptive trials' test of whether a policy learns to fly with a delay at all
# (experiments/trials/sac-adaptive-h.yaml).
delay_steps: 1
wind_scale: 1.0
