# The paper's SAC at the paper's own budget: every value Tables 2-4 print and the scenario of
# experiments/sac.yaml, trained for 5,000 episodes of about 220 steps (1,100,000 env steps; the derivation
# is in docs/paper-notes.md). Only what the paper leaves unstated changed, to fit one hour a seed on
# two cores: 16 landers at once, batch 512, 0.0625 updates per env step, a 10,000-step warm-up, two
# torch threads. One configuration, fixed before it was trained, not searched.
algo: sac
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 1.0e-3          # Table 4
  critic_lr: 1.0e-3         # Table 4
  polyak: 0.995             # rho, Table 4
  alpha: 0.05               # Table 4 (fixed)
  autotune: false           # the paper keeps alpha fixed
  log_std_min: -20.0        # unstated: the usual clamp
  log_std_max: 2.0
  gamma: 0.99               # unstated: ~100-step horizon against ~250-step episodes
  batch_size: 512           # unstated: large batches cost less per sample (docs/benchmarks.md)
train:
  total_steps: 1100000      # the paper's budget (docs/paper-notes.md)
  num_envs: 16              # unstated: 16 landers at once, as the fast precision rows
  warmup_steps: 10000       # unstated: uniform random actions fill the buffer first
  updates_per_step: 0.0625  # unstated: what fits one hour a seed with two threads
  n_step: 1                 # one-step targets, as Eqs. (15), (16), (25) print them
  buffer_size: 1000000      # D, Table 4
  eval_every: 50000
  eval_episodes: 20         # deterministic in-training evaluations on these landers:
  eval_seed: 1000003        #   SeedSequence(eval_seed), disjoint from training and from Table 5
  selection: {mode: last, episodes: 0}   # policy.pt: the last policy, best_eval, or fresh (episodes: fresh landers)
  checkpoint_every: 50000
  log_every: 10000
  torch_threads: 2          # no plans on this task: the second core halves a batch-512 update
  seed: 0
env: scenarios/paper.yaml
