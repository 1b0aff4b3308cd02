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
  # Tuned rows: deviations from Tables 2-4, beside the paper-faithful rows (docs/experiments-log.md).
  # batch 128 halves the update cost; TD3/DDPG use the TD3 authors' noise levels instead of 0.02;
  # SAC tunes alpha towards entropy -6 instead of fixing it.
  - name: sac-tuned
    config: sac.yaml
    overrides: [agent.batch_size=128, agent.autotune=true]
  - name: td3-tuned
    config: td3.yaml
    overrides: [agent.batch_size=128, agent.exploration_noise=0.1, agent.policy_noise=0.2, agent.noise_clip=0.5]
  - name: ddpg-tuned
    config: ddpg.yaml
    overrides: [agent.batch_size=128, agent.exploration_noise=0.1]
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
