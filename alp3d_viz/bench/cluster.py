"""``alp3d bench``'s Ray figures: the same small E3 run on local processes and on a local Ray
cluster of as many CPUs, and what Ray adds per episode."""

from __future__ import annotations

import time
from typing import Any

from alp3d_core import AgentConfig
from alp3d_core.e3.benchmark import DEFAULT_VARIANTS, run_e3, variant_configs
from alp3d_core.executors import LocalExecutor, RayExecutor, ray_missing

__all__ = ["ray_figures"]


def ray_figures(cpus: int = 2, seeds: tuple[int, ...] = (0,), episodes: int = 2
                ) -> dict[str, Any]:
    """Wall time of a small E3 run with ``--workers cpus`` and with ``--executor ray`` on
    ``cpus`` CPUs (cluster start included, and apart), and Ray's overhead per episode."""
    problem = ray_missing()
    if problem is not None:
        return {"ray_error": problem}
    import ray  # noqa: PLC0415 - the cluster extra, present (checked above)

    configs = variant_configs(AgentConfig(), DEFAULT_VARIANTS)
    n = len(configs) * len(seeds) * episodes
    t = time.perf_counter()
    run_e3(configs, seeds=list(seeds), episodes=episodes, executor=LocalExecutor(cpus, 4))
    local = time.perf_counter() - t
    was_up = ray.is_initialized()
    executor = RayExecutor(num_cpus=cpus)
    t = time.perf_counter()
    executor.connect()
    start = time.perf_counter() - t
    t = time.perf_counter()
    run_e3(configs, seeds=list(seeds), episodes=episodes, executor=executor)
    on_ray = time.perf_counter() - t
    if not was_up:
        executor.close()
    return {"e3_small_episodes": n, "e3_small_s_local": local, "e3_small_s_ray": on_ray,
            "ray_start_s": start, "ray_cpus": cpus,
            "ray_overhead_per_episode_ms": (on_ray - local) / n * 1e3}
