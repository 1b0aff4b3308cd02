# Adaptive trial p (issue 34, item 4): sac-adaptive-f.yaml with the observer's torque estimate in every frame
# (observation.disturbance), from scratch on the nominal RCS lander: the first link of the chain that landed the
# campaign (f, then the campaign), now with the estimate the observer controller cancels. Trial o had the block
# from scratch under the whole campaign and did not learn to land; q trains this one on under the campaign.
#   python -m softland.train --config experiments/trials/sac-adaptive-p.yaml --seed 0 --run-dir runs/aside/sac-adaptive-p-seed0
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
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0, previous_action: true, disturbance: true, history: 3}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
