"""softland: learning planetary soft landing (Xu, Chen, Bai, Sensors 2021).

``import softland`` registers the Gymnasium id ``softland/Lander6DOF-v0`` when
gymnasium is installed (the ``gym`` extra).
"""

from softland.env import VectorLanderEnv
from softland.env.outcome import Outcome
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
        gymnasium.register(  # no max_episode_steps here: the entry point's TimeLimit is each scenario's T_f / dt
            id="softland/Lander6DOF-v0",
            entry_point="softland.env.gym:make_lander_env",
            vector_entry_point="softland.env.gym:LanderVectorEnv",
        )


_register_gymnasium()
