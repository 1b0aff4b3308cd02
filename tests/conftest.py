import dataclasses
import os

import pytest

from softland.scenario import ScenarioConfig, load_scenario


def pytest_configure(config):
    """One torch thread a process, and the numba step compiled once before the workers start.

    The suite runs two workers on two cores. A torch product on two threads beside a busy core
    waits on its other thread: a committed policy's 25-lander flight took 0.12 s on one thread and
    6.3 s on two beside a training run. The processes the tests start inherit OMP_NUM_THREADS.

    From a fresh clone every worker and every subprocess that steps a lander would otherwise compile
    the numba step at the same time (about 12 s each on the 2-core machine) before the first of them
    could write numba's cache."""
    os.environ["OMP_NUM_THREADS"] = "1"
    import torch

    torch.set_num_threads(1)
    if hasattr(config, "workerinput"):  # an xdist worker: the controller has done it
        return
    from softland.env import kernel

    if kernel.step_kernel is not None:
        import numpy as np

        from softland.env.vector import VectorLanderEnv
        from softland.scenario import load_dispersions

        nominal = load_scenario()
        for scenario in (nominal, dataclasses.replace(nominal, dispersions=load_dispersions("nominal"))):
            env = VectorLanderEnv(2, scenario, kernel="numba")
            env.reset(seed=0)
            env.step(np.zeros((2, 6), dtype=np.float32))  # one signature: kernel.CompiledStep passes C-ordered arrays


@pytest.fixture
def paper() -> ScenarioConfig:
    return load_scenario()


@pytest.fixture
def calm(paper) -> ScenarioConfig:
    """The paper scenario without wind, for physics checks."""
    return dataclasses.replace(paper, wind=dataclasses.replace(paper.wind, enabled=False))
