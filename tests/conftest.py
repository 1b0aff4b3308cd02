import dataclasses
import os
import shutil
import tempfile
from pathlib import Path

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
    _seed_the_cache(config)
    from softland.env import kernel

    if kernel.AVAILABLE:
        import numpy as np

        from softland.env.vector import VectorLanderEnv
        from softland.scenario import load_dispersions

        nominal = load_scenario()
        for scenario in (nominal, dataclasses.replace(nominal, dispersions=load_dispersions("nominal"))):
            env = VectorLanderEnv(2, scenario, kernel="numba")
            env.reset(seed=0)
            env.step(np.zeros((2, 6), dtype=np.float32))  # one signature: kernel.KernelStep passes C-ordered arrays


SHIPPED_CACHE = Path(__file__).parent / "data" / "cache"  # the plans and fuel bounds the suite flies
CACHE_KINDS = ("plans", "bounds")


def _seed_the_cache(config) -> None:
    """Every process of the session (workers, and the programs tests start) gets one fresh
    ``SOFTLAND_CACHE``, seeded with the plans and fuel bounds the suite flies (``tests/data/cache``).

    From an empty cache the suite solved ~90 plans and a dozen bounds, ~45 s of its two cores. The
    shipped records are keyed and checked like any others (:class:`softland.checkpoint.KeyedRecords`):
    one of other inputs is solved again, never used. The user's own cache is neither read nor
    written. ``SOFTLAND_TEST_CACHE=rebuild`` starts from nothing and ships what the run solved."""
    cache = Path(tempfile.mkdtemp(prefix="softland-test-cache-"))
    rebuild = os.environ.get("SOFTLAND_TEST_CACHE") == "rebuild"
    for kind in CACHE_KINDS:
        if rebuild or not (SHIPPED_CACHE / kind).is_dir():
            (cache / kind).mkdir()
        else:
            shutil.copytree(SHIPPED_CACHE / kind, cache / kind)
    config._softland_cache = (cache, rebuild)
    os.environ["SOFTLAND_CACHE"] = str(cache)


def pytest_sessionfinish(session, exitstatus):
    cache, rebuild = getattr(session.config, "_softland_cache", (None, False))
    if cache is None:  # a worker's session, or no cache seeded
        return
    if rebuild and exitstatus == 0:
        for kind in CACHE_KINDS:
            shutil.rmtree(SHIPPED_CACHE / kind, ignore_errors=True)
            shutil.copytree(cache / kind, SHIPPED_CACHE / kind, ignore=shutil.ignore_patterns("*.tmp"))
    else:
        solved = {kind: [p for p in (cache / kind).glob("*.json") if not (SHIPPED_CACHE / kind / p.name).exists()]
                  for kind in CACHE_KINDS}
        if any(solved.values()):
            print(f"\nthe suite solved {' and '.join(f'{len(v)} {k}' for k, v in solved.items())} that tests/data/cache "
                  "lacks: ship them with `make test-cache`")
    shutil.rmtree(cache)


@pytest.fixture
def paper() -> ScenarioConfig:
    return load_scenario()


@pytest.fixture
def calm(paper) -> ScenarioConfig:
    """The paper scenario without wind, for physics checks."""
    return dataclasses.replace(paper, wind=dataclasses.replace(paper.wind, enabled=False))
