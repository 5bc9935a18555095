"""The E3 runner: results-file schema, workers equal serial, statistics, argument errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from alp3d_cli.main import main
from alp3d_core.config import AgentConfig, MCTSConfig
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.stats import mean_std, welch, wilson_interval

BASE = AgentConfig(mcts=MCTSConfig(budget_sims=16))


def _check_schema(doc: dict) -> None:
    assert doc["protocol"] == "E3"
    for key in ("config", "threshold_m", "seeds", "episodes_per_seed", "variants", "failures",
                "wall_time_s"):
        assert key in doc
    for v in doc["variants"].values():
        for key in ("non_mem_sr", "mem_sr"):
            assert {"mean", "std"} <= set(v[key])
        assert len(v["step_sr"]) == 5
        assert "delta_vs_greedy" in v and "p_value_vs_greedy" in v
        for ep in v["episodes"]:
            assert {"seed", "episode", "steps"} <= set(ep)
            for st in ep["steps"]:
                assert {"step", "success", "final_distance_m", "min_distance_m", "actions",
                        "memory_required"} <= set(st)
    for f in doc["failures"]:
        assert {"variant", "seed", "episode", "step"} <= set(f)
        assert f["variant"] in doc["config"]["variants"]  # the config to replay it exactly


def test_tiny_run_writes_schema(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    rc = main(["e3", "--variants", "greedy,3d-alp", "--seeds", "0", "--episodes", "2",
               "--sims", "16", "--out", str(out), "--quiet"])
    assert rc == 0
    doc = json.loads(out.read_text())
    _check_schema(doc)
    assert doc["seeds"] == [0] and doc["episodes_per_seed"] == 2
    assert len(doc["variants"]["3d-alp"]["episodes"]) == 2


def test_workers_equal_serial() -> None:
    configs = variant_configs(BASE, ["greedy", "mcts-d1"])
    serial = run_e3(configs, seeds=[0, 1], episodes=1, workers=1)
    parallel = run_e3(configs, seeds=[0, 1], episodes=1, workers=2)
    assert parallel["config"]["executor"] == {"name": "local", "workers": 2}
    for doc in (serial, parallel):
        doc.pop("wall_time_s")
        doc["config"].pop("workers")
        doc["config"].pop("executor")
    assert json.dumps(serial, sort_keys=True) == json.dumps(parallel, sort_keys=True)


def test_statistics_on_hand_computed_examples() -> None:
    assert mean_std([0.5, 0.7, 0.9]) == pytest.approx({"mean": 0.7, "std": math.sqrt(0.08 / 3)})
    # Welch by hand: means 2 and 5, variances 1 and 4 (n=3): t = -3 / sqrt(5/3) = -2.3238,
    # dof = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = 2.9412; two-sided p = 0.1046.
    assert welch([1, 2, 3], [3, 5, 7]).p == pytest.approx(0.1046, abs=5e-4)
    # One constant sample is fine: means 1 and 2/3, standard error sqrt(0 + (1/3)/3) = 1/3,
    # t = 1 with 2 degrees of freedom: p = 0.4226.
    assert welch([1, 1, 1], [0, 1, 1]).p == pytest.approx(0.4226, abs=5e-4)
    # Both constant: the statistic is 0/0; the p-value is not defined, never 0 or 1.
    for a, b, word in (([1, 1, 1], [1, 1, 1], "equal"), ([0, 0, 0], [1, 1, 1], "different")):
        test = welch(a, b)
        assert test.p is None and "constant" in test.reason and word in test.reason
        assert test.text().startswith("n/a (")
    assert welch([1], [0, 1]).p is None
    # Wilson's 95% interval by hand (z = 1.95996): 0 of 10 gives [0, z^2 / (10 + z^2)] =
    # [0, 0.2775]; 5 of 10 gives 0.5 -+ 0.2634.
    lo, hi = wilson_interval(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-9) and hi == pytest.approx(0.2775, abs=5e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=5e-4)
    assert wilson_interval(0, 0) is None


@pytest.mark.parametrize(("args", "needle"), [
    (["--variants", "greedy,alphazero"], "unknown 'alphazero'"),
    (["--seeds", "0,one"], "--seeds must be comma-separated integers"),
    (["--episodes", "-3"], "--episodes must be a positive integer"),
    (["--out", "/nonexistent-folder/r.json"], "does not exist"),
    (["--depth", "0"], "MCTSConfig.depth = 0"),
])
def test_bad_arguments_fail_before_work(args: list[str], needle: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["e3", "--quiet", *args])
    assert rc == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
