"""Calibration fits recover the errors injected into the emulator."""
import numpy as np
import pytest

import imulab

# 14 distinct still poses, 4 s each, with 2 s turns between them: the six
# faces and eight corners of a cube (roll, pitch, heading in degrees).
POSES = [(0, 0, 0), (180, 0, 0), (90, 0, 0), (-90, 0, 0), (0, 89, 0), (0, -89, 0),
         (45, 35, 0), (-45, 35, 0), (45, -35, 0), (-45, -35, 0),
         (135, 35, 0), (-135, 35, 0), (135, -35, 0), (-135, -35, 0)]


def keyframes(poses, hold_s=4.0, move_s=2.0):
    keys, t = [], 0.0
    for roll, pitch, heading in poses:
        keys.append((t, roll, pitch, heading))
        keys.append((t + hold_s, roll, pitch, heading))
        t += hold_s + move_s
    return keys, t


def test_accel_fit_recovers_bias_scale_and_cross_axis():
    bias = np.array([0.25, -0.15, 0.40])          # m/s^2
    scale_error = np.array([0.035, -0.02, 0.01])  # fractions
    mis = np.array([0.004, -0.003, 0.002])        # rad
    keys, duration = keyframes(POSES)
    run = imulab.emulate(duration, 100.0, motion=keys, seed=11, accel_bias_mps2=bias,
                         accel_scale_error=scale_error, accel_misalignment_rad=mis)
    poses = imulab.detect_static_poses(run["t_s"], run["acc_mps2"])
    assert poses["distinct_poses"] == len(POSES)
    fit = imulab.fit_accel_calibration(poses["mean_mps2"], gravity_mps2=run["gravity_mps2"])
    # Each recovered parameter within 4 standard uncertainties of the truth,
    # and the uncertainties small (the fit is informative, not just wide).
    assert np.all(np.abs(fit["bias_mps2"] - bias) < 4 * fit["bias_sigma_mps2"] + 1e-4)
    assert np.all(np.abs(fit["scale"] - (1 + scale_error)) < 4 * fit["scale_sigma"] + 1e-5)
    assert np.all(np.abs(fit["misalignment_rad"] - mis) < 4 * fit["misalignment_sigma_rad"] + 1e-5)
    assert np.all(fit["bias_sigma_mps2"] < 0.01)
    assert fit["residual_rms_mps2"] < 0.01 < fit["raw_residual_rms_mps2"]


def test_accel_reference_fit_recovers_bias_and_scale():
    bias = np.array([-0.2, 0.3, 0.1])
    scale_error = np.array([0.02, 0.03, -0.01])
    keys, duration = keyframes(POSES)
    run = imulab.emulate(duration, 100.0, motion=keys, seed=12, accel_bias_mps2=bias, accel_scale_error=scale_error)
    poses = imulab.detect_static_poses(run["t_s"], run["acc_mps2"])
    # The reference of each pose: the ideal specific force in the board frame at its middle.
    mid = (poses["t_start_s"] + poses["t_end_s"]) / 2
    idx = np.searchsorted(run["t_s"], mid)
    refs = []
    for q in run["truth_q_wxyz"][idx]:
        w, x, y, z = q
        up_board = np.array([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])
        refs.append(run["gravity_mps2"] * up_board)
    fit = imulab.fit_accel_reference(poses["mean_mps2"], np.array(refs))
    assert np.allclose(fit["bias_mps2"], bias, atol=0.01)
    assert np.allclose(fit["scale"], 1 + scale_error, atol=1e-3)
    assert np.allclose(fit["mounting_rotation_rad"], 0, atol=2e-3)


def test_too_few_poses_is_a_value_error():
    with pytest.raises(ValueError):
        imulab.fit_accel_calibration(np.array([[0, 0, 9.8], [0, 0, -9.8]]))


def test_mag_ellipsoid_fit_recovers_hard_and_soft_iron():
    hard = np.array([-10.9, -5.3, 3.0])  # µT: the thesis's Table 5 values (the emulator's default)
    soft = np.array([[1.05, 0.02, 0.0], [0.02, 0.97, 0.01], [0.0, 0.01, 1.0]])
    # A slow tumble through every direction: the cube poses, moved between continuously.
    keys = []
    t = 0.0
    for roll, pitch, heading in [(0, 0, 0), (0, 0, 120), (0, 0, 240), (90, 0, 300), (90, 0, 60), (90, 0, 180),
                                 (180, 0, 240), (180, 0, 0), (180, 0, 120), (-90, 0, 200), (-90, 0, 320),
                                 (-90, 0, 80), (0, 80, 150), (0, -80, 330), (45, 45, 45), (-45, -45, 225)]:
        keys.append((t, roll, pitch, heading))
        t += 3.0
    run = imulab.emulate(t, 50.0, motion=keys, seed=5, hard_iron_uT=hard, soft_iron=soft)
    field = np.linalg.norm(run["field_enu_uT"])
    fit = imulab.fit_magnetometer(run["mag_uT"], expected_field_uT=field)
    assert fit["method"] == "ellipsoid-3d"
    assert np.allclose(fit["hard_iron_uT"], hard, atol=0.3)
    # The correction undoes the soft iron up to the radius: soft_iron_fit · soft ≈ (field / radius)·R, and with
    # a symmetric fit the rotation is the identity.
    corrected = fit["soft_iron"] @ soft
    assert np.allclose(corrected * fit["radius_uT"] / field, np.eye(3), atol=0.01)
    assert fit["residual_rms_uT"] < 0.5
