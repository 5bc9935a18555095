"""Offline work that needs E3 episodes: training the latent world model and calibrating its
anchor blend. The only core code, besides ``e3`` itself, that imports ``e3``."""
