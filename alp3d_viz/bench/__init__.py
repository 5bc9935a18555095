"""``alp3d bench``: speed and scale figures of the planner, its sinks and the debugger.

Timings live here, not in tests: a test asserts behaviour, a benchmark reports figures."""

from alp3d_viz.bench.report import table, write_readme
from alp3d_viz.bench.run import run_bench

__all__ = ["run_bench", "table", "write_readme"]
