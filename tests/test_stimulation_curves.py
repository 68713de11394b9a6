"""Force-frequency and recruitment curves: monotone, zero below threshold where the model has one, saturating."""

from __future__ import annotations

import numpy as np
import pytest

from fessim.stimulation.response import sweep


@pytest.mark.parametrize("model, over", [("ding2003", "frequency"), ("ding2007", "pulse_width"),
                                         ("hmed2018", "current"), ("veltink-riener", "current"),
                                         ("veltink-riener", "frequency")])
def test_curves_are_monotone_and_saturate(model, over):
    curve = sweep(model, over, points=13, fatigue=False)
    steps = np.diff(curve.plateau)
    assert np.all(steps >= -1e-9 * curve.plateau.max())
    assert curve.plateau[-1] > curve.plateau[0]
    assert steps[-1] < 0.25 * steps.max()  # the last step adds far less than the steepest one


def test_recruitment_thresholds():
    """A(pw) is zero up to 131.4 µs (Ding 2007), lambda(I) up to 17.0 mA (Hmed 2018), u_r up to 20 mA and full
    from 60 mA (Veltink 1992)."""
    pulse_width = sweep("ding2007", "pulse_width", points=13, fatigue=False)  # 20, 60, 100, 140 µs, ...
    assert np.all(pulse_width.plateau[pulse_width.values < 131.4] == 0.0)
    assert pulse_width.plateau[pulse_width.values > 131.5].min() > 0.0
    current = sweep("hmed2018", "current", points=14, fatigue=False)  # 0, 10, 20 mA, ...
    assert np.all(current.plateau[current.values < 17.0] == 0.0)
    assert current.plateau[current.values > 17.1].min() > 0.0
    veltink = sweep("veltink-riener", "current", points=14, fatigue=False)
    assert np.all(veltink.plateau[veltink.values <= 20.0] == 0.0)
    full = veltink.plateau[veltink.values >= 60.0]
    np.testing.assert_allclose(full, full[0], rtol=1e-12)


@pytest.mark.parametrize("model", ["ding2003", "hmed2018"])
def test_force_frequency_curve_is_monotone_with_whole_intervals(model):
    """3.04 Hz in a 1 s train: its last pulse's interval ends after the train; the plateau is the interval
    before it, so the curve rises (it fell by 69 % there when the last interval was cut at the train's end)."""
    curve = sweep(model, "frequency", points=25, fatigue=False)
    assert curve.values[1] == pytest.approx(3.0416666)
    assert np.all(np.diff(curve.plateau) > 0.0)
