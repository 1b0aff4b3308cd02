# TD3 on the paper's scenario: Table 3 values; unstated ones are marked and explained in docs/paper-notes.md.
algo: td3
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 1.0e-3          # Table 3
  critic_lr: 1.0e-3         # Table 3
  polyak: 0.995             # rho, Table 3
  exploration_noise: 0.02   # sigma1, Table 3
  policy_noise: 0.02        # sigma2, Table 3
  noise_clip: 0.02          # c, Table 3
  policy_delay: 2           # unstated: the TD3 authors' value
  gamma: 0.99               # unstated: ~100-step horizon against ~250-step episodes
  batch_size: 256           # unstated: a common choice for 3x200 networks
train:
  total_steps: 100000
  num_envs: 1
  warmup_steps: 5000        # unstated: uniform random actions fill the buffer first
  updates_per_step: 1.0     # unstated
  n_step: 1                 # one-step targets, as Eqs. (15), (16), (25) print them
  buffer_size: 1000000      # D, Table 3
  eval_every: 10000
  eval_episodes: 20         # deterministic in-training evaluations on these landers:
  eval_seed: 1000003        #   SeedSequence(eval_seed), disjoint from training and from Table 5
  selection: {mode: last, episodes: 0}   # policy.pt: the last policy, best_eval, or fresh (episodes: fresh landers)
  checkpoint_every: 10000
  log_every: 1000
  torch_threads: 1
  seed: 0
env: scenarios/paper.yaml
