# Not a study row: a trial for issue 31 (docs/experiments-log.md, twenty-fifth session).
# experiments/td3-precision-fast.yaml with the best trial of its sweep (experiments/sweeps/td3-precision-fast.yaml,
# results/sweeps/td3-precision-fast.md: 98% of 100 validation landers at 80k env steps, seed 0), rounded:
# faster learning rates, a smaller sigma1, a faster target and 5-step returns; three seeds, to be
# compared with the row's on the same validation landers before it may become the row.
#   python -m softland.train --config experiments/trials/td3-precision-fast-c.yaml --seed K --run-dir runs/trials/td3-precision-fast-c-seedK
algo: td3
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 7.8e-4          # Table 3: 1e-3
  critic_lr: 9.2e-4         # Table 3: 1e-3
  polyak: 0.99              # rho, Table 3: 0.995
  exploration_noise: 0.073  # sigma1, Table 3: 0.02
  policy_noise: 0.02        # sigma2, Table 3
  noise_clip: 0.02          # c, Table 3
  policy_delay: 2
  gamma: 0.99
  batch_size: 512
train:
  total_steps: 100000
  num_envs: 16
  updates_per_step: 0.25
  warmup_steps: 2000
  n_step: 5
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  plan_workers: 2
  seed: 0
env: scenarios/precision.yaml
