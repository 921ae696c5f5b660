"""The gravity readings of the diagnosis (:func:`phasescrew.diagnosis.readings.gravity`): a named factor
(reversed, zero, a standard magnitude) is never counted as fitted, even when the estimate from the outputs
lands on it to the last bit; only a factor that came from the estimate is.

Why it matters: the diagnosis breaks ties between hypotheses that explain equally by their simplicity, a fitted
parameter counting against one. A reversed gravity estimated as exactly -1.0 (as the compiled kernels' values
give it on the test tree) was ranked below an axis-sign reading that explains the same outputs."""

from __future__ import annotations

import types
import warnings

import phasescrew as ps
from phasescrew.diagnosis import readings


def _chain():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_robot("ur5")


def _candidates(estimate):
    return list(readings.gravity(_chain(), None, types.SimpleNamespace(gravity_estimate=estimate)))


def test_the_named_reversal_is_unfitted_when_the_estimate_is_exactly_minus_one():
    for estimate in (-1.0, None, -1.0 + 1e-12):
        reversed_ = [c for c in _candidates(estimate) if "reversed" in c.phrase]
        assert len(reversed_) == 1, estimate
        assert reversed_[0].fitted == 0, estimate
        assert reversed_[0].priority == 0, estimate
        assert not any(c.fitted for c in _candidates(estimate)), estimate


def test_an_estimate_away_from_every_named_factor_is_the_one_fitted_candidate():
    cands = _candidates(0.5)
    fitted = [c for c in cands if c.fitted]
    assert len(fitted) == 1
    assert "scaled by 0.5" in fitted[0].phrase
    assert not fitted[0].admissible            # |g| = 4.9 m/s^2 is no standard magnitude
    assert len(cands) == len(_candidates(None)) + 1
