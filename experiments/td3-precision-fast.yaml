# TD3 on the precision task from 16 landers at once: experiments/sac-precision-fast.yaml's
# collection (16 landers, batch 512, 2,000 warm-up steps, plans solved ahead by two workers) with
# TD3's networks and noise of experiments/td3-precision.yaml, at SAC's learning rates and 3-step
# returns (3e-4 had lifted TD3 out of its short-crash phase on the paper task; docs/experiments-log.md,
# configuration Y), and one update per 4 env steps.
# Two configurations tried, chosen on validation landers only (docs/experiments-log.md): one update per 8 env steps peaked at 8% of validation landers (seed 0); one per 4
# (experiments/trials/td3-precision-fast-b.yaml) reached 95% after 610 s.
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
