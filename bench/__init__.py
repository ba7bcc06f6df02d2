"""Benchmark of the armctl simulation engine against hand-written baselines.

Run ``python -m bench`` (``--help`` for options). The engine (``sim``) is timed
on the paper's nine-run study (3 controllers x 3 cases, dt = 0.1 ms, 10 s)
against a hand-written C loop, a plain NumPy RK4 loop, SciPy ``solve_ivp`` and
python-control ``input_output_response`` of the same closed loop; every
baseline's trajectory is checked against the engine's.
"""
