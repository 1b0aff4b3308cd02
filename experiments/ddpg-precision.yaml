# DDPG on the precision task: the ddpg-tuned recipe on experiments/scenarios/precision.yaml,
# choosing the best of its in-training evaluations. One configuration tried (docs/experiments-log.md).
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.998             # rho, Table 2
  exploration_noise: 0.1    # sigma, Table 2: 0.02
  gamma: 0.99
  batch_size: 128
train:
  total_steps: 100000
  num_envs: 1
  warmup_steps: 5000
  updates_per_step: 1.0
  n_step: 3
  buffer_size: 1000000      # D, Table 2
  eval_every: 5000
  eval_episodes: 50
  eval_seed: 1000003
  selection: {mode: best_eval, episodes: 0}   # fresh landers would each solve a plan: too slow here
  checkpoint_every: 10000
  log_every: 1000
  torch_threads: 1
  seed: 0
env: scenarios/precision.yaml
