# Not a study row: a trial for issue 31 (docs/experiments-log.md, seventeenth session).
# experiments/td3-precision-fast.yaml with twice its updates (one per 4 env steps), since on one per 8
# its validation landings peaked at 8% (seed 0).
#   python -m softland.bench train --config experiments/trials/td3-precision-fast-b.yaml --json runs/bench/td3-fast-b.json
algo: td3
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 3: 1e-3
  critic_lr: 3.0e-4         # Table 3: 1e-3
  polyak: 0.995             # rho, Table 3
  exploration_noise: 0.1    # sigma1, Table 3: 0.02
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
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # validation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  plan_workers: 2
  seed: 0
env: scenarios/precision.yaml
