"""open_recording() on a recording made by imulab record on the emulator, and read_results()."""
import json
import os
import subprocess

import numpy as np
import pytest

import imulab

IMULAB = os.environ.get("IMULAB_BIN")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    if not IMULAB or not os.path.exists(IMULAB):
        pytest.skip("IMULAB_BIN (the imulab program) not built")
    path = tmp_path_factory.mktemp("rec") / "run.imu"
    subprocess.run([IMULAB, "record", "--bus", "sim", "-o", str(path), "--duration", "2"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return imulab.open_recording(str(path))


def test_recording_arrays_in_si_units(recording):
    acc = recording["accelerometer"]
    gyr = recording["gyroscope"]
    mag = recording["magnetometer"]
    assert recording["header"]["emulated"]
    assert recording["recovery"]["complete"]
    assert acc["acc_mps2"].shape[1] == 3 and acc["acc_mps2"].shape[0] == acc["t_s"].shape[0]
    # The emulated board lies still: |a| ≈ g (uncalibrated: within the chip's bias and scale, 5 %).
    assert np.mean(np.linalg.norm(acc["acc_mps2"], axis=1)) == pytest.approx(9.8, rel=0.05)
    # Earth-field magnitude with the default hard iron: tens of µT.
    assert 20 < np.mean(np.linalg.norm(mag["mag_uT"], axis=1)) < 80
    # Still: the gyro reads its bias, under a few °/s.
    assert np.all(np.abs(np.mean(gyr["gyr_rad_s"], axis=0)) < 0.1)
    assert "temperature_c" in gyr and "temperature_c" not in acc
    # Each sensor at its chip's configured rate (header), within a sample.
    for sensor in ("accelerometer", "magnetometer", "gyroscope"):
        chip = next(c for c in recording["header"]["chips"] if c["sensor"] == sensor)
        t = recording[sensor]["t_s"]
        rate = (len(t) - 1) / (t[-1] - t[0])
        assert rate == pytest.approx(chip["output_rate_hz"], rel=0.05), sensor
        assert np.all(np.diff(recording[sensor]["t_ns"]) > 0)
        # value = raw / lsb_per_unit on each axis (header) for the uncalibrated recording.
        raw = recording[sensor]["raw_counts"].astype(float)
        key = {"accelerometer": "acc_mps2", "magnetometer": "mag_uT", "gyroscope": "gyr_rad_s"}[sensor]
        lsb = np.array(chip["lsb_per_unit"])
        ok = np.all(np.isfinite(recording[sensor][key]), axis=1)
        assert np.allclose(raw[ok] / lsb, recording[sensor][key][ok], rtol=1e-9, atol=1e-12), sensor
        assert recording[sensor]["counters"]["samples"][-1] >= len(t) - 1


def test_missing_file_raises():
    with pytest.raises(RuntimeError):
        imulab.open_recording("/nonexistent/x.imu")


def test_read_results(tmp_path):
    (tmp_path / "results.json").write_text(json.dumps({"schema": 1, "noise": {"white": 0.1}}))
    assert imulab.read_results(str(tmp_path))["noise"]["white"] == 0.1
    assert imulab.read_results(str(tmp_path / "results.json"))["schema"] == 1
