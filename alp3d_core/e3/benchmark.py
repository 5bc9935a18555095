"""The E3 benchmark: every variant over seeds x episodes, statistics and the results file.

The results file's shape is fixed by E3.md (other tools read it). Episodes may run in worker
processes; results are gathered in (variant, seed, episode) order, so ``--workers N`` writes
the same file as a serial run (apart from ``wall_time_s``).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from alp3d_core.config import AgentConfig, SceneConfig, config_from_dict, config_to_dict
from alp3d_core.e3.episode import EpisodeResult, StepResult, run_episode
from alp3d_core.e3.obstacles import task_of
from alp3d_core.e3.presets import additions_of
from alp3d_core.e3.protocol import EXTRA_THRESHOLDS, PAPER_TABLE1
from alp3d_core.e3.stats import mean_std, welch, wilson_interval
from alp3d_core.errors import ConfigError, choices
from alp3d_core.executors import Executor, LocalExecutor, TaskFailure

__all__ = ["BASELINES", "DEFAULT_VARIANTS", "run_e3", "run_episodes", "summarise",
           "variant_configs"]

DEFAULT_VARIANTS = ("greedy", "greedy-memory", "mcts-d1", "3d-alp")
BASELINES = ("greedy", "greedy-memory", "cem-memory")  # one-shot: they score candidates
Progress = Callable[[str, int, int], None]


def _episode_task(args: tuple[dict[str, Any], dict[str, Any], int, int]) -> dict[str, Any]:
    agent_dict, scene_dict, seed, episode = args
    cfg = config_from_dict(AgentConfig, agent_dict)
    scene_cfg = config_from_dict(SceneConfig, scene_dict)
    result = run_episode(cfg, seed, episode, scene_config=scene_cfg)
    return {"variant": cfg.variant, **result.to_dict()}


def _result_from_dict(variant: str, d: dict[str, Any]) -> EpisodeResult:
    steps = tuple(StepResult(**s) for s in d["steps"])
    return EpisodeResult(variant, d["seed"], d["episode"], steps, d.get("targets", {}),
                         d.get("obstacles", []))


def run_episodes(configs: dict[str, AgentConfig], seeds: Sequence[int], episodes: int, *,
                 scene_config: SceneConfig, workers: int = 1,
                 progress: Progress | None = None, executor: Executor | None = None,
                 errors: list[dict[str, Any]] | None = None) -> dict[str, list[EpisodeResult]]:
    """Run every (variant, seed, episode); results in that order for each variant. On
    ``executor`` (default: local processes, ``workers`` of them). An episode whose worker died
    twice is left out and described in ``errors``."""
    scene_dict = config_to_dict(scene_config)
    # Episode-major order: the variants of one episode run back to back in one worker, which
    # samples that episode's targets once. Results are regrouped by variant below.
    cfg_dicts = [config_to_dict(cfg) for cfg in configs.values()]
    tasks = [(c, scene_dict, int(s), e) for s in seeds for e in range(episodes) for c in cfg_dicts]
    runner = executor or LocalExecutor(workers, chunksize=len(cfg_dicts))
    finished = 0

    def done(_i: int, r: Any) -> None:
        nonlocal finished
        finished += 1
        if progress:
            progress(r["variant"] if isinstance(r, dict) else "error", finished, len(tasks))

    raw = runner.run(_episode_task, tasks, done)
    out: dict[str, list[EpisodeResult]] = {v: [] for v in configs}
    good = []
    for task, r in zip(tasks, raw):
        if isinstance(r, TaskFailure):
            if errors is not None:
                errors.append({"variant": task[0]["variant"], "seed": task[2],
                               "episode": task[3], "error": r.error})
        else:
            good.append(r)
    for r in sorted(good, key=lambda r: (list(configs).index(r["variant"]),
                                         list(seeds).index(r["seed"]), r["episode"])):
        out[r["variant"]].append(_result_from_dict(r["variant"], r))
    return out


def _per_seed(results: list[EpisodeResult], seeds: Sequence[int],
              pick: Callable[[StepResult], bool]) -> tuple[list[float], list[float],
                                                           list[list[float]]]:
    non_mem, mem, steps = [], [], []
    for s in seeds:
        eps = [r for r in results if r.seed == s]
        rows = np.array([[pick(st) for st in r.steps] for r in eps], dtype=np.float64)
        if rows.size == 0:
            continue
        non_mem.append(float(rows[:, :3].mean()))
        mem.append(float(rows[:, 3:].mean()))
        steps.append(rows.mean(axis=0).tolist())
    return non_mem, mem, steps


def _success_at(step: StepResult, threshold: float) -> bool:
    return step.success_at(threshold)


# Per-episode samples the comparisons test: the mean success over these steps (1-based).
_SAMPLES = {"non_mem": (1, 2, 3), "mem": (4, 5), "step5": (5,), "overall": (1, 2, 3, 4, 5)}


def _rate(values: list[float], res: list[EpisodeResult], steps: tuple[int, ...]) -> dict[str, Any]:
    """Mean ± population std of per-seed ``values``, and the 95% Wilson interval over every
    attempt of ``steps`` pooled."""
    hits = [st.success for r in res for st in r.steps if st.step in steps]
    out: dict[str, Any] = mean_std(values)
    ci = wilson_interval(sum(hits), len(hits))
    out["ci95"] = None if ci is None else [round(ci[0], 4), round(ci[1], 4)]
    return out


def _compute(res: list[EpisodeResult], cfg: AgentConfig | None) -> dict[str, Any]:
    """World-model calls per decision and per move, and the candidates a baseline scored."""
    steps = [st for r in res for st in r.steps]
    calls = sum(st.wm_calls for st in steps)
    decisions = sum(st.decisions for st in steps)
    moves = sum(st.moves for st in steps)
    out: dict[str, Any] = {
        "wm_calls": calls, "decisions": decisions, "moves": moves,
        "wm_calls_per_decision": calls / decisions if decisions else None,
        "wm_calls_per_move": calls / moves if moves else None}
    if cfg is not None and cfg.variant in BASELINES:
        out["candidates_per_decision"] = cfg.candidates_per_decision
    return out


def _perception(res: list[EpisodeResult]) -> dict[str, Any]:
    """How often the agent knew its goal while the goal was visible (steps 1-3)."""
    steps = [st for r in res for st in r.steps if not st.memory_required]
    decisions = sum(st.decisions for st in steps)
    unknown = sum(st.goal_unknown for st in steps)
    return {"visible_step_decisions": decisions, "goal_unknown": unknown,
            "goal_known_rate": (decisions - unknown) / decisions if decisions else None}


def _obstacle_block(res: list[EpisodeResult]) -> dict[str, Any] | None:
    """E3-O: success on the steps with a plate of their own and on the others, and contact
    with the plates (None on E3)."""
    if not any(r.obstacles for r in res):
        return None
    own = []  # (step, whether it has a plate of its own)
    for r in res:
        plated = {int(o[8]) for o in r.obstacles}
        own += [(st, st.step in plated) for st in r.steps]
    blocked = [st.success for st, b in own if b]
    free = [st.success for st, b in own if not b]
    steps = [st for st, _ in own]
    return {"plates_per_episode": float(np.mean([len(r.obstacles) for r in res])),
            "blocked_steps": len(blocked),
            "blocked_sr": float(np.mean(blocked)) if blocked else None,
            "free_sr": float(np.mean(free)) if free else None,
            "steps_with_contact": sum(st.contacts > 0 for st in steps),
            "contacts_per_step": float(np.mean([st.contacts for st in steps])),
            "max_penetration_m": max(st.penetration_m for st in steps)}


def _episode_means(res: list[EpisodeResult], steps: tuple[int, ...]) -> list[float]:
    return [float(np.mean([st.success for st in r.steps if st.step in steps])) for r in res]


def _compare(a: list[EpisodeResult], b: list[EpisodeResult]) -> dict[str, dict[str, Any]]:
    """Mean difference and Welch's test of per-episode success, ``a`` against ``b``."""
    out = {}
    for name, steps in _SAMPLES.items():
        x, y = _episode_means(a, steps), _episode_means(b, steps)
        test = welch(x, y)
        out[name] = {"delta": float(np.mean(x) - np.mean(y)) if x and y else None,
                     "p_value": test.p, "p_value_note": test.reason}
    return out


def summarise(results: dict[str, list[EpisodeResult]], seeds: Sequence[int],
              threshold_m: float,
              configs: dict[str, AgentConfig] | None = None) -> dict[str, dict[str, Any]]:
    """Per-variant statistics in the results-file shape (E3.md), plus extra thresholds,
    intervals, compute and perception accounting, and every pairwise comparison."""
    summary: dict[str, dict[str, Any]] = {}
    for variant, res in results.items():
        non_mem, mem, steps = _per_seed(res, seeds, lambda st: st.success)
        step_sr = np.mean(steps, axis=0).tolist() if steps else []
        extra = {}
        for thr in (threshold_m, *EXTRA_THRESHOLDS):
            nm, m, st = _per_seed(res, seeds, functools.partial(_success_at, threshold=thr))
            extra[f"{thr:g}"] = {"non_mem_sr": mean_std(nm), "mem_sr": mean_std(m),
                                 "step_sr": np.mean(st, axis=0).tolist() if st else []}
        overall = [float(np.mean(st)) for st in steps]
        summary[variant] = {
            "non_mem_sr": _rate(non_mem, res, _SAMPLES["non_mem"]),
            "mem_sr": _rate(mem, res, _SAMPLES["mem"]),
            "overall_sr": _rate(overall, res, _SAMPLES["overall"]),
            "step_sr": step_sr, "per_seed": {"non_mem_sr": non_mem, "mem_sr": mem},
            "success_at": extra,
            "mean_actions_per_step": float(np.mean([s.actions for r in res for s in r.steps])),
            "compute": _compute(res, (configs or {}).get(variant)),
            "perception": _perception(res),
            **({"obstacles": o} if (o := _obstacle_block(res)) is not None else {}),
            "vs": {o: _compare(res, results[o]) for o in results if o != variant},
            "episodes": [r.to_dict() for r in res],
        }
    for variant, s in summary.items():
        vs_greedy = s["vs"].get("greedy")
        if vs_greedy is None:  # greedy itself, or a run without greedy
            s["delta_vs_greedy"] = 0.0 if variant == "greedy" else None
            s["p_value_vs_greedy"] = s["p_value_note"] = None
        else:
            s["delta_vs_greedy"] = s["mem_sr"]["mean"] - summary["greedy"]["mem_sr"]["mean"]
            s["p_value_vs_greedy"] = vs_greedy["mem"]["p_value"]
            s["p_value_note"] = vs_greedy["mem"]["p_value_note"]
    return summary


def _matched(configs: dict[str, AgentConfig], n: int) -> dict[str, AgentConfig]:
    """The baselines given ``n`` candidates per decision."""
    return {v: dataclasses.replace(c, candidates=n) if v in BASELINES else c
            for v, c in configs.items()}


def run_e3(configs: dict[str, AgentConfig], *, seeds: Sequence[int], episodes: int,
           scene_config: SceneConfig | None = None, workers: int = 1, preset: str = "alp3d",
           match_compute: str | None = None, progress: Progress | None = None,
           executor: Executor | None = None) -> dict[str, Any]:
    """Run E3 and return the results document (E3.md's shape).

    With ``match_compute=V`` (a variant in ``configs``), V runs first, and greedy,
    greedy-memory and cem-memory then score as many candidates per decision as V made
    world-model calls per decision, on average over the run. ``executor``: where episodes run
    (default: ``workers`` local processes); an episode whose worker died twice is listed in
    ``errors`` and left out of the statistics.
    """
    scene_config = scene_config or SceneConfig()
    thresholds = {cfg.threshold_m for cfg in configs.values()}
    if len(thresholds) != 1:
        raise ValueError("all variants of one run must share the success threshold")
    threshold = thresholds.pop()
    if match_compute is not None and match_compute not in configs:
        raise ConfigError("run", "match_compute", match_compute, choices(configs))
    total = len(configs) * len(seeds) * episodes
    t0 = time.perf_counter()
    results: dict[str, list[EpisodeResult]] = {}
    errors: list[dict[str, Any]] = []
    matched = None
    if match_compute is not None:
        first = {match_compute: configs[match_compute]}
        results.update(run_episodes(first, seeds, episodes, scene_config=scene_config,
                                    workers=workers, executor=executor, errors=errors,
                                    progress=progress and _offset(progress, 0, total)))
        calls = _compute(results[match_compute], None)["wm_calls_per_decision"] or 1.0
        n = max(1, round(calls))
        configs = _matched(configs, n)
        matched = {"variant": match_compute, "wm_calls_per_decision": calls, "candidates": n}
    rest = {v: c for v, c in configs.items() if v not in results}
    done = total - len(rest) * len(seeds) * episodes
    results.update(run_episodes(rest, seeds, episodes, scene_config=scene_config,
                                workers=workers, executor=executor, errors=errors,
                                progress=progress and _offset(progress, done, total)))
    results = {v: results[v] for v in configs}
    wall = time.perf_counter() - t0
    variants = summarise(results, seeds, threshold, configs)
    failures = [
        {"variant": v, "seed": r.seed, "episode": r.episode, "step": st.step,
         "final_distance_m": st.final_distance_m, "memory_required": st.memory_required,
         **({"contacts": st.contacts} if r.obstacles else {})}
        for v, res in results.items() for r in res for st in r.steps if not st.success]
    return {
        "protocol": "E3",
        "config": {"task": task_of(scene_config), "preset": preset,
                   "scene": config_to_dict(scene_config),
                   "variants": {v: config_to_dict(c) for v, c in configs.items()},
                   "additions": {v: additions_of(c) for v, c in configs.items()},
                   "match_compute": matched, "workers": workers,
                   "executor": (executor or LocalExecutor(workers)).describe()},
        "threshold_m": threshold,
        "seeds": [int(s) for s in seeds],
        "episodes_per_seed": episodes,
        "variants": variants,
        "failures": failures,
        "errors": errors,
        "paper_table1": PAPER_TABLE1,
        "wall_time_s": wall,
    }


def _offset(progress: Progress, done: int, total: int) -> Progress:
    return lambda variant, k, n: progress(variant, done + k, total)


def variant_configs(base: AgentConfig, variants: Sequence[str]) -> dict[str, AgentConfig]:
    """One config per variant, all sharing ``base``'s settings (``mcts-d1`` has D=1)."""
    out = {}
    for v in variants:
        cfg = dataclasses.replace(base, variant=v)
        if v == "mcts-d1":
            cfg = dataclasses.replace(cfg, mcts=dataclasses.replace(cfg.mcts, depth=1))
        out[v] = cfg
    return out
