import dataclasses

import pytest

from softland.scenario import ScenarioConfig, load_scenario


@pytest.fixture
def paper() -> ScenarioConfig:
    return load_scenario()


@pytest.fixture
def calm(paper) -> ScenarioConfig:
    """The paper scenario without wind, for physics checks."""
    return dataclasses.replace(paper, wind=dataclasses.replace(paper.wind, enabled=False))
