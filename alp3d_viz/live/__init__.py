"""The live debugger (viser): the app, its tabs, the scene and tree views."""

from alp3d_viz.live.app import LiveApp, check_port_free, serve
from alp3d_viz.live.view_state import ViewState

__all__ = ["LiveApp", "ViewState", "check_port_free", "serve"]
