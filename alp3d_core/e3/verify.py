"""``alp3d verify``: the paper's Phase 0-1 checks (§4.2), with our figures beside the paper's.

* Phase 0, path independence: one configuration is reached along several different joint
  paths, through the bridge (whose MuJoCo data carries state from call to call) and the
  simulator; the wrist frame rendered at the resulting anchor must be the same every time
  (SSIM and exact pixel equality; paper: SSIM 1.000).
* Phase 1, kinematic bridge: FK's c2w against MuJoCo's own wrist-camera pose over random
  configurations (paper: 0.00 deg, pass <= 5 deg), the latency of one FK call (paper: 0.5 ms),
  and scoring monotonicity along a straight approach (Spearman of score vs -distance;
  paper: 1.00).
* Render cost of one planning frame and of one real RGB-D-segmentation frame.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.stats import spearmanr

from alp3d_core.e3.targets import sample_targets
from alp3d_core.geometry import so3_angle_deg
from alp3d_core.robot.bridge import KinematicBridge
from alp3d_core.robot.scene import build_scene
from alp3d_core.robot.simulator import Simulator
from alp3d_core.scorers import ExactScorer, Goal, HybridScorer
from alp3d_core.world_models import GeometricOracle, MuJoCoWorldModel

__all__ = ["run_verify", "ssim"]

PAPER = {"ssim": 1.000, "bridge_angular_error_deg": 0.00, "bridge_latency_us": 500.0,
         "monotonicity": 1.00}
PASS = {"bridge_angular_error_deg": 0.01, "bridge_position_error_m": 1e-4}


def ssim(a: NDArray[np.uint8], b: NDArray[np.uint8]) -> float:
    """Structural similarity of two RGB images (grey level, Gaussian window sigma 1.5)."""
    x = a.astype(np.float64).mean(axis=2)
    y = b.astype(np.float64).mean(axis=2)
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    mx, my = ndimage.gaussian_filter(x, 1.5), ndimage.gaussian_filter(y, 1.5)
    sxx = ndimage.gaussian_filter(x * x, 1.5) - mx * mx
    syy = ndimage.gaussian_filter(y * y, 1.5) - my * my
    sxy = ndimage.gaussian_filter(x * y, 1.5) - mx * my
    s = ((2 * mx * my + c1) * (2 * sxy + c2)) / ((mx * mx + my * my + c1) * (sxx + syy + c2))
    return float(s.mean())


def _time_us(fn: Any, arg: Any, n: int) -> float:
    for _ in range(min(200, n)):
        fn(arg)
    t = time.perf_counter()
    for _ in range(n):
        fn(arg)
    return (time.perf_counter() - t) / n * 1e6


def run_verify(*, seed: int = 0, paths: int = 5, configs: int = 200,
               latency_calls: int = 20000) -> dict[str, Any]:
    """Run every check; returns the figures (the JSON of ``alp3d verify --json``)."""
    scene = build_scene()
    bridge = KinematicBridge(scene)
    rng = np.random.default_rng(seed)
    targets = sample_targets(scene, seed, 0, bridge)

    # Phase 0: path independence.
    wm = MuJoCoWorldModel(scene, hw=scene.config.real_hw)
    wm.set_belief(targets.positions)
    sim = Simulator(scene, targets.positions)
    q_goal = bridge.clip(scene.home_q + rng.normal(0.0, 0.25, 7))
    imagined, real, anchors = [], [], []
    for _ in range(paths):
        waypoints = [bridge.clip(scene.home_q + rng.normal(0.0, 0.4, 7)) for _ in range(4)]
        for w in waypoints:
            bridge.c2w(w)
            sim.set_q(w)
        anchors.append(bridge.c2w(q_goal))
        imagined.append(wm.render(anchors[-1]))
        sim.set_q(q_goal)
        real.append(sim.observe(["wrist"], rgb=True)["wrist"])
    ssims = [ssim(imagined[0].rgb, f.rgb) for f in imagined[1:]]  # type: ignore[arg-type]
    ssims += [ssim(real[0].rgb, f.rgb) for f in real[1:]]  # type: ignore[arg-type]
    # Anchors and every pixel (RGB, depth, segmentation) must match bit for bit.
    identical = (all(np.array_equal(anchors[0], a) for a in anchors)
                 and all(np.array_equal(group[0].depth, f.depth)  # type: ignore[arg-type]
                         and np.array_equal(group[0].segmentation,  # type: ignore[arg-type]
                                            f.segmentation)  # type: ignore[arg-type]
                         for group in (imagined, real) for f in group))
    rgb_diff = max(int(np.abs(group[0].rgb.astype(int) - f.rgb.astype(int)).max())  # type: ignore[union-attr]
                   for group in (imagined, real) for f in group)

    # Phase 1: bridge against MuJoCo's own camera pose.
    ang, pos = [], []
    for _ in range(configs):
        q = rng.uniform(scene.q_low, scene.q_high)
        sim.set_q(q)
        truth = sim.camera_c2w("wrist")
        c2w = bridge.c2w(q)
        ang.append(so3_angle_deg(truth[:3, :3], c2w[:3, :3]))
        pos.append(float(np.linalg.norm(truth[:3, 3] - c2w[:3, 3])))
    latency = _time_us(bridge.c2w, scene.home_q, latency_calls)

    # Scoring monotonicity along a straight approach to target A.
    goal_pos = targets.positions["A"]
    start = bridge.tcp(scene.home_q)
    q = scene.home_q.copy()
    oracle = GeometricOracle(scene.T_cam_tcp)
    goal = Goal(position=goal_pos, label="A")
    exact, hybrid_wm = ExactScorer(), MuJoCoWorldModel(scene)
    hybrid_wm.set_belief(targets.positions)
    hybrid = HybridScorer()
    dists, s_exact, s_hybrid = [], [], []
    for f in np.linspace(0.0, 1.0, 21):
        q, _ = bridge.solve_ik(start + f * (goal_pos - start), q, tol=2e-4)
        c2w = bridge.c2w(q)
        dists.append(float(np.linalg.norm(bridge.tcp(q) - goal_pos)))
        s_exact.append(exact.score(oracle.render(c2w), goal))
        s_hybrid.append(hybrid.score(hybrid_wm.render(c2w), goal))
    mono = float(spearmanr(s_exact, -np.asarray(dists)).statistic)
    mono_h = float(spearmanr(s_hybrid, -np.asarray(dists)).statistic)

    # Render cost.
    plan_wm = MuJoCoWorldModel(scene)
    plan_wm.set_belief(targets.positions)
    c2w = bridge.c2w(scene.home_q)
    for _ in range(5):
        plan_wm.render(c2w)
    t = time.perf_counter()
    for _ in range(50):
        plan_wm.render(c2w)
    planning_ms = (time.perf_counter() - t) / 50 * 1e3
    sim.set_q(scene.home_q)
    for _ in range(3):
        sim.observe(["wrist"], rgb=True)
    t = time.perf_counter()
    for _ in range(20):
        sim.observe(["wrist"], rgb=True)
    real_ms = (time.perf_counter() - t) / 20 * 1e3
    sim.close()
    ph, pw = scene.config.planning_hw
    rh, rw = scene.config.real_hw
    return {
        "ssim": float(min(ssims)),
        "pixels_identical": bool(identical),
        "rgb_max_diff": rgb_diff,
        "paths": paths,
        "bridge_angular_error_deg": float(max(ang)),
        "bridge_position_error_m": float(max(pos)),
        "bridge_configs": configs,
        "bridge_latency_us": latency,
        "monotonicity": mono,
        "monotonicity_hybrid": mono_h,
        "planning_frame_ms": planning_ms,
        "planning_frame_size": [ph, pw],
        "real_frame_ms": real_ms,
        "real_frame_size": [rh, rw],
        "paper": PAPER,
    }


def verdicts(r: dict[str, Any]) -> dict[str, bool]:
    """Which checks pass."""
    return {
        "path independence": r["ssim"] >= 0.9995 and r["pixels_identical"]
        and r["rgb_max_diff"] == 0,
        "bridge angle": r["bridge_angular_error_deg"] <= PASS["bridge_angular_error_deg"],
        "bridge position": r["bridge_position_error_m"] <= PASS["bridge_position_error_m"],
        "monotonicity": r["monotonicity"] >= 0.9999,
    }


def table(r: dict[str, Any]) -> str:
    """Our figures beside the paper's."""
    ok = verdicts(r)
    mark = {True: "pass", False: "FAIL"}
    rows = [
        ("Phase 0: SSIM over paths", f"{r['ssim']:.4f} ({r['paths']} paths)", "1.000",
         mark[ok["path independence"]]),
        ("Phase 0: anchor, depth, segmentation equal", str(r["pixels_identical"]), "—", ""),
        ("Phase 0: RGB max difference", f"{r['rgb_max_diff']} / 255", "—", ""),
        ("Phase 1: bridge angular error", f"{r['bridge_angular_error_deg']:.2e} deg", "0.00 deg",
         mark[ok["bridge angle"]]),
        ("Phase 1: bridge position error", f"{r['bridge_position_error_m'] * 1e3:.2e} mm", "—",
         mark[ok["bridge position"]]),
        ("Phase 1: bridge latency", f"{r['bridge_latency_us']:.1f} us/call",
         "500 us", f"{500.0 / r['bridge_latency_us']:.0f}x faster"),
        ("Phase 1: monotonicity (S_exact)", f"{r['monotonicity']:.2f}", "1.00",
         mark[ok["monotonicity"]]),
        ("monotonicity (hybrid, MuJoCo WM)", f"{r['monotonicity_hybrid']:.2f}", "—", ""),
        (f"planning frame {r['planning_frame_size'][0]}x{r['planning_frame_size'][1]} RGB-D-seg",
         f"{r['planning_frame_ms']:.2f} ms", "~2400 ms", ""),
        (f"real frame {r['real_frame_size'][0]}x{r['real_frame_size'][1]} RGB-D-seg",
         f"{r['real_frame_ms']:.2f} ms", "—", ""),
    ]
    w0 = max(len(a) for a, *_ in rows)
    w1 = max(len(b) for _, b, *_ in rows)
    out = [f"{'check':<{w0}}  {'alp3d':<{w1}}  {'paper':<9}  verdict"]
    out += [f"{a:<{w0}}  {b:<{w1}}  {c:<9}  {d}" for a, b, c, d in rows]
    return "\n".join(out)
