# Adaptive trial q (issue 34, item 4): sac-adaptive-r's run (p trained on longer) trained on under experiments/dispersions/nominal.yaml with
# each lander's delay drawn from 0-1 control periods (nominal-delay-0-1.yaml), as i trained h; without h's
# delay-only stage between, to fit the session.
#   python -m softland.train --config experiments/trials/sac-adaptive-p.yaml --seed 0 --run-dir runs/aside/sac-adaptive-p-seed0
#   python -m softland.train --config experiments/trials/sac-adaptive-r.yaml --seed 0 --run-dir runs/aside/sac-adaptive-r-seed0
#   python -m softland.train --config experiments/trials/sac-adaptive-q.yaml --seed 0 --run-dir runs/aside/sac-adaptive-q-seed0
algo: sac
agent:
  hidden: [200, 200, 200]
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  polyak: 0.995
  alpha: 0.05
  gamma: 0.99
  batch_size: 512
train:
  init_from: sac-adaptive-r-seed{seed}   # beside this run's directory
  total_steps: 150000
  num_envs: 16
  updates_per_step: 0.125
  warmup_steps: 2000        # the inherited agent fills the fresh buffer before any update
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), drawn from the training campaign
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  plan_workers: 2
  seed: 0
env:
  lander: {rcs: {yaw_torque_nm: 400.0, isp: 220.0, arm: 1.5}}
  reference: {mode: optimal, plan_thrust_margin: [0.12, 0.25], plan_position_gain: 0.2}
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0, previous_action: true, disturbance: true, history: 3}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: ../dispersions/nominal-delay-0-1.yaml
