# Trial (issue 20, fourteenth session): does a plan further from the thrust floor cut the attitude
# crashes under everything together? Each seed's sac-precision-robust agent (its run's last checkpoint,
# beside this run's directory) trained on for 30,000 steps on plans whose net thrust stays at least
# 20% above the least (plan_thrust_margin's lower bound 0.2 instead of 0.12), under the same
# campaign as the row (dispersions/aligned.yaml). docs/experiments-log.md, fourteenth session.
#   python -m softland.train --config experiments/trials/fine-tune-margin.yaml --seed 1 --run-dir runs/trials/fine-tune-margin-seed1
algo: sac
agent:
  hidden: [200, 200, 200]
  actor_lr: 3.0e-5
  critic_lr: 3.0e-5
  polyak: 0.995
  alpha: 0.05
  gamma: 0.99
  batch_size: 128
train:
  init_from: sac-precision-robust-seed{seed}
  total_steps: 30000
  warmup_steps: 5000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  seed: 0
env:
  reference: {mode: optimal, plan_thrust_margin: [0.2, 0.25], plan_position_gain: 0.2}
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: ../dispersions/aligned.yaml
