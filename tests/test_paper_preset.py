"""The paper preset is the paper's text: none of the project's additions, greedy with the
stated candidate count, targets known while visible; compute is counted and can be matched."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from alp3d_cli.main import main
from alp3d_core.config import AgentConfig, MCTSConfig, config_to_dict
from alp3d_core.e3.benchmark import run_e3, variant_configs
from alp3d_core.e3.factories import make_agent
from alp3d_core.e3.presets import ADDITIONS, PRESETS, additions_of, with_additions
from alp3d_core.e3.targets import episode_rng
from alp3d_core.errors import ConfigError
from alp3d_core.robot import E3Scene, KinematicBridge
from alp3d_core.scorers import Goal


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {prefix + k: v})
    return out


def test_paper_preset_enables_no_addition_and_defaults_enable_all() -> None:
    assert additions_of(PRESETS["paper"]) == dict.fromkeys(ADDITIONS, False)
    assert additions_of(PRESETS["alp3d"]) == dict.fromkeys(ADDITIONS, True)
    paper = PRESETS["paper"]
    assert paper.mcts.hold_when_no_gain is False
    assert paper.sampler.anchor_candidates is False
    assert paper.sampler.kind == "joint" and paper.stop_radius_m == 0.0
    assert (paper.mcts.depth, paper.mcts.branching, paper.mcts.c) == (2, 4, 0.02)
    assert paper.mcts.f1_max_q and paper.mcts.f2_reset_depths
    assert paper.mcts.f3_max_backup and paper.mcts.f4_small_c
    assert (paper.world_model, paper.scorer, paper.actions_per_step) == ("geometric", "exact", 10)
    # The defaults are the paper plus the additions: no other setting differs.
    a, b = _flat(config_to_dict(paper)), _flat(config_to_dict(PRESETS["alp3d"]))
    differ = {k for k in a if a[k] != b[k]}
    assert differ == {"mcts.hold_when_no_gain", "sampler.anchor_candidates", "sampler.kind",
                      "stop_radius_m"}
    # Switching every addition on turns the paper into the defaults, and back.
    assert with_additions(paper, on=ADDITIONS) == PRESETS["alp3d"]
    assert with_additions(PRESETS["alp3d"], off=ADDITIONS) == paper


@pytest.mark.parametrize(("reading", "depth", "expected"), [
    ("capacity", 2, 20), ("branching", 2, 4), ("capacity", 3, 84), (7, 2, 7)])
def test_greedy_scores_the_stated_number_of_candidates(
        scene: E3Scene, bridge: KinematicBridge, reading: str | int, depth: int,
        expected: int) -> None:
    paper = PRESETS["paper"]
    for variant in ("greedy", "greedy-memory", "cem-memory"):
        cfg = dataclasses.replace(paper, variant=variant, candidates=reading,
                                  mcts=dataclasses.replace(paper.mcts, depth=depth))
        assert cfg.candidates_per_decision == expected
        agent, _ = make_agent(cfg, scene=scene, bridge=bridge, rng=episode_rng(0, 0, 1))
        agent.reset(scene.home_q)
        goal = Goal(position=bridge.tcp(scene.home_q) + np.array([0.05, 0.05, -0.05]))
        for k in range(1, 4):
            agent.decide(goal)
            # CEM rounds its population up to a multiple of its rounds.
            per_round = -(-expected // cfg.cem_iterations) if variant == "cem-memory" else None
            want = max(2, per_round) * cfg.cem_iterations if per_round else expected
            assert agent.world_model_calls == k * want


def test_bad_candidate_reading_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match=r"candidates .*'capacity', 'branching' or an integer"):
        AgentConfig(candidates="twenty")


def test_visible_targets_are_known_in_nearly_every_decision() -> None:
    # Greedy knows only what the current frames show; the arm hides targets from some cameras.
    doc = run_e3(variant_configs(PRESETS["paper"], ["greedy"]), seeds=[0, 1], episodes=5,
                 workers=2)
    perception = doc["variants"]["greedy"]["perception"]
    assert perception["visible_step_decisions"] == 2 * 5 * 3 * 10
    assert perception["goal_known_rate"] >= 0.99


def test_compute_is_counted_and_matched(capsys: pytest.CaptureFixture[str]) -> None:
    base = dataclasses.replace(PRESETS["alp3d"], mcts=MCTSConfig(budget_sims=16))
    configs = variant_configs(base, ["greedy-memory", "3d-alp"])
    doc = run_e3(configs, seeds=[0], episodes=2, match_compute="3d-alp")
    tree = doc["variants"]["3d-alp"]["compute"]
    assert tree["decisions"] > 0 and tree["wm_calls"] > 0
    assert tree["wm_calls_per_decision"] == pytest.approx(tree["wm_calls"] / tree["decisions"])
    n = max(1, round(tree["wm_calls_per_decision"]))
    matched = doc["config"]["match_compute"]
    assert matched["variant"] == "3d-alp" and matched["candidates"] == n
    assert doc["config"]["variants"]["greedy-memory"]["candidates"] == n
    assert doc["variants"]["greedy-memory"]["compute"]["candidates_per_decision"] == n
    # A greedy-memory decision with a goal costs its candidates, plus at most two returns to
    # remembered anchors (the anchor-return addition is on in the defaults).
    steps = [st for ep in doc["variants"]["greedy-memory"]["episodes"] for st in ep["steps"]]
    for st in steps:
        planned = st["decisions"] - st["goal_unknown"]
        assert n * planned <= st["wm_calls"] <= (n + 2) * planned
    # From the command line, a matched variant not in --variants runs too.
    rc = main(["e3", "--variants", "greedy-memory", "--match-compute", "3d-alp", "--seeds", "0",
               "--episodes", "1", "--sims", "16", "--quiet"])
    assert rc == 0
    assert "baselines matched to 3d-alp" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "needle"), [
    (["--with", "teleport"], "--with: unknown addition 'teleport'"),
    (["--match-compute", "alphazero"], "--match-compute: unknown variant 'alphazero'"),
    (["--candidates", "0"], "candidates"),
])
def test_bad_switches_fail_in_one_line(args: list[str], needle: str,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["e3", "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
