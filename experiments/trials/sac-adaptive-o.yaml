# Adaptive trial o (issue 34, item 4): f's recipe with the disturbance estimate in the observation
# (observation.disturbance: the angular acceleration the lander met beyond what its last action commands,
# low-passed over 1 s, from its own observations) and one frame instead of three, trained from scratch
# under the whole nominal campaign (no delay). Against d (b on the nominal lander, then d under the campaign:
# 200,000 env steps for 76/100 together): whether the estimate lets a policy learn the campaign at once.
#   python -m softland.train --config experiments/trials/sac-adaptive-o.yaml --seed 0 --run-dir runs/aside/sac-adaptive-o-seed0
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
  total_steps: 150000
  num_envs: 16
  updates_per_step: 0.125
  warmup_steps: 2000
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
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0, previous_action: true, disturbance: true}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: ../dispersions/nominal.yaml
