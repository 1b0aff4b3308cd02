# DDPG on the precision task from 16 landers at once: experiments/sac-precision-fast.yaml's
# collection (16 landers, batch 512, 2,000 warm-up steps, plans solved ahead by two workers) with
# experiments/ddpg-precision.yaml's networks, learning rates, noise, rho and 3-step returns, and one
# update per 4 env steps, as the TD3 fast row.
# Four configurations tried, chosen on validation landers only (docs/experiments-log.md): one update
# per 8 env steps peaked at 30% of the validation landers (seed 0); one per 4
# (experiments/trials/ddpg-precision-fast-b.yaml) at 88% of 100 (seed 0); one per 2
# (experiments/trials/ddpg-precision-fast-c.yaml) at 58% of 100 (seed 0, stopped at 70k env steps); one
# per 4 for 150k env steps (experiments/trials/ddpg-precision-fast-d.yaml) levelled off at 76-89%.
# Of the configurations tried since on the same schedule (docs/experiments-log.md: nine by hand, ten by
# a sweep), a faster target (rho 0.995, experiments/trials/ddpg-precision-fast-e.yaml) landed 261 of
# 300 validation landers over seeds 0-2 against 252 for rho 0.998, ahead on every seed; the row uses it.
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.995             # rho: Table 2 gives 0.998; 0.995 validated better on every seed
  exploration_noise: 0.1    # sigma, Table 2: 0.02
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
