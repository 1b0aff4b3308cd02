# The precision task (issue 18): the paper's lander and initial box, but each lander tracks its own
# fuel-optimal plan (softland.optimal, solved at reset from its initial state) instead of Eq. (31)'s
# slow field, and is paid for landing on the target. Needs the optimal extra. docs/paper-notes.md,
# "The precision task", says why this design and what else was considered.
reference:
  mode: optimal             # v_ref(t), r_ref(t), u_ref(t) of the lander's plan
observation:
  position: true            # r / 100 m
  mass: true                # fuel fraction left
  plan: true                # (r - r_ref) / 100 m and the plan's thrust acceleration in the body frame / g
reward:
  velocity: -1.0            # beta, per m/s of |v - v_ref(t)|
  position: -0.1            # per m of |r - r_ref(t)|
  landing_error: -20.0      # per m of horizontal distance from the target at touchdown
sim:
  timeout: fail             # a lander still flying at T_f has failed
