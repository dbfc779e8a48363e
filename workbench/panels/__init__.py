"""GUI panels of the web app: one concept per module (motion, timeline, optimisation, results)."""
