# SAC on the precision task: the sac-tuned recipe (3-step returns, 3e-4, batch 128) on
# experiments/scenarios/precision.yaml, choosing the best of its in-training evaluations.
algo: sac
agent:
  hidden: [200, 200, 200]
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  polyak: 0.995
  alpha: 0.05
  gamma: 0.99
  batch_size: 128
train:
  total_steps: 100000
  warmup_steps: 5000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  seed: 0
env: scenarios/precision.yaml
