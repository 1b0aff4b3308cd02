# Half the landers lose one thruster (uniform) at a time uniform in the first 10 s, the failure
# times from which the lander can still brake upright (docs/controllability.md); nothing else
# dispersed. The training campaign of experiments/trials/failure-flag.yaml (issue 20, item 5).
engine_out: {probability: 0.5, time: [0.0, 10.0], mode: "off"}
