# Adaptive trial n (issue 34, item 4): sac-adaptive-m's run (six frames) trained on with every command one control
# period late and nothing else dispersed, as h is f's: h with six frames.
#   python -m softland.train --config experiments/trials/sac-adaptive-n.yaml --seed 0 --run-dir runs/aside/sac-adaptive-n-seed0
# Not run to its end: stopped at its start, because its start (m) lands none of the nominal landers.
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
  init_from: sac-adaptive-m-seed{seed}   # beside this run's directory
  total_steps: 100000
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
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0, previous_action: true, history: 6}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: ../dispersions/delay-1-only.yaml
