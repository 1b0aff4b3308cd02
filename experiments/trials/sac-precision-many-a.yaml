# Not a study row: a trial for issue 31 (many landers at once; docs/experiments-log.md, sixteenth
# session). The sac-precision recipe collected from 16 landers per step, with batch 512 and one
# update per 4 env steps (4 per vector step): the same sample-gradients as sac-precision's batch
# 128 at one update per env step, in a quarter of the optimizer steps.
#   python -m softland.bench train --config experiments/trials/sac-precision-many-a.yaml --json runs/bench/many-a.json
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
  updates_per_step: 0.25
  warmup_steps: 5000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  seed: 0
env: scenarios/precision
