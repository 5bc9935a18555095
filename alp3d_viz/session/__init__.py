"""Sessions the debugger drives: a live planner or a recording, behind one Protocol."""

from alp3d_viz.session.base import GRANULARITIES, STOPS, Rewindable, Session, SessionStatus
from alp3d_viz.session.planner import PlannerSession
from alp3d_viz.session.recorded import RecordedSession, point_of

__all__ = ["GRANULARITIES", "STOPS", "PlannerSession", "RecordedSession", "Rewindable", "Session",
           "SessionStatus", "point_of"]
