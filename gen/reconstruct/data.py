"""The exploration data file (``.npz``): measured arrays, optional simulation truth, a JSON header.

Format version 1. ``np.savez`` arrays (float64, K samples), plus ``header``: a 0-d unicode
array holding a JSON object. Lengths are in the spec's length unit, angles in radians,
time in seconds (the generated kernels' time unit).

Measured (what a real rig with a force/torque sensor, "intrinsic" tactile sensing and joint
encoders provides — Bicchi et al. 1995, §2 iii):

=================  ===========  ==========================================================
array              shape        meaning
=================  ===========  ==========================================================
``t``              (K,)         sample times, strictly increasing
``finger_R``       (K, 3, 3)    finger orientation in the world (columns: finger axes)
``finger_p``       (K, 3)       finger origin in the world
``contact_finger`` (K, 2)       contact point on the finger, in its chart (x, y) of the plane
``contact_world``  (K, 3)       contact point in the world = finger_R (x, y, 0) + finger_p
``finger_twist``   (K, 6)       finger velocity in the world: (v of its origin, ω)
``omega_rel``      (K, 3)       relative angular velocity, finger relative to object, in the
                                finger's contact frame (the generated kernels' inputs
                                ω_x, ω_y, and ω_z = 0 for a soft finger)
=================  ===========  ==========================================================

Simulation truth (present only in simulated files; never used by the reconstruction, only
to report errors): ``true_state`` (K, 5) contact coordinates in the kernels' STATE order,
``true_object_R`` (K, 3, 3), ``true_object_p`` (K, 3) the object's world pose,
``true_contact_body`` (K, 3) the contact point in the object's body frame.

Header keys: ``format`` ("nhgen-exploration"), ``version`` (2), ``frames`` (a sentence per
frame), ``units``, ``measured`` / ``simulated`` (array names), ``noise`` (σ and what it was
added to), ``runs``, ``initial_object_pose`` (the first run's, as in version 1), ``object``
(the true object's spec surface, simulated files only), ``spec``, ``seed``.

Runs (version 2): the samples are one or more runs, each a grasp of the object rolled on the
finger; between runs the gripper released it and grasped it again in another orientation.
``runs`` is a list, in sample order, of ``{"start": i, "stop": j, "initial_object_pose":
{"R": 3×3, "p": 3}, "turn": 3×3}``: samples i ≤ n < j belong to the run (the runs tile
0 … K, at least 2 samples each; ``t`` increases across them). ``initial_object_pose`` is the
world pose of the one *common* body frame at the run's first sample — the frame every run's
points are reconstructed in — and is assumed known (measured when the gripper grasps again,
like the first run's starting pose). ``turn`` (simulated files; informational) is the rotation
Q by which the run's grasp turned the body against the first run's: a body point b is at Q b
in the radial chart that run was simulated in. The truth arrays are in the common frame;
``true_state`` is in the run's own chart.

Version 1 files (no ``runs``) are read as one run from ``initial_object_pose``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

FORMAT, VERSION = "nhgen-exploration", 2
READABLE = (1, 2)  # version 1: one run, no "runs" key
MEASURED = {"t": (), "finger_R": (3, 3), "finger_p": (3,), "contact_finger": (2,),
            "contact_world": (3,), "finger_twist": (6,), "omega_rel": (3,)}
SIMULATED = {"true_state": (5,), "true_object_R": (3, 3), "true_object_p": (3,), "true_contact_body": (3,)}
FRAMES = {
    "world": "the frame finger_R, finger_p, contact_world and finger_twist are given in",
    "finger": "the flat finger's body frame: the plane z = 0, normal +z towards the object",
    "body": "the object's body frame, common to every run (the first run's); its radial chart "
            "rho(u,v)(cos v cos u, cos v sin u, sin v) is what is reconstructed",
}
UNITS = {"length": "the spec's length unit", "angle": "radian", "time": "second (kernel time)"}


class DataError(ValueError):
    """Exploration data that cannot be used; the message names the file, array and problem."""


def save(path, arrays: dict, header: dict) -> None:
    """Write ``arrays`` and ``header`` to the open file or path ``path`` (caller makes it atomic)."""
    head = {"format": FORMAT, "version": VERSION, "frames": FRAMES, "units": UNITS,
            "measured": list(MEASURED), "simulated": [k for k in SIMULATED if k in arrays]}
    head.update(header)
    with open(path, "wb") as fh:
        np.savez(fh, header=np.array(json.dumps(head, sort_keys=True)),
                 **{k: np.asarray(v, dtype=float) for k, v in arrays.items()})


def load(path) -> tuple[dict, dict]:
    """``(arrays, header)`` of an exploration file, checked: shapes, finite values, times."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            files = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as err:
        raise DataError(f"{path}: not a readable .npz exploration file ({err})") from None
    if "header" not in files:
        raise DataError(f"{path}: no 'header' array; not an nhgen exploration file")
    try:
        header = json.loads(str(files.pop("header")))
    except ValueError as err:
        raise DataError(f"{path}: header is not JSON ({err})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise DataError(f"{path}: header format is {header.get('format') if isinstance(header, dict) else header!r}, "
                        f"expected {FORMAT!r}")
    if header.get("version") not in READABLE:
        raise DataError(f"{path}: format version {header.get('version')!r}; this nhgen reads versions "
                        + " and ".join(map(str, READABLE)))
    missing = [k for k in MEASURED if k not in files]
    if missing:
        raise DataError(f"{path}: missing measured array(s) {', '.join(missing)}")
    count = files["t"].shape[0] if files["t"].ndim == 1 else None
    if count is None:
        raise DataError(f"{path}: 't' must have shape (K,); got {files['t'].shape}")
    for name, tail in {**MEASURED, **SIMULATED}.items():
        if name not in files:
            continue
        a = files[name]
        if a.shape != (count,) + tail:
            raise DataError(f"{path}: '{name}' must have shape {(count,) + tail}; got {a.shape}")
        bad = ~np.isfinite(a)
        if np.any(bad):
            i = int(np.argwhere(bad)[0][0])
            raise DataError(f"{path}: '{name}' has a non-finite value (NaN or inf) at sample {i}")
    if count < 2:
        raise DataError(f"{path}: {count} sample(s); need at least 2")
    if np.any(np.diff(files["t"]) <= 0):
        i = int(np.argwhere(np.diff(files["t"]) <= 0)[0][0])
        raise DataError(f"{path}: times 't' must increase strictly; they do not after sample {i}")
    header["initial_object_pose"] = _pose(path, header.get("initial_object_pose"), "initial_object_pose")
    if header["version"] == 1 or "runs" not in header:
        header["runs"] = [{"start": 0, "stop": count, "initial_object_pose": header["initial_object_pose"]}]
    else:
        header["runs"] = _runs(path, header["runs"], count)
    return files, header


def _pose(path, pose, where):
    """``{"R": (3, 3), "p": (3,)}`` arrays of a header pose, R a rotation to 1e-6."""
    try:
        R0, p0 = np.asarray(pose["R"], float).reshape(3, 3), np.asarray(pose["p"], float).reshape(3)
    except (TypeError, KeyError, ValueError):
        raise DataError(f"{path}: header needs {where} {{R: 3x3, p: 3}}") from None
    if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(p0))):
        raise DataError(f"{path}: header {where} has a non-finite value")
    if np.max(np.abs(R0 @ R0.T - np.eye(3))) > 1e-6 or np.linalg.det(R0) < 0:
        raise DataError(f"{path}: header {where}.R is not a rotation (orthogonal, det +1)")
    return {"R": R0, "p": p0}


def _runs(path, runs, count) -> list:
    """The header's ``runs``, checked: contiguous sample ranges tiling 0 … count, ≥ 2 samples each."""
    if not isinstance(runs, list) or not runs:
        raise DataError(f"{path}: header runs must be a non-empty list of {{start, stop, initial_object_pose}}")
    out, expected = [], 0
    for j, run in enumerate(runs):
        where = f"runs[{j}]"
        if not isinstance(run, dict) or not all(isinstance(run.get(key), int) for key in ("start", "stop")):
            raise DataError(f"{path}: header {where} needs whole-number start and stop")
        if run["start"] != expected:
            raise DataError(f"{path}: header {where} starts at sample {run['start']}; "
                            f"the runs must tile the samples, so it must start at {expected}")
        if run["stop"] - run["start"] < 2:
            raise DataError(f"{path}: header {where} has {run['stop'] - run['start']} sample(s); need at least 2")
        out.append({**run, "initial_object_pose": _pose(path, run.get("initial_object_pose"),
                                                        f"{where}.initial_object_pose")})
        expected = run["stop"]
    if expected != count:
        raise DataError(f"{path}: header runs end at sample {expected}, but the file has {count} samples")
    return out
