"""Baselines of the engine's closed loop, one module per method.

:mod:`bench.baselines.laws` states the closed loop in NumPy (plant, references,
controllers); :mod:`~bench.baselines.numpy_loop`, :mod:`~bench.baselines.scipy_ivp`
and :mod:`~bench.baselines.python_control` integrate it, and
:mod:`~bench.baselines.c_loop` compiles and calls the hand-written C loop.
"""
