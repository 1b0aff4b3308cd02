# The paper's lander with an attitude-control system for yaw (lander.rcs): two hydrazine jets at
# 1.5 m from the z axis, either way, a couple of up to 400 N m (133 N a jet) as a seventh action.
# Sized from the yaw torque the canted main thrusters cannot cancel: at 1 deg of misalignment its
# maximum over 1000 landers of the Table 5 stream is 288 N m (99th percentile 185 N m), so 400 N m
# leaves about 40% for damping the yaw rate. docs/paper-notes.md, "The RCS", says how it was sized.
lander:
  rcs:
    yaw_torque_nm: 400.0
    isp: 220.0
    arm: 1.5
