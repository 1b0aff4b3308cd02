# Not a study row: a trial for issue 20, item 5 (docs/experiments-log.md, thirteenth session).
# Does observing the previous action help a policy trained under the whole nominal campaign? The
# recipe of the first configuration tried for a robust precision row (sac-precision from scratch,
# every training and evaluation lander drawn from experiments/dispersions/nominal.yaml), with the
# policy's previous action appended to the observation: a policy that sees it can integrate, which
# a constant centre-of-mass or misalignment torque needs.
#   python -m softland.train --config experiments/trials/previous-action.yaml --seed 0 --run-dir runs/trials/previous-action-seed0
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
  total_steps: 100000
  warmup_steps: 5000
  n_step: 3
  eval_every: 5000
  eval_episodes: 50         # in-training evaluation landers of SeedSequence(1000003), disjoint from Table 5's
  selection: {mode: best_eval, episodes: 0}
  checkpoint_every: 10000
  seed: 0
env:                        # experiments/scenarios/precision.yaml, the memory and the campaign
  reference: {mode: optimal, plan_thrust_margin: [0.12, 0.25], plan_position_gain: 0.2}
  observation: {position: true, mass: true, plan: true, plan_error_scale: 3.0, previous_action: true}
  reward: {velocity: -0.5, position: -0.05, constant: 3.0, landing_error: -20.0}
  sim: {timeout: fail}
  dispersions: ../dispersions/nominal.yaml
