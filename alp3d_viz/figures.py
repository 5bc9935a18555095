"""Figures of E3 results (matplotlib): the per-step success plot with the final distances,
and the small success chart the live debugger shows."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import matplotlib as mpl

mpl.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray
from PIL import Image

from alp3d_core.e3.protocol import STEPS, is_memory_step

__all__ = ["plot_e3", "plot_sweep", "success_chart"]

_STEPS = [step for step, _, _ in STEPS]
_MEMORY_SPAN = (min(s for s in _STEPS if is_memory_step(s)) - 0.5, max(_STEPS) + 0.5)


def plot_e3(doc: dict[str, Any], path: str | Path) -> None:
    """Per-step success of every variant with memory steps shaded (as the paper's Figure 2,
    bottom right), and the distribution of final distances; for E3-O also overall success
    with its 95% interval beside success on the steps a plate blocks and on the rest."""
    e3o = doc["config"].get("task") == "e3-o"
    fig, axes = plt.subplots(1, 3 if e3o else 2, figsize=(16 if e3o else 11, 4))
    ax1, ax2 = axes[0], axes[1]
    ax1.axvspan(*_MEMORY_SPAN, color="#f59e0b", alpha=0.15, label="memory required")
    for v, s in doc["variants"].items():
        ax1.plot(_STEPS, s["step_sr"], marker="o", label=v)
    ax1.set_xticks(_STEPS)
    ax1.set_xlim(0.5, len(_STEPS) + 0.5)
    ax1.set_ylim(-0.03, 1.03)
    ax1.set_xlabel("E3 step")
    ax1.set_ylabel(f"success rate (≤ {doc['threshold_m'] * 100:g} cm)")
    ax1.set_title("Per-step success")
    ax1.legend(fontsize=8)
    for v, s in doc["variants"].items():
        d = [st["final_distance_m"] * 100 for ep in s["episodes"] for st in ep["steps"]]
        ax2.hist(d, bins=40, range=(0, 80), histtype="step", label=v)
    ax2.axvline(doc["threshold_m"] * 100, color="k", ls="--", lw=1)
    ax2.set_xlabel("final TCP distance to goal (cm)")
    ax2.set_ylabel("steps")
    ax2.set_yscale("log")
    ax2.set_title("Final distances")
    ax2.legend(fontsize=8)
    if e3o:
        _plot_obstacles(axes[2], doc)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_obstacles(ax: Any, doc: dict[str, Any]) -> None:
    names = list(doc["variants"])
    x = np.arange(len(names))
    overall = [doc["variants"][v]["overall_sr"] for v in names]
    mean = np.array([o["mean"] for o in overall])
    ci = np.array([o.get("ci95") or [m, m] for o, m in zip(overall, mean)])
    ax.bar(x - 0.27, mean, 0.27, yerr=np.abs(ci.T - mean), capsize=3, label="all steps")
    for k, (key, label) in enumerate((("blocked_sr", "steps with a plate"),
                                      ("free_sr", "other steps"))):
        vals = [(doc["variants"][v].get("obstacles") or {}).get(key) for v in names]
        ax.bar(x + 0.27 * k, [np.nan if v is None else v for v in vals], 0.27, label=label)
    ax.set_xticks(x, names, rotation=20, fontsize=8)
    ax.set_ylim(0, 1.03)
    ax.set_ylabel("success rate")
    ax.set_title("E3-O: overall (95% interval) and by plate")
    ax.legend(fontsize=8)


def plot_sweep(summary: dict[str, Any], path: str | Path) -> None:
    """Overall success (95% interval) against the first swept setting: one line per variant
    and per value of the other settings."""
    rows = summary["configurations"]
    axis = next(iter(rows[0]["settings"]), None) if rows else None
    fig, ax = plt.subplots(figsize=(7, 4))
    lines: dict[str, list[tuple[Any, float, float, float]]] = {}
    for k, row in enumerate(rows):
        x = row["settings"].get(axis, k) if axis else k
        rest = ", ".join(f"{n}={v}" for n, v in row["settings"].items() if n != axis)
        for v, s in row["variants"].items():
            o = s["overall_sr"]
            lo, hi = o.get("ci95") or [o["mean"], o["mean"]]
            lines.setdefault(f"{v} {rest}".strip(), []).append((x, o["mean"], lo, hi))
    numeric = all(isinstance(p[0], (int, float)) for pts in lines.values() for p in pts)
    labels = sorted({p[0] for pts in lines.values() for p in pts}, key=str)
    for label, pts in lines.items():
        xs = [p[0] if numeric else labels.index(p[0]) for p in pts]
        m = np.array([p[1] for p in pts])
        err = np.abs(np.array([[p[2] for p in pts], [p[3] for p in pts]]) - m)
        ax.errorbar(xs, m, yerr=err, marker="o", capsize=3, label=label)
    if not numeric:
        ax.set_xticks(range(len(labels)), [str(v) for v in labels])
    ax.set_xlabel(axis or "configuration")
    ax.set_ylabel("overall success rate (all steps)")
    ax.set_ylim(-0.03, 1.03)
    task = summary["sweep"].get("task", "e3").upper()
    ax.set_title(f"{task}: success against {axis or 'configuration'} (95% intervals)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def success_chart(table: dict[str, list[float]]) -> NDArray[np.uint8]:
    """A small per-step success chart (variant -> success per step) as an RGB image."""
    fig, ax = plt.subplots(figsize=(4.2, 2.6), dpi=100)
    ax.axvspan(*_MEMORY_SPAN, color="#f59e0b", alpha=0.15)
    for v, rates in table.items():
        ax.plot(_STEPS, rates, marker="o", label=v)
    ax.set_xticks(_STEPS)
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("E3 step (shaded: memory)")
    ax.set_ylabel("success")
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB"))
