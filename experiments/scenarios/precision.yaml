# The precision task: the paper's lander and initial box, but each lander tracks its own
# fuel-optimal plan (softland.optimal, solved at reset from its initial state) instead of Eq. (31)'s
# slow field, and is paid for landing on the target. Needs the optimal extra. docs/paper-notes.md,
# "The precision task", says why this design and what else was considered.
reference:
  mode: optimal             # v_ref(t), r_ref(t), u_ref(t) of the lander's plan
  plan_thrust_margin: [0.12, 0.25]   # the plan's net thrust in [1.12 rho1, 0.75 rho2]: room for attitude torque
  plan_position_gain: 0.2   # 1/s: v_ref = v_plan - 0.2 (r - r_plan) horizontally, so tracking v_ref closes the position loop (P8)
observation:
  position: true            # r / 100 m
  mass: true                # fuel fraction left
  plan: true                # (r - r_ref) / plan_error_scale and the plan's thrust acceleration in the body frame / g
  plan_error_scale: 3.0     # m: a 2 m error is an input of 0.67 (P6; 10 m in P5, 100 m before)
reward:
  velocity: -0.5            # beta, per m/s of |v - v_ref(t)|
  position: -0.05           # per m of |r - r_ref(t)|
  constant: 3.0             # kappa: flying on pays against the tracking terms
  landing_error: -20.0      # per m of horizontal distance from the target at touchdown
sim:
  timeout: fail             # a lander still flying at T_f has failed
