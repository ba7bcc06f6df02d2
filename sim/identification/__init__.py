"""Dynamic parameter identification: fit a model's inertial and friction parameters to data.

``tau = Y(q, dq, ddq) pi`` (the model folder's regressor, :mod:`derive.codegen.regressor`)
is linear in the standard parameters ``pi``; identification stacks it over recorded samples.

=============  ======================================================================
module         what it holds
=============  ======================================================================
regressor      the model folder's ``Y`` and ``pi``, stacked over samples
compiled       ``Y`` over samples as one compiled C loop (the engine's compiler cache)
data           experiments in: CSV, NPZ and armctl trajectory files, checked whole
filtering      zero-phase Butterworth, rates and accelerations from positions
base           base parameters: QR with pivoting, readable combinations, the map
least_squares  ordinary and weighted least squares with standard deviations
consistent     physically consistent standard parameters: an SDP (CVXPY, Clarabel)
excitation     periodic Fourier trajectories within limits, minimum condition number
model_folder   the identified model folder: its URDF derived again, files added
report         the identification as text, JSON and figures
=============  ======================================================================
"""
