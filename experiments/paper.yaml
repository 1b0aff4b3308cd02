# The whole study: Tables 2-5 and Figures 5-8.  python -m softland.experiments experiments/paper.yaml
name: paper
seeds: [0, 1, 2]
workers: 2                      # trials in parallel, one torch thread each
runs_dir: ../runs/paper         # one run directory per (trial, seed); reruns skip or resume them
results_dir: ../results         # report.md, figures, policies
eval_episodes: 100              # Table 5: landings per trained policy
eval_seed: 20211201             # Table 5 landers; disjoint from every training and in-training evaluation seed
tracking_scenario: scenarios/velocity_tracking.yaml   # Fig. 6
trials:                         # longest first, so parallel workers finish together
  - {name: sac, config: sac.yaml}
  - {name: td3, config: td3.yaml}
  - {name: ddpg, config: ddpg.yaml}
  - {name: baseline, controller: baseline}   # classical reference row of Table 5
overrides: []                   # key=value applied to every trial
quick:                          # --quick: the same pipeline on tiny budgets (a test runs it)
  seeds: [0]
  eval_episodes: 10
  runs_dir: ../runs/paper-quick
  results_dir: ../runs/paper-quick/results
  overrides:
    - train.total_steps=400
    - train.warmup_steps=200
    - train.eval_every=0
    - train.checkpoint_every=0
    - agent.hidden=[32, 32]
    - agent.batch_size=32
