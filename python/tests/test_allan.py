"""Allan deviation and noise terms of synthetic series of known noise."""
import numpy as np
import pytest

import imulab


def test_white_noise_density_recovered_within_its_interval():
    rate_hz = 100.0
    n_density = 0.01  # U/sqrt(Hz): per-sample sigma = N sqrt(rate)
    rng = np.random.default_rng(42)
    x = rng.normal(0.0, n_density * np.sqrt(rate_hz), 200_000)
    curve = imulab.allan_deviation(x, rate_hz)
    assert curve["tau0_s"] == pytest.approx(0.01)
    # sigma(tau) = N / sqrt(tau) for white noise, inside each point's 68 % interval for most points.
    expected = n_density / np.sqrt(curve["tau_s"])
    inside = (curve["adev_low"] <= expected) & (expected <= curve["adev_high"])
    assert inside.mean() > 0.5
    # Where many differences are averaged (tau <= 1 % of the record), within 10 %.
    short = curve["tau_s"] <= 0.01 * len(x) / rate_hz
    assert short.sum() >= 20
    assert np.all(np.abs(curve["adev"][short] / expected[short] - 1) < 0.10)
    terms = imulab.noise_terms(x, rate_hz)
    white = terms["white"]
    assert white["resolved"]
    assert abs(white["value"] - n_density) < 3 * white["uncertainty"]
    assert white["uncertainty"] < 0.02 * n_density
    assert terms["white_per_sample"] == pytest.approx(n_density * np.sqrt(rate_hz), rel=0.02)


def test_random_walk_term_recovered():
    rate_hz = 100.0
    k = 1e-3  # U/sqrt(s): steps of K sqrt(tau0)
    rng = np.random.default_rng(7)
    n = 400_000
    x = 1e-3 * np.sqrt(rate_hz) * rng.normal(size=n) + np.cumsum(k * np.sqrt(1 / rate_hz) * rng.normal(size=n))
    terms = imulab.noise_terms(x, rate_hz)
    rrw = terms["rate_random_walk"]
    assert rrw["resolved"]
    assert abs(rrw["value"] - k) < 3 * rrw["uncertainty"] + 0.1 * k


def test_emulated_gyro_white_noise_matches_the_model():
    # The emulator's gyro noise (its error model, returned with the samples)
    # is what the Allan fit finds on a still board. The emulator draws each
    # sample with sigma = density * sqrt(bandwidth) and emulate() filters to
    # the Nyquist band (rate/2), so IEEE 952's N (sigma_d = N / sqrt(tau0)) is
    # density * sqrt(bandwidth / rate) = density / sqrt(2).
    run = imulab.emulate(200.0, 100.0, seed=9, gyro_drift=False)
    density = run["errors"]["gyro_noise_density_rad_s_per_rthz"][0]
    expected = density * np.sqrt(0.5)
    terms = imulab.noise_terms(run["gyr_rad_s"][:, 0], 100.0)
    assert abs(terms["white"]["value"] - expected) < 3 * terms["white"]["uncertainty"] + 0.02 * expected


def test_bad_rate_is_a_value_error():
    with pytest.raises(ValueError):
        imulab.allan_deviation(np.zeros(100), 0.0)
