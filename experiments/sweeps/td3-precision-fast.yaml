# A sweep over the TD3 fast precision recipe, on validation landers only:
#   python -m softland.sweep experiments/sweeps/td3-precision-fast.yaml
# 6 trials x 1 seed x up to 90k env steps; ASHA's rungs at 30k and 90k keep a third of the trials
# past 30k. About 40 minutes on the 2-core machine (docs/experiments-log.md has the measured cost).
name: td3-precision-fast
base: ../td3-precision-fast.yaml
space:
  agent.actor_lr: {loguniform: [1.0e-4, 1.0e-3]}
  agent.critic_lr: {loguniform: [1.0e-4, 1.0e-3]}
  agent.exploration_noise: {loguniform: [0.03, 0.3]}
  agent.polyak: {choice: [0.99, 0.995, 0.998]}
  train.n_step: {int: [1, 5]}
trials: 6
seeds: 1
budget: 90000
eval_every: 10000
grace: 30000
validation: {episodes: 100, seed: 31337}
max_failures: 1
storage: ../../runs/sweeps
