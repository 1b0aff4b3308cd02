# Not a study row: a trial for issue 31 (docs/experiments-log.md, nineteenth session).
# experiments/ddpg-precision-fast.yaml (one update per 4 env steps) trained for 150,000 env steps instead of
# 100,000: its validation curve was still rising at 100k (81%, 87%, 88% from 75k; ddpg-precision-fast-b.yaml).
#   python -m softland.bench train --config experiments/trials/ddpg-precision-fast-d.yaml --json runs/bench/ddpg-fast-d.json
# Result (seed 0): the same curve to 100k, then 76-89% to 130k; stopped there (docs/experiments-log.md).
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.998             # rho, Table 2
  exploration_noise: 0.1    # sigma, Table 2: 0.02
  gamma: 0.99
  batch_size: 512
train:
  total_steps: 150000
  num_envs: 16
  updates_per_step: 0.25
  warmup_steps: 2000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  plan_workers: 2
  seed: 0
env: scenarios/precision.yaml
