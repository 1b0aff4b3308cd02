# Velocity-tracking experiment of Fig. 6: constant reference v_d = 0, initial body
# velocity v_b0 = (-2, 2, 10) m/s, level attitude, well above ground.
# Only the keys that differ from the defaults (= paper.yaml) are given.
reference:
  mode: constant
  velocity: [0.0, 0.0, 0.0]
wind:
  enabled: false
initial:
  position_low: [0.0, 0.0, 1000.0]
  position_high: [0.0, 0.0, 1000.0]
  dv_body_low: [-2.0, 2.0, 10.0]
  dv_body_high: [-2.0, 2.0, 10.0]
  roll_pitch_deg: 0.0
  yaw_deg: 0.0
  rate: 0.0
sim:
  t_final: 30.0
