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

from .detectors._dsp import envelope

#: Range of simulator SNR (dB) the match searches; a record beyond it gets the bound.
SNR_SEARCH_DB = (-20.0, 60.0)


def band_excess_db(x: np.ndarray, fs: float, band: tuple[float, float]) -> float:
    """Power of the non-Gaussian part of ``x`` in ``band`` (Hz) over its Gaussian floor, dB.

    The floor is the mean squared envelope of band-limited Gaussian noise, read robustly as
    median / ln 2 (the squared envelope of Gaussian noise is exponential); the excess is the
    mean squared envelope above it. Sparse impulses (a spall's ball passes) hardly move the
    median, so the ratio is their in-band power over the noise's. Scale-free: the same for
    ``x`` in g or in m/s^2.
    """
    e2 = envelope(x - x.mean(), fs, band) ** 2
    floor = float(np.median(e2)) / math.log(2)
    if floor <= 0:
        return math.inf
    return 10.0 * math.log10(max(float(e2.mean()) - floor, 1e-12 * floor) / floor)


def matched_snr_db(x: np.ndarray, fs: float, band: tuple[float, float],
                   model_record: np.ndarray, seed: int = 0) -> float:
    """The simulator ``snr_db`` at which ``model_record`` (the model's noise-free record of
    the measured conditions, at ``fs``) plus white noise has the :func:`band_excess_db` of
    ``x`` in ``band`` (Hz); the bound of :data:`SNR_SEARCH_DB` when no level in it does.

    Checked against the model's own records of known ``snr_db`` (tests/test_snr.py;
    docs/diagnosis.md, "Twelfth round"). The estimate used before (the full-band power over
    the in-band floor) was 2-15 dB off the model's definition.
    """
    target = band_excess_db(x, fs, band)
    w = np.random.default_rng([int(seed), 3]).normal(size=model_record.size)
    var = float(np.var(model_record))

    def gap(snr: float) -> float:
        noisy = model_record + math.sqrt(var / 10.0 ** (snr / 10.0)) * w
        return band_excess_db(noisy, fs, band) - target

    lo, hi = SNR_SEARCH_DB
    g_lo, g_hi = gap(lo), gap(hi)
    if g_hi <= 0:
        return hi
    if g_lo >= 0:
        return lo
    return float(brentq(gap, lo, hi, xtol=0.05))
