"""The bound figures' thinning of long curves keeps each bin's extremes (what a line fills)."""

from __future__ import annotations

import numpy as np

from uvms_dyn.analysis.figures import PLOT_BINS, _envelope


def test_a_long_curve_is_drawn_as_the_minimum_and_maximum_of_each_bin():
    rng = np.random.default_rng(3)
    t = np.arange(30001) * 0.01
    values = rng.standard_normal((30001, 4))
    values[12345, 2] = np.nan
    times, shown = _envelope(t, values)
    assert times.shape == (2 * PLOT_BINS,) and shown.shape == (2 * PLOT_BINS, 4)
    assert np.all(np.diff(times) >= 0.0) and times[0] == t[0]
    starts = np.searchsorted(t, times[::2])
    stops = np.append(starts[1:], t.size)
    for b in (0, 411, PLOT_BINS - 1):
        block = values[starts[b] : stops[b]]
        np.testing.assert_array_equal(shown[2 * b], block.min(axis=0))
        np.testing.assert_array_equal(shown[2 * b + 1], block.max(axis=0))
    assert np.array_equal(np.nanmax(shown, axis=0), np.nanmax(values, axis=0))
    assert np.array_equal(np.nanmin(shown, axis=0), np.nanmin(values, axis=0))
    assert np.isnan(shown[:, 2]).sum() == 2  # the bin with the NaN shows a gap, as the line did


def test_a_short_curve_is_drawn_whole():
    t = np.linspace(0.0, 10.0, 2 * PLOT_BINS)
    values = np.sin(t)
    times, shown = _envelope(t, values)
    assert times is t and shown is values
