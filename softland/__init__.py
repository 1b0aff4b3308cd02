"""softland: learning planetary soft landing (Xu, Chen, Bai, Sensors 2021).

``import softland`` registers the Gymnasium id ``softland/Lander6DOF-v0`` when
gymnasium is installed (the ``gym`` extra).
"""

from softland.env import Outcome, VectorLanderEnv
from softland.scenario import ScenarioConfig, load_scenario
from softland.version import __version__

__all__ = ["Outcome", "ScenarioConfig", "VectorLanderEnv", "load_policy", "load_scenario", "__version__"]


def load_policy(path):
    """A trained policy: a policy file, or ``policy.pt`` inside a run directory
    (:func:`softland.policy.load_policy`; it imports torch, which ``import softland`` alone does not)."""
    from softland.policy import load_policy as load

    return load(path)


def _register_gymnasium() -> None:
    try:
        import gymnasium
    except ImportError:
        return
    if "softland/Lander6DOF-v0" not in gymnasium.registry:
        from softland.env.vector import episode_steps

        _paper = load_scenario()
        gymnasium.register(
            id="softland/Lander6DOF-v0",
            entry_point="softland.env.gym:LanderEnv",
            vector_entry_point="softland.env.gym:LanderVectorEnv",
            max_episode_steps=episode_steps(_paper),  # the env itself ends every episode at T_f
        )


_register_gymnasium()
