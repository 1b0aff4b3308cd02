# SAC on the precision task from 16 landers at once: experiments/sac-precision.yaml's
# networks, learning rates, alpha and 3-step returns, collected from 16 landers, one update of
# batch 512 per 8 env steps after a 2,000-step warm-up, each lander's next plan solved ahead by
# two worker processes. Chosen on validation landers among four configurations
# (experiments/trials/sac-precision-many-{a,b,c,d}.yaml; docs/experiments-log.md, "Many landers at once"): it is many-c.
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
  seed: 0
env: scenarios/precision.yaml
