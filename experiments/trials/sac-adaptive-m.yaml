# Adaptive trial m (issue 34, item 4): sac-adaptive-f.yaml with six frames (1.2 s of memory against 0.6 s), from
# scratch on the nominal RCS lander, as f; trained on under the delay after (sac-adaptive-n.yaml), to separate the
# longer memory from k's start under the delay.
#   python -m softland.train --config experiments/trials/sac-adaptive-m.yaml --seed 0 --run-dir runs/aside/sac-adaptive-m-seed0
# Result (seed 0, 630 s): 0% of the validation landers at every check to 100k; 0/100 of the validation landers of
# seed 31337 (96 attitude crashes). f, three frames: 54/100.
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
  total_steps: 100000
  num_envs: 16
  updates_per_step: 0.125
  warmup_steps: 2000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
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
