"""Gymnasium 1.x adapters over :class:`VectorLanderEnv` (needs the ``gym`` extra).

``gymnasium.make("softland/Lander6DOF-v0")`` gives :class:`LanderEnv` (one lander) in a
``TimeLimit`` of its scenario's T_f / dt steps;
``gymnasium.make_vec("softland/Lander6DOF-v0", num_envs=N)`` gives
:class:`LanderVectorEnv`, which steps all N landers in one batched call with
same-step autoreset. Both accept ``scenario=`` (a ScenarioConfig or a YAML path).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from softland.env.observation import observation_bound
from softland.env.outcome import Outcome, episode_steps
from softland.env.vector import ACT_DIM, VectorLanderEnv
from softland.env.wrappers import EpisodeStatistics
from softland.scenario import ScenarioConfig, load_scenario


def _scenario(scenario: ScenarioConfig | str | Path | None) -> ScenarioConfig:
    if scenario is None or isinstance(scenario, ScenarioConfig):
        return scenario if scenario is not None else load_scenario()
    return load_scenario(scenario)


def _spaces(core: VectorLanderEnv) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    bound = observation_bound(core.scenario)
    obs = gym.spaces.Box(-bound, bound, dtype=np.float32)
    act = gym.spaces.Box(-1.0, 1.0, shape=(core.act_dim,), dtype=np.float32)
    return obs, act


class LanderEnv(gym.Env):
    """One lander (``num_envs=1`` of the batched env). ``info`` carries each reward term and,
    at an episode end, ``outcome`` (an :class:`Outcome`, as the vector env's integer codes) and
    ``is_success`` (a soft landing), as Stable-Baselines3's success rate reads it. ``reset()``
    without a seed after an episode's end flies the lander the core's autoreset has drawn, so
    the landers come in the order of ``VectorLanderEnv(1)`` for the same seed.

    ``gymnasium.make`` builds it through :func:`make_lander_env`, whose ``TimeLimit`` follows the
    scenario's T_f."""

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 5}  # one frame per control period of 0.2 s

    def __init__(self, scenario: ScenarioConfig | str | Path | None = None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.core = VectorLanderEnv(1, _scenario(scenario))
        self.observation_space, self.action_space = _spaces(self.core)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.core.scenario.sim.dt}  # real time for this scenario
        self._renderer = self._window = None
        self._trail: list[np.ndarray] = []
        self._thrust, self._ended = np.zeros(ACT_DIM), False
        self._shown = None  # (state, time) of the frame to draw: an episode's last state, not its successor's first
        self._next_obs = None  # after an episode's end: the first observation of the lander the core reset to

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and self._next_obs is not None:  # the core's autoreset already drew the next lander
            obs = self._next_obs[None]
        else:
            obs, _ = self.core.reset(seed=seed)
        self._next_obs = None
        if self.render_mode is not None:
            self._trail, self._thrust, self._ended = [self.core.state[0, :3].copy()], np.zeros(ACT_DIM), False
            self._shown = (self.core.state[0].copy(), 0.0)
            if self.render_mode == "human":
                self.render()
        return obs[0], {}

    def step(self, action):
        a = np.asarray(action)
        if a.shape != (self.core.act_dim,):
            raise ValueError(f"action must have shape ({self.core.act_dim},), got {a.shape}")
        if self.render_mode is not None and self._ended:  # stepping on past an episode's end flies the core's fresh lander
            self._trail, self._ended = [self.core.state[0, :3].copy()], False
        obs, reward, terminated, truncated, info = self.core.step(a[None, :])
        done = bool(terminated[0] or truncated[0])
        self._next_obs = obs[0] if done else None
        out = {f"reward_{k}": float(v[0]) for k, v in info["reward_terms"].items()}
        out["thrust"] = info["thrust"][0].copy()
        if self.render_mode is not None:
            self._record_frame(out["thrust"], info, done)
        if done:
            obs = info["final_obs"]
            out["outcome"] = Outcome(int(info["outcome"][0]))
            out["is_success"] = out["outcome"] is Outcome.LANDED
            for k in ("landing_error", "touchdown_speed", "fuel_used", "flight_time"):
                out[k] = float(info[k][0])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), out

    def _record_frame(self, thrust: np.ndarray, info: dict, done: bool) -> None:
        """What the next frame draws, after a step."""
        self._thrust = thrust
        if done:  # the core has already reset this lander: show where the episode ended
            self._shown = (info["final_state"][0].copy(), float(info["flight_time"][0]))
            self._ended = True
        else:
            self._shown = (self.core.state[0].copy(), float(self.core.time[0]))
        self._trail.append(self._shown[0][:3].copy())
        if self.render_mode == "human":
            self.render()

    def render(self):
        """``rgb_array``: the frame (480, 720, 3) uint8 of the lander now; ``human``: shown in a window."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array' or 'human' to gymnasium.make")
            return None
        if self._shown is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            from softland.env.render import FrameRenderer

            self._renderer = FrameRenderer(self.core.scenario)
        state, time = self._shown
        frame = self._renderer.draw(state, self._thrust, np.array(self._trail), time)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            self._window = plt.figure("softland").add_subplot().imshow(frame)
            self._window.axes.set_axis_off()
        self._window.set_data(frame)
        plt.pause(1.0 / self.metadata["render_fps"])
        return None

    def close(self):
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window.figure)
            self._window = None


def make_lander_env(scenario: ScenarioConfig | str | Path | None = None, render_mode: str | None = None) -> gym.Env:
    """The registered entry point: one lander in a ``TimeLimit`` of its own scenario's T_f / dt steps.
    A limit fixed in the registry would cut every scenario with a longer T_f short, out of the env's sight
    (``gymnasium.make`` keeps its limit outside the env); this one makes ``env.spec.max_episode_steps``
    the scenario's. An explicit ``gymnasium.make(..., max_episode_steps=K)`` adds a ``TimeLimit`` of K
    steps outside it, as for any Gymnasium env."""
    env = LanderEnv(scenario, render_mode)
    return gym.wrappers.TimeLimit(env, episode_steps(env.core.scenario))


make_lander_env.metadata = LanderEnv.metadata  # gymnasium.make reads the creator's render modes (rgb_array_list, human)


class LanderVectorEnv(gym.vector.VectorEnv):
    """N landers in one batched call; same-step autoreset (``infos["final_obs"]`` where an episode ended)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, scenario: ScenarioConfig | str | Path | None = None, max_episode_steps: int | None = None,
                 **kwargs):
        if kwargs:
            raise TypeError(f"unexpected arguments: {sorted(kwargs)}")
        scenario = _scenario(scenario)
        if max_episode_steps is not None and max_episode_steps != episode_steps(scenario):
            raise ValueError(f"max_episode_steps={max_episode_steps}, but this scenario's episodes last T_f / dt = {episode_steps(scenario)} "
                             f"steps: pass max_episode_steps={episode_steps(scenario)} (the env ends every episode at T_f itself)")
        self.core = EpisodeStatistics(VectorLanderEnv(num_envs, scenario))
        self.num_envs, self._spec = num_envs, None
        self.single_observation_space, self.single_action_space = _spaces(self.core.env)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    @property
    def spec(self):
        """``gymnasium.make_vec``'s spec, with this scenario's T_f / dt as ``max_episode_steps`` (the registry fixes none)."""
        return None if self._spec is None else dataclasses.replace(self._spec, max_episode_steps=episode_steps(self.core.env.scenario))

    @spec.setter
    def spec(self, spec) -> None:
        self._spec = spec

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, _ = self.core.reset(seed=seed)
        return obs, {}

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.core.step(actions)
        done = terminated | truncated
        infos = {f"reward_{k}": v for k, v in info["reward_terms"].items()}
        infos["outcome"], infos["thrust"] = info["outcome"], info["thrust"]
        if done.any():
            infos["final_obs"] = info["final_obs"]
            infos["_final_obs"] = done
            infos["is_success"], infos["_is_success"] = info["outcome"] == Outcome.LANDED, done
            for k in ("episode_return", "episode_length", "landing_error", "fuel_used"):
                infos[k] = info[k]
        return obs, reward, terminated, truncated, infos
