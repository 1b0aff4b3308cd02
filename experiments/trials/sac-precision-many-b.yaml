# Not a study row: a trial for issue 31 (many landers at once; docs/experiments-log.md, sixteenth
# session). experiments/trials/sac-precision-many-a.yaml with half its updates (one per 8 env
# steps, 2 per vector step of 16 landers) and a shorter warm-up (2,000 env steps): the warm-up's
# random landers crash within a second, and each of their resets solves a plan.
#   python -m softland.bench train --config experiments/trials/sac-precision-many-b.yaml --json runs/bench/many-b.json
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
  seed: 0
env: scenarios/precision
