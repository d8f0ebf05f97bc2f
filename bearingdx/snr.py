"""Noise level of a measured record in the terms of the model's sensor noise.

The model's ``snr_db`` (:func:`bearingdx.simulate.simulate`) is the acceleration channel's
variance over the variance of the white noise added to it, over the whole band. A measured
record's noise cannot be read that way: its broadband power holds the structure's other
responses, and the fault's share of it depends on the transfer path. What the detectors see
is the band they demodulate, so the model calibration's simulated records are given the
noise at which the model's record shows, in that band, the same excess of impulsive power
over the Gaussian floor as the measured one (:func:`matched_snr_db`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .detectors._dsp import analytic_band

#: Range of simulator SNR (dB) the match searches; a record noisier than it gets the bound.
SNR_SEARCH_DB = (-20.0, 60.0)
#: A record whose in-band excess reaches the model's noise-free one gets the SNR at which
#: the model's excess is this much (dB) below its noise-free value: white noise then adds
#: ~6 % to the model's own in-band floor.
SATURATION_DB = 0.25


def band_excess_db(x: np.ndarray, fs: float, band: tuple[float, float]) -> float:
    """Power of the non-Gaussian part of ``x`` in ``band`` (Hz) over its Gaussian floor, dB.

    The floor is the mean squared envelope of band-limited Gaussian noise, read robustly as
    median / ln 2 (the squared envelope of Gaussian noise is exponential); the excess is the
    mean squared envelope above it. Sparse impulses (a spall's ball passes) hardly move the
    median, so the ratio is their in-band power over the noise's. Scale-free: the same for
    ``x`` in g or in m/s^2.
    """
    return _excess_db(np.abs(analytic_band(x - x.mean(), fs, *band)) ** 2)


def _excess_db(e2: np.ndarray) -> float:
    """:func:`band_excess_db` of a squared envelope."""
    floor = float(np.median(e2)) / math.log(2)
    if floor <= 0:
        return math.inf
    return 10.0 * math.log10(max(float(e2.mean()) - floor, 1e-12 * floor) / floor)


def matched_snr_db(x: np.ndarray, fs: float, band: tuple[float, float],
                   model_record: np.ndarray, seed: int = 0) -> float:
    """The simulator ``snr_db`` at which ``model_record`` (the model's noise-free record of
    the measured conditions at ``fs``, at the geometric size) plus white noise has the
    :func:`band_excess_db` of ``x`` in ``band`` (Hz).

    Returns the lower bound of :data:`SNR_SEARCH_DB` when no level in it is noisy enough,
    and the level :data:`SATURATION_DB` below the noise-free excess when the record's
    excess reaches the model's noise-free one: at high SNR the excess varies more between
    realisations of the model than with the noise - with the size above all, by +-2 dB at
    10 dB SNR over 1.6-2.4 mm at 1000 rpm and 48 kHz (the entry's and the exit's ringing
    interfere), so a geometric size on a steep flank of that oscillation puts the match
    several dB off. On 82 records of the model campaign (seeds 244-255) the match was within
    2 dB of the true SNR for 66 (80 %); the estimate used before (the full-band power over
    the in-band floor) was off by 6 dB (median; up to 13 dB) on 23 records
    (docs/diagnosis.md, "Twelfth round").
    """
    target = band_excess_db(x, fs, band)
    w = np.random.default_rng([int(seed), 3]).normal(size=model_record.size)
    var = float(np.var(model_record))
    # the band's analytic signal is linear in the record: transform the model record and
    # the noise once, not at every step of the search
    a_m = analytic_band(model_record - model_record.mean(), fs, *band)
    a_w = analytic_band(w - w.mean(), fs, *band)

    def excess(snr: float) -> float:
        return _excess_db(np.abs(a_m + math.sqrt(var / 10.0 ** (snr / 10.0)) * a_w) ** 2)

    lo, hi = SNR_SEARCH_DB
    top = excess(hi)
    if top <= target:
        # the record is as clean as the model's own record by this measure: the level at
        # which noise starts to show, not the search bound
        target = top - SATURATION_DB
    if excess(lo) >= target:
        return lo
    return float(brentq(lambda snr: excess(snr) - target, lo, hi, xtol=0.05))
