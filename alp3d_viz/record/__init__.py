"""Recordings: the rerun sink, reading .rrd files back, replay and inspect."""
