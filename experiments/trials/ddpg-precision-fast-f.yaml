# Not a study row: a trial for the DDPG fast row (docs/experiments-log.md, twenty-fourth session).
# experiments/ddpg-precision-fast.yaml with each of the 16 landers exploring at its own sigma, spread
# geometrically from 0.03 to 0.3 (FastTD3's per-env noise scales; the row: 0.1 for every lander), on
# seed 1, the row's weakest seed (validation 76% at best; 79/100 on the 100 validation landers).
#   python -m softland.train --config experiments/trials/ddpg-precision-fast-f.yaml --run-dir runs/trials/ddpg-precision-fast-f
#   python -m softland.evaluate --policy runs/trials/ddpg-precision-fast-f/policy.pt --episodes 100 --seed 31337
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.998             # rho, Table 2
  exploration_noise: 0.03   # sigma of lander 0 (Table 2: 0.02 for every lander)
  exploration_noise_max: 0.3  # sigma of lander 15; geometric between
  gamma: 0.99
  batch_size: 512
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
  seed: 1                   # the row's weakest seed
env: scenarios/precision.yaml
