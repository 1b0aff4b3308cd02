# Half the landers lose one thruster (uniform) at a time uniform in the first 10 s, the failure
# times from which a lander on the baseline's slow flight can still brake upright; along the
# precision flights fewer can (docs/controllability.md, "Along a fuel-optimal flight the envelope
# closes early"). Nothing else dispersed. The training campaign of experiments/trials/failure-flag.yaml.
engine_out: {probability: 0.5, time: [0.0, 10.0], mode: "off"}
