"""The landers' state as one value, and the step as a function of it.

:class:`LanderState` is everything one control period reads and changes of N landers: the rigid
body and mass, each lander's clock, its wind, its dispersed parameters and failure, the
commands still on their way to the thrusters, what its observation remembers, and the plan it
tracks on the precision task. It is its own ``state_dict``. :func:`advance` is the
step: ``advance(physics, state, action) -> (state, StepOutput)``, the ``physics`` being a
:class:`~softland.env.kernel.KernelStep`, which holds the landers' nominal parameters. It never writes
into the state it is given: the body, clocks and delay queue it returns are new arrays, and a thruster
that sticks keeps its thrust in a new ``dispersed.stuck``.

Around it, :class:`~softland.env.vector.VectorLanderEnv` composes the layers: the observation's
memory (:class:`~softland.env.memory.ObservationMemory`), and the draws, dispersions and plans of
each reset with the same-step autoreset, which write the new episodes into the env's state in place.
The arrays a step does not change (the wind, the plans, the drawn dispersions and their noise tables,
N x T each) are shared between a state and the next, so a state kept past a reset is ``copy()``'d.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.env.dispersions import Dispersed, delayed
from softland.env.outcome import Ending
from softland.env.reference import PlanReference
from softland.env.wind import WindParams
from softland.sim.dynamics import LanderParams


class StepOutput(NamedTuple):
    """What one control period gives besides the new state."""

    obs: np.ndarray  # (N, frame) float32: Eq. (38) as the navigation reports it, before the memory layer
    reward: np.ndarray  # (N,)
    end: Ending
    terms: dict  # reward terms by name (softland.env.reward.REWARD_TERMS)
    mass_rate: np.ndarray  # (N,) kg/s
    thrust: np.ndarray  # (N, 6) N, what the thrusters gave


class LanderState(NamedTuple):
    """N landers at one instant."""

    body: np.ndarray  # (N, 14): position, velocity, quaternion, rates, mass (softland.sim.dynamics), columns contiguous
    time: np.ndarray  # (N,) s since each lander's episode began
    wind: WindParams | None  # each lander's gusts (None before the first reset)
    dispersed: Dispersed | None  # dispersions: each lander of the current episodes (None without)
    commands: np.ndarray | None  # dispersions.delay_steps: the commands still on their way (N, delay, act_dim)
    last_action: np.ndarray | None  # (N, act_dim): the policy's last action, clipped (observation.previous_action;
    # else zeros); None only from a checkpoint that predates it
    frames: np.ndarray | None  # observation.history: the last frames (N, history, frame) float32, newest first
    plan: PlanReference | None  # reference.mode optimal: each lander's plan for its episode
    disturbance: np.ndarray | None = None  # observation.disturbance: the estimate and the last frame's rates (N, 6)

    def copy(self) -> LanderState:
        return LanderState(self.body.copy(order="K"), *(_copy(x) for x in self[1:]))

    def state_dict(self) -> dict:
        """Plain data (what checkpoints hold)."""
        d = self.dispersed
        return {"state": self.body.copy(), "time": self.time.copy(), "wind": None if self.wind is None else [a.copy() for a in self.wind],
                "dispersed": None if d is None else _copy([d.wet_mass, list(d.params), *d[2:]]), "commands": _copy(self.commands),
                "last_action": self.last_action.copy(), "history": _copy(self.frames), "plan": None if self.plan is None else list(_copy(self.plan)),
                "disturbance": _copy(self.disturbance)}

    @classmethod
    def from_state_dict(cls, d: dict) -> LanderState:
        """The state of ``d`` (a checkpoint from before the previous action was remembered holds no
        ``last_action``: None here, for the env to fill)."""
        dispersed = None
        if d.get("dispersed") is not None:
            x = _copy(list(d["dispersed"]))
            dispersed = Dispersed(x[0], LanderParams(*x[1]), *x[2:])
        return cls(np.asfortranarray(d["state"]).copy(order="K"), d["time"].copy(),
                   None if d["wind"] is None else WindParams(*(a.copy() for a in d["wind"])), dispersed, _copy(d.get("commands")),
                   _copy(d.get("last_action")), _copy(d.get("history")),
                   None if d.get("plan") is None else PlanReference(*(a.copy() for a in d["plan"])), _copy(d.get("disturbance")))


def _copy(x):
    """A copy of nested tuples and lists of arrays (None and numbers stay)."""
    if x is None or isinstance(x, (float, int)):
        return x
    if isinstance(x, list):
        return [_copy(a) for a in x]
    if isinstance(x, tuple):
        return type(x)(*(_copy(a) for a in x))
    return x.copy()


def advance(physics, state: LanderState, action: np.ndarray) -> tuple[LanderState, StepOutput] | None:
    """One control period of ``action`` (N, act_dim) from ``state``: clipped to [-1, 1] and checked for
    NaN and inf by the caller, except that the step checks one without a delay queue
    itself and gives None for a NaN or inf (``state`` is then as it was).

    The delay queue takes ``action`` and hands on the command given ``delay_steps`` periods ago; a
    thruster that sticks when it fails keeps its thrust in a new ``dispersed``, not in ``state``'s."""
    dispersed, commands = state.dispersed, state.commands
    if commands is not None and commands.shape[1]:
        action, commands = delayed(commands, action, dispersed.delay)
    if dispersed is not None and physics.writes_stuck and np.isnan(dispersed.stuck).any():  # the kernels write a thruster's thrust when it sticks
        dispersed = dispersed._replace(stuck=dispersed.stuck.copy())
    out = physics(state.body, state.time, action, state.wind, state.plan, dispersed)
    if out is None:
        return None
    body, time, *rest = out
    # built whole rather than by _replace, which costs a single lander's step several microseconds
    return LanderState(body, time, state.wind, dispersed, commands, state.last_action, state.frames, state.plan, state.disturbance), StepOutput(*rest)
