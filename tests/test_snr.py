"""The calibration's noise level: the simulator SNR read back from a record."""

import math
import warnings

import numpy as np
import pytest

from bearingdx.bearings import get_bearing
from bearingdx.defects import OuterRaceSpall
from bearingdx.simulate import OperatingPoint, simulate
from bearingdx.snr import (
    MATCH_SIZE_FACTORS,
    SATURATION_DB,
    SNR_SEARCH_DB,
    band_excess_db,
    matched_snr_db,
)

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
def model_records() -> list[np.ndarray]:
    # the model's noise-free records about a size 8 % off the measured one's (a geometric
    # size), another seed: what the calibration has
    return [_record(f * 2.16e-3, None, 1000) for f in MATCH_SIZE_FACTORS]


@pytest.mark.parametrize("snr_db", [2.0, 12.0])
def test_matched_snr_reads_back_the_models_own_noise_level(model_records, snr_db):
    x = _record(2.0e-3, snr_db, 7)
    got = matched_snr_db(x, FS, BAND, model_records, seed=1000)
    # 3 dB: the 90th percentile of |error| on 23 records of the model campaign (seeds
    # 300-301, the model records 3 % off the true size; docs/diagnosis.md, "Twelfth round")
    assert got == pytest.approx(snr_db, abs=3.0)
    # scale-free: the same record in other units
    assert matched_snr_db(1e3 * x, FS, BAND, model_records, seed=1000) == pytest.approx(
        got, abs=1e-6)


def test_band_excess_is_near_zero_for_gaussian_noise_and_rises_with_impulses():
    rng = np.random.default_rng(0)
    noise = rng.normal(size=int(FS))
    assert band_excess_db(noise, FS, BAND) < -10.0
    spiky = noise.copy()
    spiky[:: int(FS / 100)] += 60.0  # 100 impulses per second
    assert band_excess_db(spiky, FS, BAND) > band_excess_db(noise, FS, BAND) + 10.0


def test_a_record_as_clean_as_the_model_gets_the_level_where_noise_starts_to_show(
        model_records):
    # the model's record without noise has the largest excess any noise level gives it: the
    # match is then the level at which the noise lowers the model's excess by SATURATION_DB,
    # not the search bound
    m = model_records[1]
    got = matched_snr_db(3.0 * m, FS, BAND, [m], seed=1000)
    assert SNR_SEARCH_DB[0] < got < SNR_SEARCH_DB[1]
    w = np.random.default_rng([1000, 3]).normal(size=m.size)
    sigma = math.sqrt(np.var(m) / 10 ** (got / 10))
    drop = band_excess_db(m, FS, BAND) - band_excess_db(m + sigma * w, FS, BAND)
    assert drop == pytest.approx(SATURATION_DB, abs=0.02)
