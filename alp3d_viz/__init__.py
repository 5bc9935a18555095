"""alp3d_viz: the visual debugger of alp3d (viser live UI, rerun recordings)."""
