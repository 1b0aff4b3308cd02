# The student of the distillation probe (scripts/distill_probe.py, docs/experiments-log.md, "Distilling the
# observer controller"): rcs.yaml's lander, a timeout charged as a failed landing, and what the student sees of
# it: Eq. (38), the position, the fuel fraction, the stopping speed sqrt(2 g h) / 10 m/s, the previous action
# and the disturbance estimate, over three frames. The teacher, the observer controller, brakes along
# w^2 = v_td^2 + 2 a_b h: the stopping speed gives the student that curve's steep last metres (docs/paper-notes.md).
lander:
  rcs:
    yaw_torque_nm: 400.0
    isp: 220.0
    arm: 1.5
sim:
  timeout: fail
observation:
  position: true
  mass: true
  stopping_speed: true
  previous_action: true
  disturbance: true
  history: 3
