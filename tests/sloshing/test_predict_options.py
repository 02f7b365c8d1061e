"""``PredictOptions``: the one set of options of ``predict`` and ``predict_batch``."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.errors import ConfigError
from sloshlab.sloshing import (
    Container,
    PredictOptions,
    motion_from_arrays,
    predict,
    predict_batch,
)


def _motion(amp: float = 0.5, duration: float = 1.0):  # type: ignore[no-untyped-def]
    t = np.arange(0.0, duration, 0.002)
    acc = np.zeros((t.size, 3))
    acc[:, 0] = amp * np.sin(2 * np.pi * t / duration)
    return motion_from_arrays(t, acc)


def test_documented_defaults() -> None:
    # the defaults of the keyword lists that predict and predict_batch had before
    # PredictOptions (commit a3b93f1), as their docstrings state
    assert PredictOptions() == PredictOptions(
        method=None,
        rtol=1e-8,
        atol=1e-12,
        height=None,
        extend=0.0,
        centre_height=0.0,
        pivot="geometric",
        dx=0.0,
        n_modes=None,
        x0=None,
        ignore_errors=False,
        linear=None,
    )
    assert [f.name for f in fields(PredictOptions)] == [
        "method",
        "rtol",
        "atol",
        "height",
        "extend",
        "centre_height",
        "pivot",
        "dx",
        "n_modes",
        "x0",
        "ignore_errors",
        "linear",
    ]


def test_keywords_options_and_overrides_give_the_same_prediction() -> None:
    m, c = _motion(), Container()
    by_kw = predict(m, c, "multimode", n_modes=4, extend=0.5)
    by_opts = predict(m, c, "multimode", options=PredictOptions(n_modes=4, extend=0.5))
    overridden = predict(
        m, c, "multimode", options=PredictOptions(n_modes=6, extend=0.5), n_modes=4
    )
    for r in (by_opts, overridden):
        np.testing.assert_array_equal(r.eta, by_kw.eta)
        np.testing.assert_array_equal(r.states, by_kw.states)
    assert by_kw.t[-1] == pytest.approx(m.t[-1] + 0.5)
    # a different option gives a different prediction (the option is not dropped)
    other = predict(m, c, "multimode", n_modes=2, extend=0.5)
    assert other.states.shape[1] == 8 and by_kw.states.shape[1] == 16


def test_batch_takes_the_same_options_as_predict() -> None:
    ms, c = [_motion(0.3), _motion(0.6)], Container()
    opts = PredictOptions(extend=0.2, method="adaptive", rtol=1e-7)
    batch = predict_batch(ms, c, "L2", options=opts)
    for m, r in zip(ms, batch, strict=True):
        np.testing.assert_array_equal(r.eta, predict(m, c, "L2", options=opts).eta)
    kw = predict_batch(ms, c, "L2", extend=0.2, method="adaptive", rtol=1e-7)
    for a, b in zip(batch, kw, strict=True):
        np.testing.assert_array_equal(a.eta, b.eta)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"rtol": 0.0}, "rtol must be a finite tolerance > 0"),
        ({"atol": math.nan}, "atol must be a finite tolerance > 0"),
        ({"rtol": "1e-8"}, "rtol must be a finite tolerance > 0"),
        ({"extend": -1.0}, r"extend must be a finite duration >= 0 \[s\], got -1.0"),
        ({"extend": math.inf}, "extend must be a finite duration"),
        ({"centre_height": math.inf}, r"centre_height must be a finite length \[m\]"),
        ({"dx": math.nan}, r"dx must be a finite length \[m\]"),
        ({"pivot": "middle"}, "pivot must be 'geometric' or 'centred', got 'middle'"),
        ({"n_modes": 0}, "n_modes must be an integer >= 1, got 0"),
        ({"n_modes": 2.5}, "n_modes must be an integer >= 1, got 2.5"),
        ({"n_modes": True}, "n_modes must be an integer >= 1, got True"),
        ({"method": ""}, "method must be a non-empty string or None"),
        ({"height": 3}, "height must be a non-empty string or None, got 3"),
        ({"x0": [[0.0, 0.0]]}, r"Expected x0 with shape \(n_states,\), got shape"),
        ({"x0": ["a", "b"]}, "x0 must be a sequence of numbers"),
    ],
)
def test_bad_option_is_a_config_error_naming_it(
    kw: dict[str, object], match: str
) -> None:
    with pytest.raises(ConfigError, match=match):
        PredictOptions(**kw)  # type: ignore[arg-type]
    # the same check, whichever way the option arrives
    with pytest.raises(ConfigError, match=match):
        predict(_motion(), Container(), "L2", **kw)
    with pytest.raises(ConfigError, match=match):
        predict_batch([_motion()], Container(), "L2", **kw)
    with pytest.raises(ConfigError, match=match):
        replace(PredictOptions(), **kw)  # type: ignore[arg-type]


def test_multimode_with_no_modes_is_refused_not_a_traceback() -> None:
    # before PredictOptions, n_modes=0 reached max() of no modes: a bare ValueError
    with pytest.raises(ConfigError, match="n_modes must be an integer >= 1"):
        predict(_motion(), Container(), "multimode", n_modes=0)


def test_unknown_keyword_and_wrong_options_type() -> None:
    with pytest.raises(
        TypeError, match=r"predict\(\) got an unexpected keyword.*n_mode"
    ):
        predict(_motion(), Container(), "multimode", n_mode=3)
    with pytest.raises(
        TypeError, match=r"predict_batch\(\) got an unexpected keyword.*the options"
    ):
        predict_batch([_motion()], Container(), "L2", tolerance=1e-3)
    with pytest.raises(ConfigError, match="options must be a PredictOptions, got dict"):
        predict(_motion(), Container(), "L2", options={"extend": 1.0})  # type: ignore[arg-type]


def test_x0_is_kept_as_a_tuple_and_still_checked_per_model() -> None:
    opts = PredictOptions(x0=np.zeros(6))
    assert opts.x0 == (0.0,) * 6 and hash(opts) == hash(PredictOptions(x0=[0.0] * 6))
    r = predict(_motion(), Container(), "L2", options=opts)
    np.testing.assert_array_equal(r.eta, predict(_motion(), Container(), "L2").eta)
    with pytest.raises(ConfigError, match=r"Expected x0 with shape \(6,\)"):
        predict(_motion(), Container(), "L2", x0=[0.0] * 4)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(allow_nan=True, allow_infinity=True),
)
def test_tolerances_accepted_exactly_when_finite_and_positive(
    rtol: float, extend: float
) -> None:
    ok_rtol = math.isfinite(rtol) and rtol > 0
    ok_extend = math.isfinite(extend) and extend >= 0
    if ok_rtol and ok_extend:
        o = PredictOptions(rtol=rtol, extend=extend)
        assert (o.rtol, o.extend) == (rtol, extend)
    else:
        with pytest.raises(ConfigError):
            PredictOptions(rtol=rtol, extend=extend)
