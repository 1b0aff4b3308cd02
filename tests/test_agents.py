"""Unit tests of DDPG, TD3 and SAC (Eqs. 14-17, 25-29), the buffer and Polyak averaging."""

import copy
import math

import numpy as np
import pytest
import torch

from softland.agents import DDPG, SAC, TD3, Batch, DDPGConfig, SACConfig, TD3Config
from softland.agents.networks import GaussianActor, polyak_update
from softland.buffers import ReplayBuffer

OBS, ACT, HID = 3, 2, (4,)


def _batch(n=5, seed=0):
    g = torch.Generator().manual_seed(seed)
    done = torch.tensor([0.0, 1.0, 0.0, 1.0, 0.0])[:n]
    return Batch(
        torch.randn(n, OBS, generator=g),
        torch.rand(n, ACT, generator=g) * 2 - 1,
        torch.randn(n, generator=g),
        torch.randn(n, OBS, generator=g),
        done,
    )


def _np_mlp(ensemble, member, x):
    """Forward pass written out in numpy: ReLU hidden layers, linear output."""
    ws = [w.detach().numpy()[member] for w in ensemble.weights]
    bs = [b.detach().numpy()[member, 0] for b in ensemble.biases]
    for i, (w, b) in enumerate(zip(ws, bs)):
        x = x @ w + b
        if i < len(ws) - 1:
            x = np.maximum(x, 0.0)
    return x


def _np_q(critics, member, obs, act):
    return _np_mlp(critics.net, member, np.concatenate([obs, act], 1))[:, 0]


def test_ddpg_target_by_hand():
    agent = DDPG(OBS, ACT, DDPGConfig(hidden=HID, gamma=0.9), seed=0)
    b = _batch()
    o2 = b.next_obs.numpy()
    a2 = np.tanh(_np_mlp(agent.actor_targ.net, 0, o2))
    y = b.rew.numpy() + 0.9 * (1 - b.done.numpy()) * _np_q(agent.critic_targ, 0, o2, a2)
    np.testing.assert_allclose(agent.target(b).numpy(), y, rtol=1e-5, atol=1e-6)
    # terminated rows do not bootstrap
    np.testing.assert_allclose(agent.target(b).numpy()[[1, 3]], b.rew.numpy()[[1, 3]], rtol=1e-6)


def test_td3_target_by_hand():
    agent = TD3(OBS, ACT, TD3Config(hidden=HID, gamma=0.8), seed=0)
    b = _batch()
    a2 = torch.rand(5, ACT) * 2 - 1
    o2 = b.next_obs.numpy()
    q = np.minimum(_np_q(agent.critic_targ, 0, o2, a2.numpy()), _np_q(agent.critic_targ, 1, o2, a2.numpy()))
    y = b.rew.numpy() + 0.8 * (1 - b.done.numpy()) * q
    np.testing.assert_allclose(agent.target(b, a2).numpy(), y, rtol=1e-5, atol=1e-6)


def test_sac_target_by_hand():
    agent = SAC(OBS, ACT, SACConfig(hidden=HID, gamma=0.7, alpha=0.3), seed=0)
    b = _batch()
    a2 = torch.rand(5, ACT) * 2 - 1
    logp = torch.randn(5)
    o2 = b.next_obs.numpy()
    q = np.minimum(_np_q(agent.critic_targ, 0, o2, a2.numpy()), _np_q(agent.critic_targ, 1, o2, a2.numpy()))
    y = b.rew.numpy() + 0.7 * (1 - b.done.numpy()) * (q - 0.3 * logp.numpy())
    np.testing.assert_allclose(agent.target(b, a2, logp).numpy(), y, rtol=1e-5, atol=1e-5)


def test_td3_smoothing_noise_is_clipped():
    cfg = TD3Config(hidden=HID, policy_noise=5.0, noise_clip=0.1)
    agent = TD3(OBS, ACT, cfg, seed=0)
    o2 = torch.randn(2000, OBS)
    clean = agent.actor_targ(o2)
    smoothed = agent.target_action(o2)
    diff = smoothed - clean
    assert smoothed.abs().max() <= 1.0
    inside = clean.abs() < 0.9  # away from the [-1, 1] clamp the difference is the clipped noise itself
    assert diff[inside].abs().max() <= 0.1 + 1e-6
    assert diff[inside].abs().max() > 0.099  # with sigma2 = 5 the clip is hit


def test_td3_delays_actor_and_target_updates():
    agent = TD3(OBS, ACT, TD3Config(hidden=HID, policy_delay=3), seed=0)
    b = _batch()
    actor0 = copy.deepcopy(agent.actor.state_dict())
    targ0 = copy.deepcopy(agent.critic_targ.state_dict())
    critic0 = copy.deepcopy(agent.critic.state_dict())
    for _ in range(2):  # updates 1 and 2: not delayed steps
        m = agent.update(b)
        assert "actor_loss" not in m
    for k, v in agent.actor.state_dict().items():
        assert torch.equal(v, actor0[k])
    for k, v in agent.critic_targ.state_dict().items():
        assert torch.equal(v, targ0[k])
    assert any(not torch.equal(v, critic0[k]) for k, v in agent.critic.state_dict().items())
    m = agent.update(b)  # update 3: actor and targets move
    assert "actor_loss" in m
    assert any(not torch.equal(v, actor0[k]) for k, v in agent.actor.state_dict().items())
    assert any(not torch.equal(v, targ0[k]) for k, v in agent.critic_targ.state_dict().items())


def test_sac_log_prob_matches_torch_distributions():
    actor = GaussianActor(OBS, ACT, HID, -20.0, 2.0, generator=torch.Generator().manual_seed(0))
    obs = torch.randn(64, OBS) * 3
    g = torch.Generator().manual_seed(1)
    act, logp = actor.sample(obs, g)
    mu, log_std = actor.distribution(obs)
    # the same noise draw gives u exactly (atanh(act) is ill-conditioned near +-1)
    xi = torch.randn(mu.shape, generator=torch.Generator().manual_seed(1))
    u = mu + log_std.exp() * xi
    tanh = torch.distributions.TanhTransform()
    base = torch.distributions.Normal(mu, log_std.exp()).log_prob(u).sum(-1)
    expected = base - tanh.log_abs_det_jacobian(u, torch.tanh(u)).sum(-1)
    np.testing.assert_allclose(logp.detach().numpy(), expected.detach().numpy(), rtol=1e-4, atol=1e-4)
    # and the packaged tanh-Normal agrees where atanh is well conditioned
    rows = (act.abs() < 0.99).all(-1)
    dist = torch.distributions.TransformedDistribution(torch.distributions.Normal(mu[rows], log_std[rows].exp()), [tanh])
    np.testing.assert_allclose(
        logp[rows].detach().numpy(), dist.log_prob(act[rows]).sum(-1).detach().numpy(), rtol=1e-3, atol=1e-3
    )
    assert rows.sum() > 10


def test_sac_actor_loss_does_not_reach_the_critics():
    agent = SAC(OBS, ACT, SACConfig(hidden=HID), seed=0)
    loss, _ = agent.compute_loss_pi(_batch().obs)
    loss.backward()
    assert all(p.grad is None for p in agent.critic.parameters())
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.actor.parameters())
    assert all(p.requires_grad for p in agent.critic.parameters())  # unfrozen afterwards


@pytest.mark.parametrize("target_entropy, direction", [(-100.0, -1), (100.0, +1)])
def test_sac_autotune_moves_alpha_the_right_way(target_entropy, direction):
    # entropy far above the target: alpha must fall; far below: alpha must rise
    agent = SAC(OBS, ACT, SACConfig(hidden=HID, autotune=True, alpha=0.1, target_entropy=target_entropy), seed=0)
    a0 = agent.alpha
    for _ in range(5):
        agent.update(_batch())
    assert (agent.alpha - a0) * direction > 0


def test_polyak_matches_formula():
    src, dst = torch.nn.Linear(3, 2), torch.nn.Linear(3, 2)
    before = [p.detach().clone() for p in dst.parameters()]
    polyak_update(dst, src, 0.9)
    for b, s, d in zip(before, src.parameters(), dst.parameters()):
        torch.testing.assert_close(d, 0.9 * b + 0.1 * s.detach())


def test_buffer_wraps_and_samples_only_filled_slots():
    buf = ReplayBuffer(1, 1, capacity=5, seed=0)
    buf.add(np.array([[1.0], [2.0]]), np.zeros((2, 1)), np.array([1.0, 2.0]), np.zeros((2, 1)), np.array([0, 1]))
    assert len(buf) == 2
    s = buf.sample(500)
    assert set(s.rew.tolist()) == {1.0, 2.0}
    buf.add(np.arange(3, 8)[:, None], np.zeros((5, 1)), np.arange(3, 8), np.zeros((5, 1)), np.zeros(5))
    assert len(buf) == 5 and buf.ptr == 2
    assert buf.rew.tolist() == [6.0, 7.0, 3.0, 4.0, 5.0]
    assert set(buf.sample(1000).rew.tolist()) == {3.0, 4.0, 5.0, 6.0, 7.0}
    assert buf.done.tolist()[:2] == [0.0, 0.0]
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(1, 1, 3).sample(1)


def test_buffer_memory_is_raw_float32_size():
    buf = ReplayBuffer(16, 6, capacity=1_000_000)
    assert buf.nbytes == 1_000_000 * ((16 + 16 + 6 + 1 + 1) * 4 + 1)  # 161 MB: float32 rows and the episode-end flag


def test_buffer_state_round_trip():
    a = ReplayBuffer(2, 1, capacity=10, seed=3)
    a.add(np.ones((4, 2)), np.ones((4, 1)), np.arange(4.0), np.ones((4, 2)), np.zeros(4))
    b = ReplayBuffer(2, 1, capacity=10, seed=99)
    b.load_state_dict(a.state_dict())
    assert torch.equal(a.sample(8).rew, b.sample(8).rew)
    c = ReplayBuffer(2, 1, capacity=10, seed=3, n_step=3)
    c.add(np.ones((4, 2)), np.ones((4, 1)), np.arange(4.0), np.ones((4, 2)), np.zeros(4), np.array([0, 1, 0, 0]))
    d = ReplayBuffer(2, 1, capacity=10, seed=3, n_step=3)
    d.load_state_dict(c.state_dict())
    assert d.end.tolist() == c.end.tolist() and torch.equal(c.sample(8).rew, d.sample(8).rew)


def test_n_step_returns_follow_each_env_and_stop_at_episode_ends():
    g, n = 0.9, 3
    buf = ReplayBuffer(1, 1, capacity=100, seed=0, n_step=n, gamma=g, num_envs=2)
    # two envs, rows interleaved (env 0, env 1) per step; obs = 10 * step + env, r = step + 1
    # env 0 terminates at step 1, env 1 is truncated at step 2; both go on to step 4
    term = {(1, 0)}
    trunc = {(2, 1)}
    for t in range(5):
        o = np.array([[10.0 * t], [10.0 * t + 1]])
        buf.add(o, np.zeros((2, 1)), np.array([t + 1.0, t + 1.0]), o + 5, np.array([(t, e) in term for e in (0, 1)]),
                np.array([(t, e) in trunc for e in (0, 1)]))
    b = buf.sample(4000)
    got = {float(o): (float(r), float(nx), float(d), float(k)) for o, r, nx, d, k in
           zip(b.obs[:, 0], b.rew, b.next_obs[:, 0], b.done, b.discount)}
    assert len(got) == 10
    expect = {
        0.0: (1 + g * 2, 15.0, 1.0, g**2),           # env 0: step 0, 1, then its episode terminated
        10.0: (2.0, 15.0, 1.0, g),
        20.0: (3 + g * 4 + g * g * 5, 45.0, 0.0, g**3),
        30.0: (4 + g * 5, 45.0, 0.0, g**2),            # the newest stored step cuts the window short
        40.0: (5.0, 45.0, 0.0, g),
        1.0: (1 + g * 2 + g * g * 3, 26.0, 0.0, g**3),  # env 1: truncated at step 2, bootstraps from there
        11.0: (2 + g * 3, 26.0, 0.0, g**2),
        21.0: (3.0, 26.0, 0.0, g),
        31.0: (4 + g * 5, 46.0, 0.0, g**2),
        41.0: (5.0, 46.0, 0.0, g),
    }
    for o, want in expect.items():
        np.testing.assert_allclose(got[o], want, rtol=1e-6, err_msg=f"obs {o}")
    one = ReplayBuffer(1, 1, capacity=100, seed=0)
    one.add(np.zeros((2, 1)), np.zeros((2, 1)), np.ones(2), np.zeros((2, 1)), np.zeros(2))
    assert one.sample(4).discount is None  # one step: the agents' own gamma, as before
    with pytest.raises(ValueError, match="n_step"):
        ReplayBuffer(1, 1, 10, n_step=0)


def test_every_target_bootstraps_with_the_batchs_n_step_discount():
    rng = np.random.default_rng(0)
    t = lambda *shape: torch.as_tensor(rng.normal(size=shape), dtype=torch.float32)  # noqa: E731
    base = Batch(t(5, OBS), t(5, ACT), t(5), t(5, OBS), torch.tensor([0.0, 1.0, 0.0, 0.0, 1.0]))
    discount = torch.tensor([0.9, 0.9, 0.81, 0.729, 0.5])
    nstep = base._replace(discount=discount)
    next_act, next_logp = t(5, ACT).clamp(-1, 1), t(5)
    for agent in (DDPG(OBS, ACT, DDPGConfig(hidden=HID)), TD3(OBS, ACT, TD3Config(hidden=HID)), SAC(OBS, ACT, SACConfig(hidden=HID))):
        extra = {SAC: (next_act, next_logp), TD3: (next_act,)}.get(type(agent), ())
        one, n = agent.target(base, *extra) - base.rew, agent.target(nstep, *extra) - base.rew
        torch.testing.assert_close(n, one * discount / agent.cfg.gamma)
        assert torch.all(n[base.done == 1] == 0)


def test_exploration_uses_the_agents_own_generator():
    a, b = SAC(OBS, ACT, SACConfig(hidden=HID), seed=4), SAC(OBS, ACT, SACConfig(hidden=HID), seed=4)
    obs = np.random.default_rng(0).normal(size=(3, OBS)).astype(np.float32)
    torch.manual_seed(123)
    x = a.act(obs)
    torch.manual_seed(456)
    np.testing.assert_array_equal(x, b.act(obs))
    assert np.abs(a.act(obs, deterministic=True)).max() <= 1.0


@pytest.mark.parametrize("algo", ["ddpg", "td3", "sac"])
def test_each_algorithm_learns_the_double_integrator(algo, tmp_path):
    from double_integrator import DoubleIntegrator, mean_return

    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    agent = {"hidden": [64, 64], "batch_size": 64, "gamma": 0.95}
    if algo == "ddpg":
        agent.update(exploration_noise=0.3, critic_lr=1e-3)
    if algo == "td3":
        agent.update(exploration_noise=0.3, policy_noise=0.2, noise_clip=0.5)
    if algo == "sac":
        agent.update(alpha=0.02)
    zero = mean_return(lambda o: np.zeros((len(o), 1), dtype=np.float32))
    learned = []
    steps = {"sac": 3000, "td3": 4000, "ddpg": 5000}[algo]  # where all of seeds 0-4 had learned (below)
    # eight landers collected together (one update per env step) for each algorithm, and SAC, the
    # cheapest to learn, one at a time too: the update is the same code whatever the lander count
    runs = ((0, 1), (1, 8)) if algo == "sac" else ((1, 8),)
    for seed, num_envs in runs:
        cfg = from_mapping(
            {
                "algo": algo,
                "agent": agent,
                "train": {"total_steps": steps, "warmup_steps": 500, "eval_every": 0, "checkpoint_every": 0, "log_every": 1000,
                          "seed": seed, "num_envs": num_envs},
            }
        )
        trainer = Trainer(cfg, tmp_path / f"seed{seed}", progress=False, env=DoubleIntegrator(num_envs))
        trainer.run()
        learned.append(mean_return(lambda o, learner=trainer.agent: learner.act(o, deterministic=True)))
    # Doing nothing scores about -14, a tuned PD law about -3.0, and an update that does not learn
    # (a wrong sign, a detached loss) scores -14 or far worse. Seeds 0-4 on the 2-core machine
    # (2026-12-16): SAC at 3000 steps -3.3 to -4.0, TD3 at 4000 -3.0 to -4.0, DDPG at 5000 -3.1
    # to -5.4; with eight envs (2026-12-18, seeds 0-4) SAC -3.2 to -3.5, TD3 -3.1 to -4.5, DDPG -3.1
    # to -4.3; so each run must beat -6, well clear of both noise and failure.
    assert zero < -12.0
    assert min(learned) > -6.0, (algo, zero, learned)


def test_same_seed_same_results(tmp_path):
    from double_integrator import DoubleIntegrator

    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    cfg = from_mapping(
        {"algo": "sac", "agent": {"hidden": [16], "batch_size": 8},
         "train": {"total_steps": 300, "warmup_steps": 100, "eval_every": 0, "checkpoint_every": 0}}
    )
    params = []
    for name in ("a", "b"):
        t = Trainer(cfg, tmp_path / name, progress=False, env=DoubleIntegrator())
        t.run()
        params.append([p.detach().clone() for p in t.agent.actor.parameters()])
    for x, y in zip(*params):
        assert torch.equal(x, y)


def test_log_std_clamp_bounds_sigma():
    actor = GaussianActor(OBS, ACT, HID, -3.0, 0.5)
    with torch.no_grad():
        for b in actor.heads.biases:
            b.fill_(100.0)
    _, log_std = actor.distribution(torch.randn(4, OBS))
    assert log_std.max().item() == pytest.approx(0.5)
    assert math.isfinite(actor.sample(torch.randn(4, OBS))[1].sum().item())
