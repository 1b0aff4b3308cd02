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
  # Tuned rows: deviations from Tables 2-4, from Eq. (38) and from the paper scenario's unstated
  # reward and time-limit choices, beside the paper-faithful rows (docs/experiments-log.md,
  # docs/paper-notes.md). The observation also holds the position (Section 3.2 names it) and the
  # fuel left; reaching T_f is a failed landing (charged eta); the tracking weight beta is -1 per
  # m/s instead of -0.2; the delivered policy is the best of the in-training evaluations (50
  # landers every 5k steps, seeds disjoint from Table 5); batch 128; 100k steps (the goal's budget).
  # SAC and DDPG train their critics on 3-step returns (train.n_step=3) and choose their policy
  # among evaluations every 2k steps on 2000 fresh landers (train.select_episodes; seventh
  # session); TD3 with both did worse at 1e-4 (configuration X) and at 3e-4 (Y).
  # SAC and DDPG learn at 3e-4, TD3 at 1e-4 (Tables 2-4: 1e-3). TD3/DDPG explore with
  # sigma = 0.1 (the TD3 authors' level); TD3 smooths its targets (Eq. 17) with Table 3's
  # sigma2 = c = 0.02: the policy flies near the action bounds.
  # SAC without Eq. (38)'s quaternion (G) or with a linear learning-rate schedule (H) did worse
  # on the validation landers (docs/experiments-log.md, 2026-12-15 third session), and so did
  # 200 selection landers every 2.5k steps (I), 150k steps (K) and a weight-averaged actor (L)
  # (fourth session), and so did a graded touchdown reward (M), a squared throttle curve (N),
  # N without q, averaged and selected on 200 landers (O) and batch 256 (P) (fifth session), and
  # so did the position in the heading frame without q (Q), no q with the reference aimed at a
  # 1.35 m/s touchdown (R) and the attitude and rates scaled to dv_b's size (S) (sixth session),
  # and so did the fresh-lander choice alone (V); with 3-step returns (W) it validated best.
  - name: sac-tuned
    config: sac.yaml
    overrides: [train.total_steps=100000, agent.batch_size=128,
                train.keep_best=true, train.eval_every=2000, train.eval_episodes=50, train.select_episodes=2000, train.n_step=3,
                env.observation.position=true, env.observation.mass=true,
                env.sim.timeout=fail, env.reward.velocity=-1.0,
                agent.actor_lr=3e-4, agent.critic_lr=3e-4]
  - name: td3-tuned
    config: td3.yaml
    overrides: [train.total_steps=100000, agent.batch_size=128,
                train.keep_best=true, train.eval_every=5000, train.eval_episodes=50,
                env.observation.position=true, env.observation.mass=true,
                env.sim.timeout=fail, env.reward.velocity=-1.0,
                agent.exploration_noise=0.1, agent.policy_noise=0.02, agent.noise_clip=0.02, agent.actor_lr=1e-4, agent.critic_lr=1e-4]
  - name: ddpg-tuned
    config: ddpg.yaml
    overrides: [train.total_steps=100000, agent.batch_size=128,
                train.keep_best=true, train.eval_every=2000, train.eval_episodes=50, train.select_episodes=2000, train.n_step=3,
                env.observation.position=true, env.observation.mass=true,
                env.sim.timeout=fail, env.reward.velocity=-1.0,
                agent.exploration_noise=0.1, agent.actor_lr=3e-4, agent.critic_lr=3e-4]
overrides: []                   # key=value applied to every trial, after its own
quick:                          # --quick: the same pipeline on tiny budgets (a test runs it)
  seeds: [0]
  eval_episodes: 10
  runs_dir: ../runs/paper-quick
  results_dir: ../runs/paper-quick/results
  overrides:
    - train.total_steps=400
    - train.warmup_steps=200
    - train.eval_every=0
    - train.keep_best=false
    - train.select_episodes=0
    - train.checkpoint_every=0
    - agent.hidden=[32, 32]
    - agent.batch_size=32
