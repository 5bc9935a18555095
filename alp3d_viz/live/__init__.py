"""The live debugger (viser)."""

from alp3d_viz.live.app import LiveApp, check_port_free
from alp3d_viz.live.session import PlannerSession
from alp3d_viz.live.view_state import ViewState

__all__ = ["LiveApp", "PlannerSession", "ViewState", "check_port_free"]
