# Not a study row: a trial for issue 31 (docs/experiments-log.md, twenty-fifth session).
# experiments/ddpg-precision-fast.yaml with LayerNorm in the critic's hidden layers (FastTD3's and
# Ball et al.'s critics), on seed 1, whose run in the row validated at 76% at best (seed 0 at 98%):
# does a bounded critic remove DDPG's spread between seeds?
#   python -m softland.train --config experiments/trials/ddpg-precision-fast-g.yaml --run-dir runs/trials/ddpg-precision-fast-g
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.998             # rho, Table 2
  exploration_noise: 0.1    # sigma, Table 2: 0.02
  gamma: 0.99
  batch_size: 512
  critic_layer_norm: true
train:
  total_steps: 100000
  num_envs: 16
  updates_per_step: 0.25
  warmup_steps: 2000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  plan_workers: 2
  seed: 1
env: scenarios/precision.yaml
