"""Terminal tables of an E3 results document (the figure is drawn by ``alp3d_viz.figures``)."""

from __future__ import annotations

import math
from typing import Any

from alp3d_core.e3.protocol import PAPER_TABLE1

__all__ = ["e3_table"]


def _ms(d: dict[str, float] | None) -> str:
    if not d or d.get("mean") is None or math.isnan(d["mean"]):
        return "—"
    return f"{d['mean']:.3f} ± {d['std']:.3f}"


def _fmt(x: float | None, sign: bool = False) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:+.3f}" if sign else f"{x:.3f}"


def e3_table(doc: dict[str, Any]) -> str:
    """Markdown tables: ours beside the paper's Table 1, per-step SR, thresholds, p-values."""
    lines = [f"E3, {len(doc['seeds'])} seeds x {doc['episodes_per_seed']} episodes, success at "
             f"{doc['threshold_m'] * 100:g} cm, mean ± std over seeds (population std); "
             f"preset `{doc['config'].get('preset')}`", "",
             "| variant | Non-Mem SR | Memory SR | Δ | Step 5 | paper Non-Mem | paper Memory "
             "| paper Δ | paper Step 5 |", "|---|---|---|---|---|---|---|---|---|"]
    for v, s in doc["variants"].items():
        p = PAPER_TABLE1.get(v)
        step5 = s["step_sr"][4] if len(s["step_sr"]) == 5 else None
        delta = None if v == "greedy" else s.get("delta_vs_greedy")
        if p:
            pcols = (f"{p['non_mem'][0]:.3f} ± {p['non_mem'][1]:.3f} | "
                     f"{p['mem'][0]:.3f} ± {p['mem'][1]:.3f} | {_fmt(p['delta'], True)} | "
                     f"{p['step5']:.3f}")
        else:
            pcols = "— | — | — | —"
        lines.append(f"| {v} | {_ms(s['non_mem_sr'])} | {_ms(s['mem_sr'])} | "
                     f"{_fmt(delta, True)} | {_fmt(step5)} | {pcols} |")
    lines += ["", "| variant | step 1 | step 2 | step 3 | step 4 | step 5 | SR@5cm "
              "(non-mem / mem) | SR@2.5cm | SR@2cm | p (Welch, mem vs greedy) | actions/step |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v, s in doc["variants"].items():
        steps = " | ".join(_fmt(x) for x in s["step_sr"])
        at = s.get("success_at", {})
        cells = []
        for thr in ("0.05", "0.025", "0.02"):
            a = at.get(thr)
            cells.append("—" if a is None else
                         f"{a['non_mem_sr']['mean']:.3f} / {a['mem_sr']['mean']:.3f}")
        p = s.get("p_value_vs_greedy")
        pv = "—" if p is None or (isinstance(p, float) and math.isnan(p)) else f"{p:.2g}"
        lines.append(f"| {v} | {steps} | {' | '.join(cells)} | {pv} | "
                     f"{s.get('mean_actions_per_step', float('nan')):.1f} |")
    lines.append("")
    lines.append(f"{len(doc['failures'])} failed steps; wall time {doc['wall_time_s']:.1f} s")
    return "\n".join(lines)
