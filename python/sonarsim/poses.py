"""The pose CSV (README, Conventions): frame,time_s,x,y,z,qw,qx,qy,qz.

Columns are found by name and extra columns ignored; the position is the
sonar's in the world (metres, Z up) and the quaternion (w, x, y, z) rotates
body (x forward, y port, z up) to world. Quaternions are normalised on load,
a zero one is an error, and frame numbers strictly increase -- as the
renderer reads the file. write_pose_csv writes one (the Blender add-on's
export), every float as the shortest decimal that reads back to it.
"""
import csv
import io
from dataclasses import dataclass
import math
import pathlib
import sys

import numpy as np

from .atomic import write_atomically
from .errors import DatasetError

COLUMNS = ("frame", "time_s", "x", "y", "z", "qw", "qx", "qy", "qz")
MIN_QUATERNION_NORM = 1e-12
UNIT_NORM_TOLERANCE = 4 * sys.float_info.epsilon


@dataclass(frozen=True)
class Pose:
    frame: int
    time_s: float
    position: tuple      # (x, y, z) metres, world
    orientation: tuple   # unit quaternion (w, x, y, z), body -> world

    def rotation(self):
        """3 x 3 matrix R with world = R @ body (for directions)."""
        return quaternion_matrix(self.orientation)

    def body_to_world(self, points):
        """(..., 3) body-frame points -> world."""
        return np.asarray(points, dtype=np.float64) @ self.rotation().T + np.asarray(self.position)

    def world_to_body(self, points):
        """(..., 3) world points -> the sonar body frame."""
        return (np.asarray(points, dtype=np.float64) - np.asarray(self.position)) @ self.rotation()


def quaternion_matrix(q):
    """Rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _number(path, line, column, text, integer=False):
    try:
        value = int(text) if integer else float(text)
    except (TypeError, ValueError):
        kind = "an integer" if integer else "a number"
        raise DatasetError(path, f"line {line}, column {column}", f"{text!r} is not {kind}") from None
    if not integer and not math.isfinite(value):
        raise DatasetError(path, f"line {line}, column {column}", f"{text!r} is not finite")
    return value


def read_pose_csv(path):
    """[Pose] of a pose CSV, in file order (DatasetError on any malformed field)."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f, skipinitialspace=True)
            names = [n.strip() for n in (reader.fieldnames or [])]
            missing = [c for c in COLUMNS if c not in names]
            if missing:
                raise DatasetError(path, "header", f"no column {missing[0]}")
            reader.fieldnames = names
            poses = []
            for row in reader:
                line = reader.line_num
                values = {c: _number(path, line, c, (row[c] or "").strip(), c == "frame") for c in COLUMNS}
                q = tuple(values[c] for c in ("qw", "qx", "qy", "qz"))
                norm = math.sqrt(sum(c * c for c in q))
                if not norm >= MIN_QUATERNION_NORM:
                    raise DatasetError(path, f"line {line}, column qw", f"the quaternion has norm {norm:.3g}, "
                                                                        "too close to zero to give an orientation")
                if abs(norm - 1.0) <= UNIT_NORM_TOLERANCE:
                    norm = 1.0  # unit to rounding: kept bit for bit, as the renderer keeps it
                if poses and values["frame"] <= poses[-1].frame:
                    raise DatasetError(path, f"line {line}, column frame",
                                       f"frame {values['frame']} does not follow frame {poses[-1].frame}")
                poses.append(Pose(values["frame"], values["time_s"], tuple(values[c] for c in "xyz"),
                                  tuple(c / norm for c in q)))
    except OSError as error:
        raise DatasetError(path, "", error.strerror) from None
    if not poses:
        raise DatasetError(path, "", "no poses")
    return poses


def write_pose_csv(path, poses):
    """Writes the poses (anything with frame, time_s, position, orientation) atomically: the file is either
    the old one or the complete new one. Floats are written as repr(), which reads back to the same double;
    a non-finite value is a DatasetError naming the frame."""
    path = pathlib.Path(path)
    rows = []
    for p in poses:
        values = (p.time_s, *p.position, *p.orientation)
        if not all(math.isfinite(v) for v in values):
            raise DatasetError(path, f"frame {p.frame}", f"the sonar pose is not finite ({values[1:]})")
        rows.append((int(p.frame), *map(repr, map(float, values))))
    text = io.StringIO(newline="")
    out = csv.writer(text, lineterminator="\n")
    out.writerow(COLUMNS)
    out.writerows(rows)
    write_atomically(path, text.getvalue(), parents=False)
