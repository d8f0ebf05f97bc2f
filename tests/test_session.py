"""Session model (Qt-free): HDF5 round trip, atomic writes, clear errors, autosave."""

from __future__ import annotations

import h5py
import pytest

from bearingdx import session as S
from bearingdx.errors import ParameterError


def _session():
    s = S.Session(source="/data/run1.h5", channel="acc_y", fs_override=None,
                  parameters=S.Parameters(bearing="cwru-de-6205", rpm=1797.0, load_n=750.0,
                                          t_inner_k=320.0, t_outer_k=310.0,
                                          spall_depth_m=2.8e-4, calibration_replicates=3,
                                          calibration_seed=77),
                  processing=S.Processing(band=(2000.0, 6000.0), cpw=True, med=False),
                  detector="robust", detector_params={"threshold": 0.4, "exit_band": None},
                  pass_period_s=1 / 107.36, results={"sizing": {"length_mm": 1.234}})
    s.set_picks([(0.0300001, 0.0312345), (0.0100003, 0.0112349)])
    s.detected_picks = list(s.picks)
    s.detector_dt_s, s.detector_dt_stderr_s, s.detector_dt_std_s = 1.2344e-3, 2e-6, 1e-5
    s.detector_dt_systematic_s, s.detector_dt_resolution_s = 3.1e-5, 8.7e-4
    return s


def test_round_trip_keeps_everything_exactly(tmp_path):
    s = _session()
    assert s.picks[0][0] < s.picks[1][0]                    # sorted by entry time
    path = S.save_session(s, tmp_path / "a.bdxs.h5")
    r = S.load_session(path)
    assert r.picks == s.picks                                # bit-exact floats
    assert r.parameters == s.parameters
    assert r.processing == s.processing
    assert (r.source, r.channel, r.fs_override) == (s.source, s.channel, None)
    assert r.detector == "robust" and r.detector_params == s.detector_params
    assert r.pass_period_s == s.pass_period_s
    assert r.detected_picks == s.detected_picks and r.picks_are_detected
    assert (r.detector_dt_s, r.detector_dt_stderr_s, r.detector_dt_std_s,
            r.detector_dt_systematic_s, r.detector_dt_resolution_s) == (
        s.detector_dt_s, s.detector_dt_stderr_s, s.detector_dt_std_s,
        s.detector_dt_systematic_s, s.detector_dt_resolution_s)
    assert r.results == s.results
    assert r.intervals().tolist() == pytest.approx([0.0012346, 0.0012344])


def test_custom_bearing_survives_the_round_trip(tmp_path):
    custom = {"name": "mine", "n_balls": 8, "ball_diameter_mm": 6.0, "pitch_diameter_mm": 30.0}
    s = S.Session(source="x.h5", parameters=S.Parameters(custom_bearing=custom))
    r = S.load_session(S.save_session(s, tmp_path / "c.bdxs.h5"))
    b = r.parameters.resolved_bearing()
    assert b.name == "mine" and b.n_balls == 8 and b.pitch_diameter == pytest.approx(0.03)


def test_sessions_saved_before_the_calibration_settings_load_with_the_defaults(tmp_path):
    from bearingdx.sizing import CALIBRATION_REPLICATES, DEFAULT_CALIBRATION_SEED

    path = S.save_session(_session(), tmp_path / "old.bdxs.h5")
    with h5py.File(path, "r+") as f:
        for key in ("calibration_replicates", "calibration_seed"):
            del f["parameters"].attrs[key]
    p = S.load_session(path).parameters
    assert (p.calibration_replicates, p.calibration_seed) == (CALIBRATION_REPLICATES,
                                                              DEFAULT_CALIBRATION_SEED)
    assert p.rpm == 1797.0                                   # the rest as saved


def test_a_failed_save_leaves_the_previous_file_intact(tmp_path):
    path = S.save_session(_session(), tmp_path / "a.bdxs.h5")
    before = path.read_bytes()
    bad = _session()
    bad.results = {"oops": object()}                        # not serialisable
    with pytest.raises(TypeError):
        S.save_session(bad, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["a.bdxs.h5"]   # no temporary left


def test_not_a_session_and_newer_versions_are_clear_errors(tmp_path):
    plain = tmp_path / "signal.h5"
    with h5py.File(plain, "w") as f:
        f["x"] = [1.0, 2.0]
    with pytest.raises(S.SessionFileError, match="not a bearingdx session"):
        S.load_session(plain)
    junk = tmp_path / "junk.bdxs.h5"
    junk.write_bytes(b"not hdf5 at all")
    with pytest.raises(S.SessionFileError, match="not a readable"):
        S.load_session(junk)
    newer = S.save_session(_session(), tmp_path / "n.bdxs.h5")
    with h5py.File(newer, "a") as f:
        f.attrs["version"] = S.VERSION + 1
    with pytest.raises(S.SessionFileError, match="newer"):
        S.load_session(newer)


@pytest.mark.parametrize("kwargs, match", [
    ({"rpm": -1.0}, "rpm must be a positive"),
    ({"load_n": -5.0}, "radial load"),
    ({"t_inner_k": 1000.0}, "inner raceway temperature"),
    ({"spall_depth_m": 0.0}, "spall depth"),
    ({"calibration_replicates": 0}, "calibration replicates must be a whole number 1-50"),
    ({"calibration_replicates": 2.5}, "calibration replicates"),
    ({"calibration_seed": -1}, "calibration seed must be a whole number >= 0"),
])
def test_impossible_parameters_are_refused(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        S.Parameters(**kwargs)


def _dead_pid() -> int:
    import os

    pid = 2**22 - 3                       # above the usual pid range; check anyway
    while pid > 1:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return pid
        except OSError:
            pass
        pid -= 1
    raise RuntimeError("no free pid")


def test_autosave_recovery_cycle():
    assert S.find_recovery() is None
    own = S.write_autosave(_session())
    assert S.find_recovery() is None      # a live process's autosave is not a crash
    crashed = S.autosave_path(_dead_pid())
    own.rename(crashed)                   # as if that process had died without cleaning up
    found = S.find_recovery()
    assert found == crashed and S.load_session(found).picks == _session().picks
    S.clear_autosave(found)
    assert S.find_recovery() is None
