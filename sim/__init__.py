"""Simulation and comparison of manipulator controllers on the generated model.

Nothing here imports SymPy: models are loaded from the files in ``generated/``.
"""
