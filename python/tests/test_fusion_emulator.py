"""fuse() and emulate() against the emulator's ground truth.

The bounds are tests/fusion/test_truth.cpp's for the same motion (its
turns_motion(), 100 Hz, seed 7, calibrated errors, from 2 s): VQF 9D total
error rms < 0.25 deg, max < 0.50 deg. The fused quaternions come from the
same C++ filter, so the same bounds must hold here.
"""
import math

import numpy as np
import pytest

import imulab

TURNS = [  # tests/fusion/emulated_run.cpp turns_motion(): (t_s, roll, pitch, heading) deg
    (0.0, 10, -20, 30), (5.0, 10, -20, 30), (8.0, 40, 10, 120), (10.0, 40, 10, 120),
    (13.0, -30, 30, 250), (15.0, -30, 30, 250), (16.5, -30, 30, 80), (19.0, -30, 30, 80),
    (23.0, 0, -60, 180), (26.0, 0, -60, 180), (30.0, 170, 0, 300), (33.0, 170, 0, 300),
    (37.0, 5, 5, 10),
]


def angle_deg(q_est, q_true):
    """Angle of q_est * conj(q_true) per row (deg), both (N, 4) scalar first."""
    dot = np.abs(np.sum(q_est * q_true, axis=1))
    return np.degrees(2.0 * np.arccos(np.clip(dot, -1.0, 1.0)))


@pytest.fixture(scope="module")
def run():
    return imulab.emulate(40.0, 100.0, motion=TURNS, seed=7)


def test_emulate_shapes_and_units(run):
    n = 4000
    assert run["t_s"].shape == (n,)
    for key in ("acc_mps2", "gyr_rad_s", "mag_uT"):
        assert run[key].shape == (n, 3)
    assert run["truth_q_wxyz"].shape == (n, 4)
    # At rest the accelerometer reads +g up: |a| is the site's gravity within the noise.
    still = run["t_s"] < 5.0
    assert np.mean(np.linalg.norm(run["acc_mps2"][still], axis=1)) == pytest.approx(run["gravity_mps2"], abs=0.01)
    # |B| is the WMM field at the site (no iron when calibrated), within the noise.
    field = np.linalg.norm(run["field_enu_uT"])
    assert np.mean(np.linalg.norm(run["mag_uT"], axis=1)) == pytest.approx(field, rel=0.01)
    # The truth's first attitude is the first keyframe: roll 10, pitch -20, heading 30 (x towards 30° east of north).
    w, x, y, z = run["truth_q_wxyz"][0]
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    nose = R[:, 0]  # the board's x in ENU
    assert math.degrees(math.atan2(nose[0], nose[1])) == pytest.approx(30.0, abs=1e-6)
    assert math.degrees(math.asin(nose[2])) == pytest.approx(-20.0, abs=1e-6)  # pitch: x up positive


def test_vqf_9d_within_tests_fusion_bounds(run):
    out = imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], run["mag_uT"], filter="vqf")
    assert out["q_wxyz"].shape == (4000, 4)
    assert out["sample_period_s"] == pytest.approx(0.01)
    err = angle_deg(out["q_wxyz"], run["truth_magnetic_q_wxyz"])[200:]
    rms = math.sqrt(np.mean(err ** 2))
    assert rms < 0.25
    assert err.max() < 0.50
    # Against the true-north truth the error is the declination: the filter's north is magnetic.
    err_true = angle_deg(out["q_wxyz"], run["truth_q_wxyz"])[200:]
    assert np.median(err_true) == pytest.approx(abs(run["declination_deg"]), abs=0.5)


def test_every_filter_runs_and_6d_flags(run):
    names = [f["name"] for f in imulab.filters()]
    assert set(names) >= {"complementary", "madgwick", "mahony", "ekf", "vqf"}
    for name in names:
        out = imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], None, filter=name)
        assert np.all(out["flags"] & 16), name  # kMagUnavailable on every 6D update
        # Inclination (blind to heading): the up vector in the board frame.
        def up(q):
            w, x, y, z = q.T
            return np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1)
        cosang = np.sum(up(out["q_wxyz"]) * up(run["truth_q_wxyz"]), axis=1)
        incl = np.degrees(np.arccos(np.clip(cosang, -1, 1)))[200:]
        assert incl.max() < 2.0, name  # test_truth.cpp's loosest 6D inclination bound is madgwick's 1.70


def test_nan_mag_rows_are_6d_updates(run):
    mag = run["mag_uT"].copy()
    mag[::2] = np.nan
    out = imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], mag, filter="vqf")
    assert np.all(out["flags"][::2] & 16)
    assert not np.any(out["flags"][1::2] & 16)


def test_gyro_bias_estimate_recovers_injected_bias():
    bias = np.array([0.02, -0.01, 0.015])  # rad/s
    run = imulab.emulate(60.0, 100.0, motion=(5, -5, 40), seed=3, gyro_bias_rad_s=bias, gyro_drift=False)
    out = imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], run["mag_uT"], filter="vqf")
    # At rest VQF estimates the bias; after a minute it is within 0.1 °/s of the truth.
    assert np.all(np.abs(out["gyro_bias_rad_s"][-1] - bias) < math.radians(0.1))


def test_bad_arguments_raise_with_the_library_message(run):
    with pytest.raises(ValueError, match="unknown|known"):
        imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], filter="nope")
    with pytest.raises(ValueError, match="beta_rad_s"):
        imulab.fuse(run["t_s"], run["gyr_rad_s"], run["acc_mps2"], filter="madgwick", params={"beta_rad_s": -1.0})
    with pytest.raises(ValueError):
        imulab.fuse(run["t_s"], run["gyr_rad_s"][:10], run["acc_mps2"])
