"""The committed policies by name (softland.zoo): cards from the records, files checked by SHA-256."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from softland import zoo
from softland.zoo import cli as zoo_cli

ROOT = Path(__file__).resolve().parent.parent


def test_the_shipped_cards_are_the_study_records_cards(tmp_path, monkeypatch):
    import softland.evaluate

    def no_flight(*args, **kwargs):
        raise AssertionError("flew a policy whose Table 5 flight is committed")

    monkeypatch.setattr(softland.evaluate, "run_episodes", no_flight)
    written = zoo_cli.write_cards(out=tmp_path / "zoo.json")
    assert json.loads((tmp_path / "zoo.json").read_text()) == json.loads(zoo.CARDS.read_text())
    c = written["sac-tuned_seed0"]
    record = json.loads((ROOT / "results" / "trials" / "sac-tuned-seed0" / "result.json").read_text())
    assert (c["algo"], c["config"], c["table5"]["landed"]) == ("sac", "sac-tuned.yaml", record["result"]["table5"]["outcomes"]["landed"])
    assert c["sha256"] == record["result"]["policy_sha256"]
    assert written["sac-precision_seed0"]["task"] == "the precision task"
    # a policy no study row trained (fine-tuned under a campaign): its card comes from its committed flight
    robust = written["sac-precision-robust_seed1"]
    flight = json.loads((ROOT / "results" / "zoo" / "sac-precision-robust_seed1.json").read_text())
    assert flight["inputs"]["policy_sha256"] == robust["sha256"] and flight["inputs"]["scenario"]["dispersions"]["wet_mass_pct"] > 0
    assert (robust["config"], robust["init_from"], robust["table5"]["landed"]) == (
        "sac-precision-robust.yaml", "sac-precision-seed1", flight["result"]["outcomes"]["landed"])
    assert robust["task"] == "the precision task under a dispersion campaign"


def test_a_policy_loads_by_name_from_the_clone_or_a_download_whose_sha256_is_the_cards(tmp_path, monkeypatch, capsys):
    obs = np.zeros((2, 20), dtype=np.float32)  # sac-tuned observes position and mass too
    here = zoo.load("sac-tuned_seed0")
    monkeypatch.setattr(zoo, "CLONE_POLICIES", tmp_path / "no-clone")  # as outside a clone
    monkeypatch.setenv("SOFTLAND_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("SOFTLAND_ZOO_URL", raising=False)
    with pytest.raises(ValueError, match="SOFTLAND_ZOO_URL"):
        zoo.load("sac-tuned_seed0")
    served = tmp_path / "served"
    served.mkdir()
    shutil.copy(ROOT / "results" / "policies" / "td3-tuned_seed0.pt", served / "sac-tuned_seed0.pt")  # another policy under the name
    with pytest.raises(ValueError, match="is not the committed policy"):
        zoo.load("sac-tuned_seed0", url=served.as_uri())
    assert not (tmp_path / "cache" / "zoo" / "sac-tuned_seed0.pt").exists()
    shutil.copy(ROOT / "results" / "policies" / "sac-tuned_seed0.pt", served / "sac-tuned_seed0.pt")
    monkeypatch.setenv("SOFTLAND_ZOO_URL", served.as_uri())
    fetched = zoo.load("sac-tuned_seed0")
    np.testing.assert_array_equal(fetched(obs), here(obs))
    monkeypatch.setenv("SOFTLAND_ZOO_URL", (tmp_path / "gone").as_uri())
    np.testing.assert_array_equal(zoo.load("sac-tuned_seed0")(obs), here(obs))  # from the cache now
    assert zoo_cli.main(["sac-tuned_seed0"]) == 0 and "97/100 landed" in capsys.readouterr().out
    assert zoo_cli.main(["no-such-policy"]) == 2 and "the zoo has: sac_seed0" in capsys.readouterr().err
    # a committed policy's name wherever a policy file is taken (load_policy, and so every --policy)
    from softland.policy import load_policy

    monkeypatch.chdir(tmp_path)
    np.testing.assert_array_equal(load_policy("sac-tuned_seed0")(obs), here(obs))
    from softland.checkpoint import CheckpointError

    with pytest.raises((CheckpointError, OSError), match="no-such-policy"):
        load_policy("no-such-policy")
