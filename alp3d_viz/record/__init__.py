"""Recordings: the rerun sink, what it draws, how events are stored, reading ``.rrd`` files
back, and recording episodes."""
