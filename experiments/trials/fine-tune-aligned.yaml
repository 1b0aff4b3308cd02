# Not a study row: the fourth configuration tried for a robust precision row (issue 20), kept
# because it did not help and says how (docs/experiments-log.md, twelfth session). The
# sac-precision agent of the same seed (its run's last checkpoint, beside this run's directory)
# trained on for 60,000 steps, every training and evaluation lander drawn from
# experiments/dispersions/aligned.yaml (the nominal campaign without the misalignment). Under
# the whole nominal campaign, on 200 validation landers (seed 31337), it landed 33.5% (seed 0)
# and 45.5% (seed 1), against 39.5% and 45.5% for the sac-precision policies it started from.
#   python -m softland.train --config experiments/trials/fine-tune-aligned.yaml --seed 1 --run-dir runs/trials/fine-tune-aligned-seed1
# (needs the sac-precision run of that seed beside the run directory). The env mapping is
# experiments/scenarios/precision.yaml with the campaign added.
algo: sac
agent:
  hidden: [200, 200, 200]
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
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
  dispersions: ../dispersions/aligned.yaml
