# SAC under the nominal dispersion campaign (domain randomisation), the sac-robust row: the
# sac-tuned recipe unchanged, every training and evaluation lander drawn from
# experiments/dispersions/nominal.yaml (engine-out off), observing what sac-tuned observes.
algo: sac
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 4: 1e-3
  critic_lr: 3.0e-4         # Table 4: 1e-3
  polyak: 0.995             # rho, Table 4
  alpha: 0.05               # Table 4 (fixed)
  autotune: false
  log_std_min: -20.0
  log_std_max: 2.0
  gamma: 0.99
  batch_size: 128
train:
  total_steps: 100000
  num_envs: 1
  warmup_steps: 5000
  updates_per_step: 1.0
  n_step: 3                 # 3-step returns: the touchdown reward reaches the critics sooner
  buffer_size: 1000000      # D, Table 4
  eval_every: 2000
  eval_episodes: 50         # in-training evaluations on landers of SeedSequence(eval_seed)
  eval_seed: 1000003
  selection: {mode: fresh, episodes: 2000}   # policy.pt: the best evaluated policy on 2000 landers nobody has seen
  checkpoint_every: 10000
  log_every: 1000
  torch_threads: 1
  seed: 0
env:                        # the paper's scenario (scenarios/paper.yaml) with these changes:
  observation: {position: true, mass: true}   # the position and fuel left join Eq. (38)
  sim: {timeout: fail}      # reaching T_f is a failure (eta), not a truncation
  reward: {velocity: -1.0}  # beta = -1 per m/s of |v - v_ref|
  dispersions: dispersions/nominal.yaml
