# The DDPG fast row's config with every network's input scaled to the warm-up's observations
# (agent.scale_observation: (s - mean) / std per column, fixed before the first update), on seed 1, the row's weak seed
# (its run validated at 76% at best). Eq. (38)'s columns differ in spread by two orders (the cosines of the attitude
# vary by 0.02, positions by metres), which an unscaled first layer weighs as they come.
#   python -m softland.train --config experiments/trials/ddpg-precision-fast-h.yaml --run-dir runs/trials/ddpg-precision-fast-h
algo: ddpg
agent:
  hidden: [200, 200, 200]   # Fig. 4
  actor_lr: 3.0e-4          # Table 2: 1e-3
  critic_lr: 3.0e-4         # Table 2: 5e-4
  polyak: 0.998             # rho, Table 2
  exploration_noise: 0.1    # sigma, Table 2: 0.02
  gamma: 0.99
  batch_size: 512
  scale_observation: true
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
  seed: 1
env: scenarios/precision.yaml
