"""The calibration's noise level: the simulator SNR read back from a record."""

import math
import warnings

import numpy as np
import pytest

from bearingdx.bearings import get_bearing
from bearingdx.defects import OuterRaceSpall
from bearingdx.simulate import OperatingPoint, simulate
from bearingdx.snr import SATURATION_DB, SNR_SEARCH_DB, band_excess_db, matched_snr_db

B = get_bearing("paper-6205")
FS = 25600.0
BAND = (600.0, 3200.0)


def _record(length: float, snr_db: float | None, seed: int, rpm: float = 1200.0) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(B, OperatingPoint(rpm, 500.0, slip=0.01),
                        OuterRaceSpall(length, 0.5e-3), fs=FS, duration=0.6, seed=seed,
                        snr_db=snr_db).signal.channel(0)


@pytest.fixture(scope="module")
def model_record() -> np.ndarray:
    # the model's noise-free record at a size 3 % off the measured one's (a typical
    # geometric size) and another seed: what the calibration has
    return _record(2.06e-3, None, 1000)


@pytest.mark.parametrize("snr_db", [2.0, 12.0])
def test_matched_snr_reads_back_the_models_own_noise_level(model_record, snr_db):
    x = _record(2.0e-3, snr_db, 7)
    got = matched_snr_db(x, FS, BAND, model_record, seed=1000)
    # 2 dB: 80 % of the model campaign's records are within it (docs/diagnosis.md,
    # "Twelfth round")
    assert got == pytest.approx(snr_db, abs=2.0)
    # scale-free: the same record in other units
    assert matched_snr_db(1e3 * x, FS, BAND, model_record, seed=1000) == pytest.approx(
        got, abs=1e-6)


def test_band_excess_is_near_zero_for_gaussian_noise_and_rises_with_impulses():
    rng = np.random.default_rng(0)
    noise = rng.normal(size=int(FS))
    assert band_excess_db(noise, FS, BAND) < -10.0
    spiky = noise.copy()
    spiky[:: int(FS / 100)] += 60.0  # 100 impulses per second
    assert band_excess_db(spiky, FS, BAND) > band_excess_db(noise, FS, BAND) + 10.0


def test_a_record_cleaner_than_the_model_gets_the_level_where_noise_starts_to_show(
        model_record):
    # a record with more in-band excess than the model's noise-free record gives at any
    # noise level (here: extra impulses): the match is the level at which the noise lowers
    # the model's excess by SATURATION_DB below its value at the search bound, not the bound
    m = model_record
    x = m.copy()
    x[:: int(FS / 20)] += 50.0 * m.std()
    got = matched_snr_db(x, FS, BAND, m, seed=1000)
    assert SNR_SEARCH_DB[0] < got < SNR_SEARCH_DB[1] - 10.0
    w = np.random.default_rng([1000, 3]).normal(size=m.size)

    def excess(snr: float) -> float:
        return band_excess_db(m + math.sqrt(np.var(m) / 10 ** (snr / 10)) * w, FS, BAND)

    assert band_excess_db(x, FS, BAND) > excess(SNR_SEARCH_DB[1])
    assert excess(SNR_SEARCH_DB[1]) - excess(got) == pytest.approx(SATURATION_DB, abs=0.02)
