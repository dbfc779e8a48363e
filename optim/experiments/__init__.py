"""Experiments at scale: grid specs, the grid runner (process pool or Ray), reports, robustness."""
