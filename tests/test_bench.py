"""`alp3d bench --quick` runs and writes a well-formed JSON (it asserts no timing)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from alp3d_cli.main import main

pytestmark = pytest.mark.browser  # it connects a headless browser to the live debugger

KEYS = ("fk_us", "mj_kinematics_us", "sims_per_s_geometric", "cycle_ms_d2b4_geometric",
        "planning_frame_ms_mujoco", "node_ms_latent", "sink_ratio_rerun", "sink_ratio_viser",
        "rrd_bytes_per_episode", "e3_full_s_workers2", "machine", "live_rss_mb_max")


def test_quick_bench_writes_json(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n## Performance\n\n<!-- bench:start -->\nold\n<!-- bench:end -->\n")
    assert main(["bench", "--quick", "--rss-minutes", "0.2", "--json", str(out),
                 "--readme", str(readme)]) == 0
    r = json.loads(out.read_text())
    for key in KEYS:
        assert key in r, key
    for key in KEYS:
        if key in ("e3_full_s_workers2", "machine"):
            continue
        assert isinstance(r[key], (int, float)) and r[key] > 0, (key, r[key])
    assert r["e3_full_s_workers2"] is None  # quick: no full E3 run
    assert {"cpu", "cores", "date"} <= set(r["machine"])
    text = readme.read_text()
    assert "old" not in text and "| FK q -> c2w (bridge) |" in text
