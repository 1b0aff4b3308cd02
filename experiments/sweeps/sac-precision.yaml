# A sweep over the sac-precision recipe: python -m softland.sweep experiments/sweeps/sac-precision.yaml
# 100 trials x 1 seed x up to 100k env steps, ASHA stopping the poor ones after 20k: see docs/scale-out.md for its cost.
name: sac-precision
base: ../sac-precision.yaml
space:
  agent.actor_lr: {loguniform: [1.0e-4, 1.0e-3]}
  agent.critic_lr: {loguniform: [1.0e-4, 1.0e-3]}
  agent.alpha: {loguniform: [0.01, 0.2]}
  agent.batch_size: {choice: [64, 128, 256]}
  train.n_step: {int: [1, 5]}
  env.observation.plan_error_scale: {choice: [2.0, 3.0, 5.0, 10.0]}
trials: 100
seeds: 1
budget: 100000
eval_every: 10000
grace: 20000
validation: {episodes: 100, seed: 31337}
max_failures: 2
storage: ../../runs/sweeps
