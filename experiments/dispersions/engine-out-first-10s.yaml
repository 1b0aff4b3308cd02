# Every lander loses one thruster (uniform) at a time uniform in the first 10 s; nothing else
# dispersed. The evaluation campaign of the failure-flag trial (docs/experiments-log.md); experiments/dispersions/engine-out-early.yaml trains with half of this.
engine_out: {probability: 1.0, time: [0.0, 10.0], mode: "off"}
