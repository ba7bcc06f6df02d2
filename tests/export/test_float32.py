"""The single-precision export against the double one: the same control, to the encoder's
resolution.

Measured (``docs/export.md``): over 1 s of cases I-III on arm2 under ``lab_2dof`` the joint
angles of the float32 harness stay within 13 counts of the 14-bit encoder (4.8e-3 rad) of
the double one for every law; float rounding moves a reading across a count now and then,
and a switching law's sign with it, so single torques differ by up to 70 % of the limit
while the angles stay within those counts. Here, over 0.3 s of case I, within 8 counts
(over the whole first second of Case I the largest is 4.7 counts, ISMC's).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.controllers import names

COUNT = 2 * math.pi / 16384  # rad: lab_2dof's encoder step
ANGLE_TOLERANCE = 8 * COUNT


@pytest.mark.parametrize("law", names())
def test_float32_follows_the_double_export_to_a_few_encoder_counts(law, exported, harness_run):
    x64, tau64 = harness_run(exported(law))
    x32, tau32 = harness_run(exported(law, single=True))
    n = exported(law).functions.n
    angle = np.abs(x32[:, :n] - x64[:, :n]).max()
    assert angle <= ANGLE_TOLERANCE, f"{angle:.3g} rad = {angle / COUNT:.2f} counts"
    assert angle > 0  # it really is another arithmetic
    # the same tracking: the mean squared error to the step differs by less than 1 %
    q_ref = exported(law).functions.r[0::4]
    mse64, mse32 = (np.mean((x[:, :n] - q_ref) ** 2, axis=0) for x in (x64, x32))
    np.testing.assert_allclose(mse32, mse64, rtol=1e-2)
