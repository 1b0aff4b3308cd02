# Not a study row: a trial for issue 31 (docs/experiments-log.md, seventeenth session).
# experiments/trials/sac-precision-many-c.yaml with two torch threads: one SAC update of batch 512
# took 32.4 ms on one thread and 19.1 ms on two (python -m softland.bench update --algo sac --batch 512 --threads 1|2).
#   python -m softland.bench train --config experiments/trials/sac-precision-many-d.yaml --json runs/bench/many-d.json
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
  torch_threads: 2         # the plan workers idle once episodes are long: the second core then halves an update of batch 512
  seed: 0
env: scenarios/precision
