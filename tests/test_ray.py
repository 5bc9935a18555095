"""The Ray executor on a local 2-CPU cluster: the same results as a serial local run, sweeps
that resume, a killed worker retried, and a clear line when Ray is missing."""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from alp3d_cli.main import main
from alp3d_core import AgentConfig
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.sweep import Sweep, run_sweep
from alp3d_core.executors import LocalExecutor, RayExecutor, TaskFailure

ray = pytest.importorskip("ray")  # the cluster extra; the test command installs it


@pytest.fixture(scope="module")
def cluster() -> Iterator[RayExecutor]:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             configure_logging=False,
             runtime_env={"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}})
    # This module's helpers travel by value: Ray's workers need not import the tests.
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        yield RayExecutor(num_cpus=2)
    finally:
        ray.shutdown()


def _small() -> dict[str, AgentConfig]:
    base = dataclasses.replace(AgentConfig(), actions_per_step=3)
    return variant_configs(base, ["greedy", "3d-alp"])


def _comparable(doc: dict[str, Any]) -> dict[str, Any]:
    out = dict(doc)
    out.pop("wall_time_s")
    out["config"] = {k: v for k, v in doc["config"].items() if k not in ("executor", "workers")}
    return out


def test_ray_results_equal_a_serial_local_run(cluster: RayExecutor) -> None:
    serial = run_e3(_small(), seeds=[0, 1], episodes=2, executor=LocalExecutor(1))
    on_ray = run_e3(_small(), seeds=[0, 1], episodes=2, executor=cluster)
    assert on_ray["config"]["executor"]["name"] == "ray"
    assert on_ray["errors"] == [] and serial["failures"]  # there are failures to compare
    assert _comparable(on_ray) == _comparable(serial)


def test_a_sweep_of_two_depths_writes_two_files_and_resumes(cluster: RayExecutor,
                                                             tmp_path: Path) -> None:
    sweep = Sweep([{"depth": 1}, {"depth": 2}], ["3d-alp"], [0], 1,
                  base=dataclasses.replace(AgentConfig(), actions_per_step=2))
    summary = run_sweep(sweep, tmp_path, executor=cluster)
    files = sorted(p.name for p in tmp_path.glob("*.json"))
    assert files == ["depth-1.json", "depth-2.json", "summary.json"]
    assert [r["settings"] for r in summary["configurations"]] == [{"depth": 1}, {"depth": 2}]
    stamps = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("depth-*.json")}
    skipped: list[str] = []
    again = run_sweep(sweep, tmp_path, executor=cluster, on_skip=skipped.append)
    assert skipped == ["depth-1", "depth-2"]
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("depth-*.json")} == stamps
    assert again["configurations"] == summary["configurations"]


def _die_once(marker: str) -> str:
    """Kill this worker process the first time; succeed on the retry."""
    if not os.path.exists(marker):
        Path(marker).touch()
        os._exit(1)
    return "done on the retry"


def _die_always(_: str) -> str:
    os._exit(1)


def test_a_killed_worker_is_retried_once_then_recorded(cluster: RayExecutor,
                                                        tmp_path: Path) -> None:
    marker = str(tmp_path / "died")
    assert cluster.run(_die_once, [marker]) == ["done on the retry"]
    assert os.path.exists(marker)
    out = cluster.run(_die_always, ["x", "y"])
    assert all(isinstance(o, TaskFailure) for o in out)
    assert [o.index for o in out] == [0, 1]


def test_without_ray_the_ray_executor_says_how_to_install_it(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    assert main(["e3", "--executor", "ray", "--episodes", "1", "--seeds", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'alp3d[cluster]'" in err[0]
