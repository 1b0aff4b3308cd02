# Not a study row: a trial for issue 31 (docs/experiments-log.md, twenty-second session).
# experiments/ddpg-precision-fast.yaml with a faster target network (rho = 0.995 against Table 2's 0.998),
# on seed 1, whose run in the row validated at 76% at best (seed 0 at 98%): does the target's pace
# cause DDPG's spread between seeds?
#   python -m softland.train --config experiments/trials/ddpg-precision-fast-e.yaml --run-dir runs/trials/ddpg-precision-fast-e
# Result: seed 1 85/100 validation landers (the row's seed 1: 79), seed 2 (--seed 2) 88/100 (the row's: 86).
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.995             # rho: Table 2 gives 0.998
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
  seed: 1                   # the row's weakest seed (validation 76% at best)
env: scenarios/precision.yaml
