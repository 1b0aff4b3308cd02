# rcs.yaml's lander, observing its position and fuel fraction besides Eq. (38): what a classical controller
# flown on its navigation rebuilds the state from (softland.control.navigated; the robustness row
# observer-navigated-rcs). A learned policy given these blocks sees the same.
lander:
  rcs:
    yaw_torque_nm: 400.0
    isp: 220.0
    arm: 1.5
observation:
  position: true
  mass: true
