"""The hardware study (``armctl hardware``): every law under torque limits, sampling,
delay, encoders and friction, one factor at a time and as whole profiles.

spec (:class:`~sim.studies.hardware.spec.HardwareStudySpec`), run, result
(``hardware.json``), report, figures.
"""
