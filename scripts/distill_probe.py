#!/usr/bin/env python
"""Issue 34, item 4: a probe of teacher-student distillation (DAgger, Ross, Gordon & Bagnell 2011).

The teacher is the observer controller on the RCS lander (softland.control.observer; privileged: it reads each
lander's truth and is told its delay). The student is the SAC actor network on the adaptive observation (position,
fuel, previous action, disturbance estimate; three frames) and sees its observation only.

Each round the landers fly the student's action (the teacher's with probability 0.7**round; round 0 the teacher's
alone) plus Gaussian noise of NOISE on every command (DART); the teacher labels every state visited, and the student
is fit to all labels so far: the mean squared error of the actions plus WCOL times that of the mean of the six
thrusts (the collective, which sets the descent); with LOW (m), half of each minibatch is drawn from the states
observed below that height. VTD (m/s) sets the teacher's touchdown speed, and NAVIGATED (a filter gain, 0 for
none) has it fly the state the navigation reports (scripts/navigated_observer_probe.py) instead of the truth; with
STOP=0 the student's observation lacks ``observation.stopping_speed``; with EXTRA=1 (and NAVIGATED) it also sees the
navigated teacher's filtered position and acceleration estimate, computed from its observations and the commands sent
(a learned controller on a classical navigation filter), and with EXTRA=2 the stopping speed of the filtered height
too. Inputs are standardised by round 0's data.
The student is saved to OUT after every round; ``--eval`` flies it on the 100 validation landers of seed 31337
under nothing dispersed, ``nominal.yaml`` and ``nominal.yaml`` with delay 1, and ``--fold`` writes it as a
softland-policy file with the standardisation folded into its first layer.

    CAMP=experiments/dispersions/nominal.yaml DELAYS=0,1 NOISE=0.1 WCOL=20 VTD=1.0 OUT=/tmp/student.pt \\
        python scripts/distill_probe.py 256 30 800      # landers per delay, rounds, updates per round (probe ev)
    python scripts/distill_probe.py --eval /tmp/student.pt
    python scripts/distill_probe.py --fold /tmp/student.pt /tmp/student_policy.pt
    python -m softland.evaluate --policy /tmp/student_policy.pt --episodes 100 --seed 31337 --dispersions nominal

A probe, not a library feature: docs/experiments-log.md ("Distilling the observer controller") has its results.
Minibatches come from a generator of seed SEED (0 unless set; it also seeds the network, the landers and the flights'
noise), so a rerun on the same machine with the same THREADS repeats them (the probes up to the thirtieth session's en
drew them unseeded: a rerun of those differs by that draw).
"""

import dataclasses
import os
import sys
import time

import numpy as np
import torch
from navigated_observer_probe import fly_validation, validation_campaigns  # scripts/, beside this one

from softland.agents import ALGORITHMS
from softland.control.navigated import Navigated
from softland.control.observer import ObserverController, ObserverGains
from softland.control.privileged import Privileged
from softland.env.observation import OBS_DIM, action_dim, observation_dim
from softland.env.outcome import Outcome
from softland.env.vector import VectorLanderEnv
from softland.policy import save_policy
from softland.scenario import load_dispersions, load_scenario

HEIGHT = OBS_DIM + 2  # the observed height's column: Eq. (38), then the position (x, y, h) / position_scale


def student_scenario(stop: bool = True):
    """The student's lander and observation, ``experiments/scenarios/rcs-student.yaml``; without
    ``observation.stopping_speed`` unless ``stop`` (probes A-E, which ran before it existed)."""
    sc = load_scenario("experiments/scenarios/rcs-student.yaml")
    return dataclasses.replace(sc, observation=dataclasses.replace(sc.observation, stopping_speed=stop))


def estimates(teacher, width: int = 6) -> np.ndarray:
    """The navigated teacher's filtered position / 100 m and acceleration estimate / g (N, 6), and with ``width`` 7 the
    stopping speed of the filtered height (as ``observation.stopping_speed``): with EXTRA=1 (or 2) the student sees them
    beside its observation, computed from its observations and the commands sent alone."""
    inner, r = teacher.inner, teacher.navigation.filtered
    cols = [r / 100.0, inner.acceleration.estimate / inner.gravity]
    if width == 7:
        cols.append(np.sqrt(2.0 * inner.gravity * np.maximum(r[:, 2:3], 0.0)) / 10.0)
    return np.concatenate(cols, axis=1).astype(np.float32)


class StudentWithEstimates(Privileged):
    """The student flown with a navigated teacher beside it for its estimates (its commands unused)."""

    def __init__(self, env, actor, mu, sd, gain, width):
        self.teacher, self.actor, self.mu, self.sd, self.width = Navigated(env, ObserverController(env), gain), actor, mu, sd, width

    def __call__(self, obs, truth):
        self.teacher(obs, truth)
        x = np.concatenate([obs.astype(np.float32), estimates(self.teacher, self.width)], axis=1)
        with torch.no_grad():
            action = self.actor((torch.as_tensor(x) - self.mu) / self.sd).numpy().astype(np.float64)
        self.teacher.sent[:, -1] = action
        return action


def new_actor(obs_dim, act_dim, seed: int = 0):
    spec = ALGORITHMS["sac"]
    cfg = spec.config(hidden=(200, 200, 200))
    return spec.agent.actor_network(obs_dim, act_dim, cfg, torch.Generator().manual_seed(seed)), cfg


def distill(landers: int, rounds: int, updates: int) -> None:
    torch.set_num_threads(int(os.environ.get("THREADS", "1")))
    low = float(os.environ.get("LOW", "0"))  # m: half of every minibatch from states below this height (0: none)
    campaign = load_dispersions(os.environ.get("CAMP", "experiments/dispersions/adaptive-training.yaml"))
    delays = [int(x) for x in os.environ.get("DELAYS", "0,1,2").split(",")]
    noise, wcol, lr = float(os.environ.get("NOISE", "0.1")), float(os.environ.get("WCOL", "20")), 1e-3
    stop = os.environ.get("STOP", "1") == "1"
    sc = student_scenario(stop)
    envs = [VectorLanderEnv(landers, dataclasses.replace(sc, dispersions=dataclasses.replace(campaign, delay_steps=d))) for d in delays]
    gains = ObserverGains(touchdown_speed=float(os.environ.get("VTD", ObserverGains.touchdown_speed)))
    gain = float(os.environ.get("NAVIGATED", "-1"))  # >= 0: the teacher flies the reported state, through a filter of this gain
    teachers = [ObserverController(e, gains) if gain < 0 else Navigated(e, ObserverController(e, gains), gain) for e in envs]  # one per delay
    extra = {"1": 6, "2": 7}.get(os.environ.get("EXTRA", ""), 0)
    assert not extra or gain >= 0, "EXTRA=1 takes its estimates from a navigated teacher (NAVIGATED >= 0)"
    seed = int(os.environ.get("SEED", "0"))  # the network's initialisation, the landers, the flights' noise, the minibatches
    actor, _ = new_actor(envs[0].obs_dim + extra, envs[0].act_dim, seed)
    mu, sd = torch.zeros(envs[0].obs_dim + extra), torch.ones(envs[0].obs_dim + extra)
    opt = torch.optim.Adam(actor.parameters(), lr=lr)
    starts = [e.reset(seed=10 + i + 1000 * seed) for i, e in enumerate(envs)]
    obs, truth = [s[0] for s in starts], [s[1]["truth"] for s in starts]
    seen, labels = [], []
    rng, draw = np.random.default_rng(seed), torch.Generator().manual_seed(seed)  # the flights' noise, the minibatches
    for k in range(rounds):
        beta = 0.7**k
        t0, landed, ended = time.time(), 0, 0
        for _ in range(150):
            for i, (env, teacher) in enumerate(zip(envs, teachers)):
                label = teacher(obs[i], truth[i])
                x_i = np.concatenate([obs[i].astype(np.float32), estimates(teacher, extra)], axis=1) if extra else obs[i].astype(np.float32)
                with torch.no_grad():
                    student = actor((torch.as_tensor(x_i) - mu) / sd).numpy().astype(np.float64)
                flown = np.where((rng.random(landers) < beta)[:, None], label, student)
                action = np.clip(flown + noise * rng.standard_normal(label.shape), -1, 1)
                teacher.sent[:, -1] = action  # the observer pairs each period with the command that acted
                seen.append(x_i)
                labels.append(label.astype(np.float32))
                obs[i], _, term, trunc, info = env.step(action)
                truth[i] = info["truth"]
                done = term | trunc
                ended += int(done.sum())
                landed += int((info["outcome"][done] == Outcome.LANDED).sum())
        t1 = time.time()
        x, y = torch.as_tensor(np.concatenate(seen)), torch.as_tensor(np.concatenate(labels))
        if k == 0:
            mu[:], sd[:] = x.mean(0), x.std(0).clamp_min(1e-3)
        near = torch.nonzero(x[:, HEIGHT] * sc.observation.position_scale < low).flatten() if low > 0 else None
        for g in opt.param_groups:
            g["lr"] = lr * 0.9**k
        for _ in range(updates):
            j = torch.randint(0, len(x), (2048,), generator=draw) if near is None or len(near) == 0 else \
                torch.cat([torch.randint(0, len(x), (1024,), generator=draw), near[torch.randint(0, len(near), (1024,), generator=draw)]])
            err = actor((x[j] - mu) / sd) - y[j]
            loss = (err**2).mean() + wcol * (err[:, :6].mean(1) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        print(f"round {k} beta {beta:.3f} landed {landed}/{ended} samples {len(x)} loss {loss.item():.4f} "
              f"flown {t1 - t0:.1f}s fit {time.time() - t1:.1f}s", flush=True)
        torch.save({"actor": actor.state_dict(), "mu": mu, "sd": sd, "stop": torch.tensor(stop), "round": torch.tensor(k),
                    "extra": torch.tensor(extra), "gain": torch.tensor(gain)},
                   os.environ.get("OUT", "/tmp/student.pt"))  # every round: a stopped probe keeps its last student


def evaluate_student(src: str) -> None:
    """The student flown on the 100 validation landers of seed 31337: nothing dispersed, nominal.yaml, and it with
    delay 1 (what ``--fold`` and three ``softland.evaluate --dispersions`` runs give, in one call)."""
    d = torch.load(src, weights_only=True)  # a student file is data: tensors only

    extra = int(d.get("extra", 0))

    def make_policy(env):
        actor, _ = new_actor(env.obs_dim + extra, env.act_dim)
        actor.load_state_dict(d["actor"])
        if extra:
            return StudentWithEstimates(env, actor, d["mu"], d["sd"], float(d["gain"]), extra)

        def policy(obs):
            with torch.no_grad():
                return actor((torch.as_tensor(obs, dtype=torch.float32) - d["mu"]) / d["sd"]).numpy().astype(np.float64)
        return policy

    fly_validation(student_scenario(bool(d["stop"])), make_policy, validation_campaigns()[:3])


def fold_policy(src: str, dst: str) -> None:
    """The student with x' = (x - mu) / sd folded into its first layer (x' @ w + b), as a softland-policy file."""
    d = torch.load(src, weights_only=True)  # a student file is data: tensors only
    if int(d.get("extra", 0)):
        raise SystemExit("a student with EXTRA=1 estimates flies beside its navigated teacher: --eval it; it folds into no policy file")
    sc = student_scenario(bool(d["stop"]))
    obs_dim, act_dim = observation_dim(sc), action_dim(sc)
    actor, cfg = new_actor(obs_dim, act_dim)
    actor.load_state_dict(d["actor"])
    mu, sd = d["mu"].double(), d["sd"].double()
    with torch.no_grad():
        w, b = actor.heads.weights[0], actor.heads.biases[0]  # (2, in, h), (2, 1, h)
        w64 = w.double() / sd[None, :, None]
        b.copy_((b.double() - torch.einsum("i,nih->nh", mu, w64)[:, None, :]).float())
        w.copy_(w64.float())
    save_policy(actor, "sac", cfg, obs_dim, act_dim, sc, None, dst)


if __name__ == "__main__":
    if sys.argv[1] == "--eval":
        evaluate_student(sys.argv[2])
    elif sys.argv[1] == "--fold":
        fold_policy(sys.argv[2], sys.argv[3])
    else:
        distill(*(int(a) for a in sys.argv[1:4]))
