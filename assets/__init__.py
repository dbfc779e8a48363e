"""Robot models (MJCF) and their derivations, installed as package data and read through :mod:`importlib.resources`."""
