"""imulab: the SparkFun 9DOF Sensor Stick toolkit's C++ library from Python.

Frames: board x forward, y left, z up; earth ENU (x east, y north, z up),
as ROS REP-103. Quaternions are (w, x, y, z), scalar first, board -> ENU.
Units are SI and named in every key: _s, _mps2 (m/s^2), _uT, _rad_s, _deg.

Everything but read_results() is the C++ library (imulab._imulab); see
python/README.md and help(imulab.fuse) etc.
"""
import json as _json
import os as _os

from ._imulab import (  # noqa: F401
    allan_deviation,
    detect_static_poses,
    emulate,
    filters,
    fit_accel_calibration,
    fit_accel_reference,
    fit_magnetometer,
    fuse,
    noise_terms,
    open_recording,
)

__all__ = [
    "allan_deviation", "detect_static_poses", "emulate", "filters", "fit_accel_calibration",
    "fit_accel_reference", "fit_magnetometer", "fuse", "noise_terms", "open_recording", "read_results",
]


def read_results(path):
    """A study's results (imulab study --out DIR): DIR/results.json, or the file itself, as a dict.

    The keys and units are those of the file (src/study/README.md); nothing is converted.
    """
    if _os.path.isdir(path):
        path = _os.path.join(path, "results.json")
    with open(path, encoding="utf-8") as f:
        return _json.load(f)
