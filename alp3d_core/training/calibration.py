"""Calibrating the anchor blend (paper Eq. 2): real wrist frames along held-out E3 episodes,
and the drift of the predicted latent at the end of step 5 for each alpha."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import AgentConfig
from alp3d_core.e3.episode import EpisodeRunner
from alp3d_core.e3.protocol import STEPS
from alp3d_core.events import BaseSink, Event, RealFrame
from alp3d_core.world_models.latent.model import LatentWorldModel, blend

__all__ = ["calibration_traces", "drift_at_step5"]

F64 = NDArray[np.float64]
Trace = list[tuple[F64, NDArray[np.uint8]]]


class _WristFrames(BaseSink):
    """Keeps the real wrist frames (c2w, RGB) of an episode."""

    wants_frames = True

    def __init__(self, into: Trace) -> None:
        self.into = into

    def handle(self, event: Event) -> None:
        if isinstance(event, RealFrame) and event.camera == "wrist" and event.rgb is not None:
            self.into.append((event.c2w.copy(), event.rgb.copy()))


def calibration_traces(episodes: int, seed: int) -> list[Trace]:
    """Real wrist frames (c2w, RGB) at every decision point of held-out E3 episodes, driven by
    the 3d-alp agent on the geometric oracle."""
    traces = []
    for ep in range(episodes):
        trace: Trace = []
        runner = EpisodeRunner(AgentConfig(), 20_000 + seed, ep, sinks=[_WristFrames(trace)])
        for st in STEPS:
            runner.run_step(*st)
        runner.finish()
        traces.append(trace)
    return traces


def drift_at_step5(wm: LatentWorldModel, traces: list[Trace],
                   alpha: float | None) -> float:
    """Anchor drift at the end of step 5: the latent predicted for the last real wrist pose,
    from the reference kept along the trajectory (blended with ``alpha``, or the first frame
    alone when None), against the encoder's latent of the real frame there (relative L2)."""
    errors = []
    for trace in traces:
        z0 = wm.encode(trace[0][1])
        wm.z_ref, wm.c2w_ref = z0, trace[0][0]
        for c2w, rgb in trace[1:-1]:
            if alpha is not None:
                wm.z_ref, wm.c2w_ref = blend(wm.encode(rgb), wm.z_ref, alpha), c2w
        c2w_end, rgb_end = trace[-1]
        pred = wm.predict(c2w_end[None])[0]
        true = wm.encode(rgb_end)
        errors.append(float(np.linalg.norm(pred - true) / (np.linalg.norm(true) + 1e-8)))
    return float(np.mean(errors))
