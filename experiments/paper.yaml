# The whole study: Tables 2-5 and Figures 5-8.  python -m softland.experiments experiments/paper.yaml
name: paper
seeds: [0, 1, 2]
workers: 2                      # trials in parallel, one torch thread each (the budget rows: two)
runs_dir: ../runs/paper         # one run directory per (trial, seed); reruns skip or resume them
results_dir: ../results         # report.md, figures, policies
eval_episodes: 100              # Table 5: landings per trained policy
eval_seed: 20211201             # Table 5 landers; disjoint from every training and in-training evaluation seed
tracking_scenario: scenarios/velocity_tracking.yaml   # Fig. 6
trials:                         # longest first, so parallel workers finish together
  - {name: sac, config: sac.yaml}
  - {name: td3, config: td3.yaml}
  - {name: ddpg, config: ddpg.yaml}
  # The same agents at the paper's own budget (1.1M env steps for SAC and TD3, 4.4M for DDPG):
  # docs/paper-notes.md derives it; 16 landers at once and two torch threads fit it in an hour a seed
  - {name: sac-budget, config: sac-budget.yaml}
  - {name: td3-budget, config: td3-budget.yaml}
  - {name: ddpg-budget, config: ddpg-budget.yaml}
  - {name: baseline, controller: baseline}   # classical reference row of Table 5
  - {name: observer, controller: observer}   # braking guidance and a disturbance observer: the robust classical anchor
  # Tuned rows: documented deviations from Tables 2-4 and from the paper scenario's unstated
  # choices (docs/paper-notes.md); how each was found, and what else was tried, is in
  # docs/experiments-log.md.
  - {name: sac-tuned, config: sac-tuned.yaml}
  - {name: td3-tuned, config: td3-tuned.yaml}
  - {name: ddpg-tuned, config: ddpg-tuned.yaml}
  # Precision rows: each lander tracks its own fuel-optimal plan and is paid for landing
  # on the target (experiments/scenarios/precision.yaml, docs/paper-notes.md).
  - {name: sac-precision, config: sac-precision.yaml}
  - {name: td3-precision, config: td3-precision.yaml}
  - {name: ddpg-precision, config: ddpg-precision.yaml}
  - {name: lcvx, controller: lcvx}   # the convex fuel-optimal controller, re-planned every second
  # Fast precision rows: 16 landers at once, batch 512, plans solved ahead on the other core
  - {name: sac-precision-fast, config: sac-precision-fast.yaml}
  - {name: td3-precision-fast, config: td3-precision-fast.yaml}
  - {name: ddpg-precision-fast, config: ddpg-precision-fast.yaml}
  # Robust rows: trained under experiments/dispersions/nominal.yaml; their Table 5 row is
  # flown under that campaign too (results/robustness.md has them nominal and per dispersion)
  - {name: sac-robust, config: sac-robust.yaml}
overrides: []                   # key=value applied to every trial, after its own
quick:                          # --quick: the same pipeline on tiny budgets (a test runs it)
  seeds: [0]
  eval_episodes: 4
  runs_dir: ../runs/paper-quick
  results_dir: ../runs/paper-quick/results
  overrides:
    - train.total_steps=300
    - train.warmup_steps=150
    - train.eval_every=0
    - train.selection.mode=last
    - train.selection.episodes=0
    - train.checkpoint_every=0
    - agent.hidden=[32, 32]
    - agent.batch_size=32
    - train.plan_workers=0        # starting worker processes costs more than a tiny run's plans
    - train.torch_threads=1       # two trials share the two cores
