"""The plots' scales are set by the bulk of the data, not by a few samples (issue 19: a 0-24 N
axis squashed the error; a few cells set the ILC map's colours), and every paper piece has its
outline drawn."""
import math

import numpy as np
import pytest

from hil.runner import plots, workpiece


def test_robust_limits_ignore_spikes():
    rng = np.random.default_rng(1)
    fn = 20.0 + 0.2 * rng.standard_normal(30000)
    fn[::5000] = [60.0, -5.0, 55.0, 0.0, 40.0, 70.0]  # impacts and contact losses
    lo, hi = plots.robust_limits([fn])
    assert 19.0 < lo < 19.6 and 20.4 < hi < 21.0, (lo, hi)  # the set-point's band, not 0..70 N
    assert plots.robust_limits([np.array([np.nan, np.inf])]) == (-1.0, 1.0)


def test_symmetric_limit_is_a_percentile():
    v = np.r_[np.linspace(-1.0, 1.0, 9801), np.full(199, 50.0)]  # 2 % of the cells extreme
    assert plots.symmetric_limit([v], 98.0) == pytest.approx(1.0, abs=0.01)
    assert plots.symmetric_limit([v], 100.0) == 50.0
    assert plots.symmetric_limit([np.zeros(10)]) == 1.0  # no correction at all: a unit scale
    assert plots.symmetric_limit([np.r_[np.zeros(99), 3.0]], 50.0) == 3.0  # P50 = 0: the maximum
    assert plots.symmetric_limit([v], 98.0, 1.3, 5.0) == 5.0


@pytest.mark.parametrize("name", list("ABCDEF"))
def test_every_paper_piece_has_its_outline(name):
    ol = plots.outline_xy({"name": name, "outline": None, "x_mm": None, "y_mm": None, "phi_deg": None})
    assert ol is not None and ol.shape[1] == 2 and np.allclose(ol[0], ol[-1])
    o = workpiece.outline_of({"name": name, "outline": None, "x_mm": None, "y_mm": None, "phi_deg": None})
    # placed at the .wp file's pose (metres, frame 0): the centroid of the drawn outline is there
    c = ol[:-1].mean(axis=0) * 1000.0
    assert math.hypot(c[0] - o["x_mm"], c[1] - o["y_mm"]) < 15.0, (name, c, o["x_mm"], o["y_mm"])


def test_fillets_round_the_corners():
    sq = [[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]]
    r = np.array(plots._filleted(sq, 2.0))
    # every point within the square, the corners cut: the farthest point is at the arc's middle
    assert np.all(np.abs(r) <= 10.0 + 1e-9)
    far = np.max(np.hypot(r[:, 0], r[:, 1]))
    assert far == pytest.approx(math.hypot(8.0, 8.0) + 2.0, abs=1e-6)
    # a concave corner (the U's notch) is rounded too, from outside the part
    u = [[-50, -40], [50, -40], [50, 40], [20, 40], [20, -5], [-20, -5], [-20, 40], [-50, 40]]
    ru = np.array(plots._filleted(u, 8.0))
    near_notch = ru[(np.abs(ru[:, 0] - 20) < 9) & (np.abs(ru[:, 1] + 5) < 9)]
    assert near_notch.size and np.min(np.hypot(near_notch[:, 0] - 12, near_notch[:, 1] - 3)) == pytest.approx(8.0)
    assert plots._filleted(sq, 0.0) == sq


def test_envelope_keeps_the_extremes_in_time_order():
    rng = np.random.default_rng(2)
    t = np.arange(30000) / 1000.0
    y = rng.standard_normal(30000)
    y[12345] = 9.0  # a spike must survive the thinning
    tt, yy = plots.envelope(t, y, 1500)
    assert yy.size <= 3000 + 2 * 20 and yy.max() == 9.0 and yy.min() == y.min()
    assert np.all(np.diff(tt) >= 0)
    assert set(np.round(tt * 1000).astype(int)) <= set(range(30000))  # real samples, not new ones
    short = np.arange(100.0)
    assert plots.envelope(short, short)[1] is short
    with_nan = y.copy()
    with_nan[5] = np.nan
    assert plots.envelope(t, with_nan)[1] is with_nan
