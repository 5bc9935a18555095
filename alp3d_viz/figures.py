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

__all__ = ["plot_e3", "success_chart"]

_STEPS = [step for step, _, _ in STEPS]
_MEMORY_SPAN = (min(s for s in _STEPS if is_memory_step(s)) - 0.5, max(_STEPS) + 0.5)


def plot_e3(doc: dict[str, Any], path: str | Path) -> None:
    """Per-step success of every variant with memory steps shaded (as the paper's Figure 2,
    bottom right), and the distribution of final distances."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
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
