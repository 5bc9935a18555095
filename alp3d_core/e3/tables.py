"""Terminal tables of an E3 results document (the figure is drawn by ``alp3d_viz.figures``)."""

from __future__ import annotations

import math
from typing import Any

from alp3d_core.e3.protocol import PAPER_TABLE1

__all__ = ["e3_table"]


def _ms(d: dict[str, Any] | None) -> str:
    if not d or d.get("mean") is None or math.isnan(d["mean"]):
        return "—"
    ci = d.get("ci95")
    tail = f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else ""
    return f"{d['mean']:.3f} ± {d['std']:.3f}{tail}"


def _p(s: dict[str, Any]) -> str:
    p, note = s.get("p_value_vs_greedy"), s.get("p_value_note")
    if p is not None and not (isinstance(p, float) and math.isnan(p)):
        return f"{p:.2g}"
    return f"n/a ({note})" if note else "—"


def _distance(ours: dict[str, Any], paper: tuple[float, float]) -> str:
    """Ours minus the paper's mean, and whether it is within max(2 sigma_paper, 0.10)."""
    d = ours["mean"] - paper[0]
    ok = abs(d) <= max(2 * paper[1], 0.10)
    return f"{d:+.3f} ({'within' if ok else 'outside'})"


def _fmt(x: float | None, sign: bool = False) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:+.3f}" if sign else f"{x:.3f}"


def e3_table(doc: dict[str, Any]) -> str:
    """Markdown tables: ours beside the paper's Table 1, per-step SR, thresholds, p-values."""
    matched = doc["config"].get("match_compute")
    task = doc["config"].get("task", "e3")
    lines = [f"{task.upper()}, {len(doc['seeds'])} seeds x {doc['episodes_per_seed']} "
             "episodes, success at "
             f"{doc['threshold_m'] * 100:g} cm, mean ± std over seeds (population std) "
             f"[95% Wilson interval over all step attempts]; preset "
             f"`{doc['config'].get('preset')}`" + (
                 f"; baselines matched to {matched['variant']}: {matched['candidates']} "
                 f"candidates per action" if matched else ""), "",
             "| variant | Non-Mem SR | Memory SR | Δ | Step 5 | paper Non-Mem | paper Memory "
             "| paper Δ | paper Step 5 | vs paper: Non-Mem, Memory |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for v, s in doc["variants"].items():
        p = PAPER_TABLE1.get(v) if task == "e3" else None  # the paper has no E3-O
        step5 = s["step_sr"][4] if len(s["step_sr"]) == 5 else None
        delta = None if v == "greedy" else s.get("delta_vs_greedy")
        if p:
            pcols = (f"{p['non_mem'][0]:.3f} ± {p['non_mem'][1]:.3f} | "
                     f"{p['mem'][0]:.3f} ± {p['mem'][1]:.3f} | {_fmt(p['delta'], True)} | "
                     f"{p['step5']:.3f} | {_distance(s['non_mem_sr'], p['non_mem'])}, "
                     f"{_distance(s['mem_sr'], p['mem'])}")
        else:
            pcols = "— | — | — | — | —"
        lines.append(f"| {v} | {_ms(s['non_mem_sr'])} | {_ms(s['mem_sr'])} | "
                     f"{_fmt(delta, True)} | {_fmt(step5)} | {pcols} |")
    lines += ["", "| variant | step 1 | step 2 | step 3 | step 4 | step 5 | SR@5cm "
              "(non-mem / mem) | SR@2.5cm | SR@2cm | p (Welch, mem vs greedy) | actions/step "
              "| WM calls/decision | goal known, steps 1-3 |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for v, s in doc["variants"].items():
        steps = " | ".join(_fmt(x) for x in s["step_sr"])
        at = s.get("success_at", {})
        cells = []
        for thr in ("0.05", "0.025", "0.02"):
            a = at.get(thr)
            cells.append("—" if a is None else
                         f"{a['non_mem_sr']['mean']:.3f} / {a['mem_sr']['mean']:.3f}")
        calls = (s.get("compute") or {}).get("wm_calls_per_decision")
        known = (s.get("perception") or {}).get("goal_known_rate")
        lines.append(f"| {v} | {steps} | {' | '.join(cells)} | {_p(s)} | "
                     f"{s.get('mean_actions_per_step', float('nan')):.1f} | {_fmt(calls)} | "
                     f"{_fmt(known)} |")
    if doc["config"].get("task") == "e3-o":
        lines += _obstacle_lines(doc)
    lines.append("")
    lost = doc.get("errors") or []
    if lost:
        lines.append(f"{len(lost)} episodes lost: their worker died twice (listed under "
                     "\"errors\" in the results file, left out of every figure above)")
    lines.append(f"{len(doc['failures'])} failed steps; wall time {doc['wall_time_s']:.1f} s")
    return "\n".join(lines)


def _obstacle_lines(doc: dict[str, Any]) -> list[str]:
    """E3-O: overall SR with its interval, SR on the steps a plate blocks and on the others,
    contacts, and each variant's overall-SR difference to every other (Welch p)."""
    lines = ["", "| variant | overall SR | blocked steps SR | other steps SR | plates/episode "
             "| steps with contact | deepest contact (mm) | overall Δ vs others (p) |",
             "|---|---|---|---|---|---|---|---|"]
    for v, s in doc["variants"].items():
        o = s.get("obstacles") or {}
        vs = "; ".join(f"{w}: {_fmt(c['overall']['delta'], True)} ({_pval(c['overall'])})"
                       for w, c in s.get("vs", {}).items())
        depth = o.get("max_penetration_m")
        lines.append(f"| {v} | {_ms(s['overall_sr'])} | {_fmt(o.get('blocked_sr'))} | "
                     f"{_fmt(o.get('free_sr'))} | {_fmt(o.get('plates_per_episode'))} | "
                     f"{o.get('steps_with_contact', '—')} | "
                     f"{'—' if depth is None else f'{depth * 1000:.1f}'} | {vs} |")
    return lines


def _pval(c: dict[str, Any]) -> str:
    p = c.get("p_value")
    return f"p={p:.3g}" if isinstance(p, (int, float)) else f"p n/a ({c.get('p_value_note')})"
