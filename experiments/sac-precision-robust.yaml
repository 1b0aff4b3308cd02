# SAC on the precision task, robust: each seed's sac-precision agent (its run's last
# checkpoint, beside this run's directory) trained on for 60,000 steps at a tenth of its learning
# rates, every training and evaluation lander drawn from experiments/dispersions/aligned.yaml (the
# nominal campaign without the misalignment, whose yaw torque a policy's thrust patterns mostly
# cannot cancel; docs/controllability.md). Chosen on validation landers among the configurations of
# docs/experiments-log.md (experiments/trials/).
#   python -m softland.train --config experiments/sac-precision-robust.yaml --seed 1 --run-dir runs/paper/sac-precision-robust-seed1
# (needs runs/paper/sac-precision-seed1 from the study).
algo: sac
agent:
  hidden: [200, 200, 200]
  actor_lr: 3.0e-5           # a tenth of sac-precision's: small steps from a policy that already lands
  critic_lr: 3.0e-5
  polyak: 0.995
  alpha: 0.05
  gamma: 0.99
  batch_size: 128
train:
  init_from: sac-precision-seed{seed}   # the sac-precision run of this seed, beside this run's directory
  total_steps: 60000
  warmup_steps: 5000        # the inherited agent fills the fresh buffer before any update
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # in-training evaluation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  seed: 0
env:
  reference: {mode: optimal, plan_thrust_margin: [0.12, 0.25], plan_position_gain: 0.2}
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: dispersions/aligned.yaml
