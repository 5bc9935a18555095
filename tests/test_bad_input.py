"""Bad input gets one clear line and changes nothing: command-line values, GUI values however
they arrive (a raw websocket update sets a handle's value directly), and a failing episode
does not stop the live planner."""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from alp3d_core import AgentConfig, MCTSConfig
from alp3d_core.config import MAX_BRANCHING, MAX_BUDGET_SIMS, MAX_DEPTH, config_to_dict
from alp3d_viz.live.app import LiveApp
from tests.browser import free_port, wait_until

CASES = [
    (["e3", "--seeds", "-1"], "--seeds must be integers >= 0"),
    (["verify", "--seed", "-1"], "--seed must be an integer >= 0"),
    (["record", "--seed", "-1", "--out", "x.rrd"], "--seed must be an integer >= 0"),
    (["record", "--episode", "-1", "--out", "x.rrd"], "--episode must be an integer >= 0"),
    (["record", "--episodes", "0", "--out", "x.rrd"], "--episodes must be a positive integer"),
    (["live", "--seed", "-1"], "--seed must be an integer >= 0"),
    (["live", "--port", "70000"], "--port must be a port from 1 to 65535"),
    (["live", "--port", "-1"], "--port must be a port from 1 to 65535"),
    (["live", "--speed", "nan"], "--speed must be actions per second"),
    (["live", "--speed", "-1"], "--speed must be actions per second"),
    (["e3", "--workers", "100000"], "the CPU count"),
    (["e3", "--plot", "out.xyz"], "give a .png, .pdf or .svg file"),
    (["bench", "--readme", "missing.md"], "--readme missing.md: no such file"),
    (["bench", "--rss-minutes", "-1"], "--rss-minutes must be minutes from 0 to 600"),
    (["live", "--no-token"], "--no-token only makes sense with --expose"),
    (["calibrate-alpha", "--episodes", "0"], "--episodes must be a positive integer"),
    (["e3", "--sims", "1000000000000"], "MCTSConfig.budget_sims"),
    (["e3", "--depth", "40"], "MCTSConfig.depth = 40"),
    (["e3", "--out", "/dev/full"], "is not a regular file"),
    (["e3", "--out", "somewhere/"], "is a folder"),
    (["live", "--results", "."], "is a folder; give an E3 results file"),
    (["live", "--results", "five.json"], "is not an E3 results file"),
    (["live", "--results", "abc.json"], "is not an E3 results file"),
    (["inspect", "."], "is a folder; give a .rrd file"),
    (["verify", "--gl", "bogus"], "MUJOCO_GL='bogus' is not a rendering backend"),
]


@pytest.mark.parametrize(("args", "needle"), CASES)
def test_bad_command_line_gets_one_line(args: list[str], needle: str, tmp_path: Path) -> None:
    (tmp_path / "five.json").write_text('{"protocol": "E3", "failures": 5}')
    (tmp_path / "abc.json").write_text('["abc"]')
    gl = "egl"
    if args[1:] == ["--gl", "bogus"]:  # the environment, not a flag
        args, gl = args[:1], "bogus"
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    out = subprocess.run([sys.executable, "-m", "alp3d_cli", *args], capture_output=True,
                         text=True, cwd=tmp_path, timeout=120, check=False,
                         env={**os.environ, "MUJOCO_GL": gl})
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before  # nothing written


@pytest.fixture(scope="module")
def app() -> LiveApp:
    a = LiveApp(AgentConfig(mcts=MCTSConfig(budget_sims=32)), port=free_port(),
                start_playing=False)
    yield a
    a.close()



@pytest.mark.parametrize(("field", "value", "needle"), [
    ("seed", -1, "run.seed = -1"),
    ("episode", -3, "run.episode = -3"),
    ("budget", 1e12, "MCTSConfig.budget_sims"),
    ("c", math.nan, "MCTSConfig.c = nan"),
    ("depth", 99, "MCTSConfig.depth = 99"),
])
def test_raw_gui_values_are_refused_and_the_planner_goes_on(app: LiveApp, field: str,
                                                            value: float, needle: str) -> None:
    tab = app.planner_tab
    before = app.session.config, app.session.seed, app.session.episode
    original = getattr(tab, field).value
    getattr(tab, field).value = value  # what a raw websocket update does, past the page's clamps
    try:
        app._apply_settings()
        assert tab.message.content.startswith("not applied") and needle in tab.message.content
        assert (app.session.config, app.session.seed, app.session.episode) == before
    finally:
        getattr(tab, field).value = original
    cycles = app.session.status().cycles
    app.session.step("cycle")
    assert wait_until(lambda: app.session.status().cycles == cycles + 1)


def test_a_failing_episode_leaves_a_usable_paused_session(app: LiveApp) -> None:
    # Past every check (the way a bug would): the worker's episode fails at once.
    app.session.configure(app.session.config, seed=-5)
    assert wait_until(lambda: app.session.status().paused_reason.startswith("failed: ConfigError"))
    assert "run.seed = -5" in app.session.status().paused_reason
    assert not app.session.status().running
    app.session.restart(seed=0)
    app.session.step("cycle")
    assert wait_until(lambda: app.session.status().cycles >= 1 and app.session.seed == 0)


def test_the_tree_size_cap_holds_and_is_stated() -> None:
    cap = 5
    a = LiveApp(AgentConfig(mcts=MCTSConfig(budget_sims=32, max_nodes=cap)), port=free_port(),
                start_playing=False)
    try:
        sizes = []
        for k in range(1, 4):
            a.session.step("cycle")
            assert wait_until(lambda k=k: a.session.status().cycles == k)
            _serial, snap = a.session.snapshot()
            assert snap is not None
            sizes.append(snap.size)
        b = a.session.config.mcts.branching
        assert sizes[0] <= cap + b - 1 and sizes[-1] == sizes[0], sizes  # no growth past it
        assert wait_until(lambda: "tree-size cap reached" in a.status_md.content), \
            a.status_md.content
    finally:
        a.close()


def test_the_largest_allowed_settings_open_in_the_page() -> None:
    cfg = AgentConfig(mcts=MCTSConfig(depth=MAX_DEPTH, branching=MAX_BRANCHING,
                                      budget_sims=MAX_BUDGET_SIMS))
    a = LiveApp(cfg, port=free_port(), start_playing=False)
    try:
        tab = a.planner_tab
        assert (tab.depth.value, tab.branching.value, tab.budget.value) == (
            MAX_DEPTH, MAX_BRANCHING, MAX_BUDGET_SIMS)
        assert tab.values(a.session.config)[0] == a.session.config
    finally:
        a.close()


def _file_size_limit(limit: int) -> Callable[[], None]:
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


@pytest.mark.parametrize("args", [
    ["e3", "--variants", "greedy", "--seeds", "0", "--episodes", "1", "--quiet", "--out",
     "r.json"],
    ["verify", "--json", "r.json"],
])
def test_a_failed_write_leaves_the_old_file(args: list[str], tmp_path: Path) -> None:
    old = tmp_path / "r.json"
    old.write_text('{"old": true}')
    # A file-size limit makes the new file's write fail, as a full disk would.
    out = subprocess.run([sys.executable, "-m", "alp3d_cli", *args], capture_output=True,
                         text=True, cwd=tmp_path, timeout=300, check=False,
                         env={**os.environ, "MUJOCO_GL": "egl"},
                         preexec_fn=_file_size_limit(100))
    assert out.returncode == 2, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert "could not write" in last and "the old file, if any, is unchanged" in last, last
    assert "Traceback" not in out.stderr
    assert old.read_text() == '{"old": true}'
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]  # no temporary file left


def test_a_killed_record_leaves_the_old_recording(tmp_path: Path) -> None:
    old = tmp_path / "run.rrd"
    old.write_bytes(b"an older recording")
    proc = subprocess.Popen([sys.executable, "-m", "alp3d_cli", "record", "--out", str(old),
                             "--episodes", "3", "--quiet"], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    try:
        # Killed before its first step is complete (the file it writes exists from the start).
        assert wait_until((tmp_path / ".run.rrd.partial").exists, timeout=120, every=0.005)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert old.read_bytes() == b"an older recording"


def test_a_results_file_failure_with_a_bad_seed_is_refused(tmp_path: Path) -> None:
    results = tmp_path / "r.json"
    cfg = config_to_dict(AgentConfig())
    results.write_text(json.dumps({"protocol": "E3", "config": {"variants": {"3d-alp": cfg}},
                                   "failures": [{"variant": "3d-alp", "seed": -1,
                                                 "episode": 0, "step": 4}]}))
    a = LiveApp(AgentConfig(mcts=MCTSConfig(budget_sims=32)), port=free_port(),
                results=str(results), start_playing=False)
    try:
        before = a.session.seed, a.session.episode
        a.replay_failure(0)
        assert a.planner_tab.message.content.startswith("not replayed: the results file's")
        assert "seed = -1" in a.planner_tab.message.content
        assert (a.session.seed, a.session.episode) == before
        a.session.step("cycle")
        assert wait_until(lambda: a.session.status().cycles == 1)
    finally:
        a.close()


@pytest.mark.parametrize("doc", [
    '{"failures": 5}', '["abc"]', '[{}]', '{"a": 1}', '',
    '{"protocol": "E3", "failures": [], "config": []}',
    '{"protocol": "E3", "failures": [], "config": "paper"}',
    '{"protocol": "E3", "failures": [{"variant": "3d-alp"}], "config": {"variants": {}}}',
    '{"protocol": "E3", "failures": [], "config": {"variants": {"3d-alp": [1]}}}',
])
def test_results_files_of_any_other_shape_are_refused_in_one_line(doc: str,
                                                                  tmp_path: Path) -> None:
    path = tmp_path / "r.json"
    path.write_text(doc)
    out = subprocess.run([sys.executable, "-m", "alp3d_cli", "live", "--results", str(path),
                          "--port", str(free_port())], capture_output=True, text=True,
                         timeout=120, check=False, env={**os.environ, "MUJOCO_GL": "egl"})
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "is not an E3 results file" in lines[0], out.stderr
    assert "Traceback" not in out.stderr
