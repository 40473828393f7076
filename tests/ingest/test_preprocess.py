"""Explicit preprocessing: remove_mean and to_common_time_base, with their history."""

import numpy as np
import pytest

from hopperid.errors import StreamError
from hopperid.ingest import Recording, channel_means, get_stream, make_stream, remove_mean, \
    to_common_time_base

T0 = 1_000_000_000


def _rec():
    ta = T0 + np.arange(1000) * 1_000_000  # 1 kHz from T0
    tb = T0 + 300_000 + np.arange(500) * 2_000_000  # 500 Hz, later start
    a = make_stream("/a", "table", "csv", ta, ["x", "z"], ["m/s^2", "m/s^2"], np.stack([2.0 + 0 * ta, 9.81 + (ta - T0) * 1e-9]), "m")
    b = make_stream("/b", "table", "csv", tb, ["f"], ["N"], (3.0 * (tb - T0) * 1e-9 - 1.0)[None, :], "m")
    return Recording(sources=("m",), streams=(a, b))


def test_remove_mean_subtracts_and_records_it():
    rec = _rec()
    out = remove_mean(rec, topics=["/a"])
    a = get_stream(out, "/a")
    np.testing.assert_allclose(a.values.mean(axis=1), 0.0, atol=1e-12)
    assert get_stream(out, "/b") is get_stream(rec, "/b")
    assert out.history == ("removed mean from /a (gravity/DC): x 2 m/s^2, z 10.3095 m/s^2",)
    assert get_stream(rec, "/a").values[0, 0] == 2.0  # the input is untouched


def test_channel_means_are_what_remove_mean_subtracts():
    # the measurement subtracts them from its stacked channels instead of copying every stream
    rec = _rec()
    means = channel_means(rec, topics=["/a"])
    assert list(means) == ["/a"] and means["/a"][1] == remove_mean(rec, ["/a"]).history[0]
    np.testing.assert_allclose(means["/a"][0], [2.0, 9.81 + 0.4995], rtol=1e-12)  # mean of 0..0.999 s
    np.testing.assert_array_equal(get_stream(rec, "/a").values - means["/a"][0][:, None],
                                  get_stream(remove_mean(rec, ["/a"]), "/a").values)


def test_common_time_base_is_exact_for_linear_signals_and_recorded():
    out = to_common_time_base(_rec(), rate_hz=250.0)
    a, b = get_stream(out, "/a"), get_stream(out, "/b")
    np.testing.assert_array_equal(a.stamp_ns, b.stamp_ns)
    assert a.stamp_ns[0] == T0 + 300_000 and a.stamp_ns[-1] <= T0 + 999_000_000
    t = (a.stamp_ns - T0) * 1e-9
    np.testing.assert_allclose(a.values[1], 9.81 + t, rtol=1e-12)  # linear interpolation of a line is exact
    np.testing.assert_allclose(b.values[0], 3.0 * t - 1.0, rtol=1e-9, atol=1e-12)
    assert a.checks.sample_rate_hz == pytest.approx(250.0)
    assert len(out.history) == 2 and "left out 1 samples before" in out.history[0]


def test_common_time_base_refuses_bad_input():
    rec = _rec()
    with pytest.raises(StreamError, match="method='cubic'"):
        to_common_time_base(rec, 100.0, method="cubic")
    with pytest.raises(StreamError, match="no stream '/c'"):
        to_common_time_base(rec, 100.0, topics=["/c"])
    back = make_stream("/c", "table", "csv", np.array([3, 2, 1]), ["x"], [""], np.zeros((1, 3)), "m")
    with pytest.raises(StreamError, match="/c: needs >= 2 strictly increasing stamps"):
        to_common_time_base(Recording(sources=(), streams=(back,)), 100.0)
