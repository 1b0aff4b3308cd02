# TD3 on the precision task: the td3-tuned recipe on experiments/scenarios/precision.yaml,
# choosing the best of its in-training evaluations. One configuration tried (docs/experiments-log.md).
algo: td3
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 1.0e-4          # Table 3: 1e-3
  critic_lr: 1.0e-4         # Table 3: 1e-3
  polyak: 0.995             # rho, Table 3
  exploration_noise: 0.1    # sigma1, Table 3: 0.02
  policy_noise: 0.02        # sigma2, Table 3
  noise_clip: 0.02          # c, Table 3
  policy_delay: 2
  gamma: 0.99
  batch_size: 128
train:
  total_steps: 100000
  num_envs: 1
  warmup_steps: 5000
  updates_per_step: 1.0
  n_step: 1
  buffer_size: 1000000      # D, Table 3
  eval_every: 5000
  eval_episodes: 50
  eval_seed: 1000003
  selection: {mode: best_eval, episodes: 0}   # fresh landers would each solve a plan: too slow here
  checkpoint_every: 10000
  log_every: 1000
  torch_threads: 1
  seed: 0
env: scenarios/precision.yaml
