"""The sonar description a run resolved (sonar.json) and the geometry of its images.

Conventions (README): body frame x forward, y port, z up; azimuth theta from
+x towards +y, elevation phi from the x-y plane towards +z. The polar image
has M rows (range bins) by Nb columns (beams): row 0 is the farthest bin,
column 0 the port-most beam. Bin m (1-based) holds ranges in
(Rmin + (m - 1) dR, Rmin + m dR] and sits on row M - m; beam b is centred at
theta_b = A/2 - (b + 1/2) A/Nb. Continuous (row, column) coordinates put
integers at bin and beam centres.
"""
import json
import math
import pathlib

import numpy as np

from .errors import DatasetError

# The description's fields, defaults and limits: the schema the renderer's parser is tested against
# (tests/renderer/sonar/sonar_schema_test.cpp), shipped with the package.
SCHEMA = json.loads((pathlib.Path(__file__).with_name("sonar_description.schema.json")).read_text(encoding="utf-8"))
_FIELDS = SCHEMA["properties"]
# The fields the geometry reads; azimuth_samples may be absent (its default).
_GEOMETRY = ("azimuth_aperture_deg", "elevation_aperture_deg", "range_min_m", "range_max_m", "beams",
             "rays_per_beam", "azimuth_samples", "range_bins", "seed")
_OPTIONAL = ("azimuth_samples",)
SCHEMES = tuple(_FIELDS["elevation_scheme"]["enum"])
_BOUNDS = (("minimum", lambda v, b: v >= b, ">="), ("maximum", lambda v, b: v <= b, "<="),
           ("exclusiveMinimum", lambda v, b: v > b, ">"), ("exclusiveMaximum", lambda v, b: v < b, "<"))


def read_sonar_json(path):
    """The description as a dict, its geometry fields checked (DatasetError naming the field)."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as error:
        raise DatasetError(path, "", error.strerror) from None
    except json.JSONDecodeError as error:
        raise DatasetError(path, f"line {error.lineno}", f"not JSON: {error.msg}") from None
    check_sonar(data, path)
    return data


def _check_field(data, field, source):
    spec = _FIELDS[field]
    value = data.get(field, spec["default"] if field in _OPTIONAL else None)
    integer = spec["type"] == "integer"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)) \
            or not math.isfinite(value):
        raise DatasetError(source, f"field {field}", f"{'an integer' if integer else 'a number'} is needed, "
                                                      f"got {json.dumps(value)}")
    for key, holds, sign in _BOUNDS:
        if key in spec and not holds(value, spec[key]):
            raise DatasetError(source, f"field {field}", f"must be {sign} {spec[key]}, got {value}")
    return value


def check_sonar(data, source):
    if not isinstance(data, dict):
        raise DatasetError(source, "", "not a JSON object")
    v = {field: _check_field(data, field, source) for field in _GEOMETRY}
    if not v["range_min_m"] < v["range_max_m"]:
        raise DatasetError(source, "field range_min_m", f"must be in [0, range_max_m), got {v['range_min_m']}")
    rays = v["beams"] * v["azimuth_samples"] * v["rays_per_beam"]
    if rays > SCHEMA["x-max-rays-per-frame"]:
        raise DatasetError(source, "field rays_per_beam",
                           f"beams * azimuth_samples * rays_per_beam = {rays} rays a frame, more than the limit of "
                           f"{SCHEMA['x-max-rays-per-frame']}")
    pixels = v["beams"] * v["range_bins"]
    if pixels > SCHEMA["x-max-pixels-per-frame"]:
        raise DatasetError(source, "field range_bins", f"beams * range_bins = {pixels} pixels a frame, more than "
                                                       f"the limit of {SCHEMA['x-max-pixels-per-frame']}")
    if data.get("beam_bearings_deg"):
        raise DatasetError(source, "field beam_bearings_deg", "unequally spaced beams are not supported by this "
                                                               "version of sonarsim (equal beams only)")
    scheme = data.get("elevation_scheme", _FIELDS["elevation_scheme"]["default"])
    if scheme not in SCHEMES:
        raise DatasetError(source, "field elevation_scheme", f"one of {', '.join(SCHEMES)}, got {json.dumps(scheme)}")


def direction(azimuth, elevation):
    """(..., 3) unit body-frame vectors of azimuth theta and elevation phi (radians)."""
    azimuth, elevation = np.broadcast_arrays(np.asarray(azimuth, np.float64), np.asarray(elevation, np.float64))
    c = np.cos(elevation)
    return np.stack([c * np.cos(azimuth), c * np.sin(azimuth), np.sin(elevation)], axis=-1)


def _splitmix01(seed, index):
    """The renderer's stateless jitter in [0, 1) for (seed, ray index) arrays: splitmix64, 53 bits."""
    with np.errstate(over="ignore"):  # uint64 arithmetic wraps modulo 2^64, as in C++
        z = np.uint64(seed % (1 << 64)) + np.uint64(0x9E3779B97F4A7C15) * (np.asarray(index, np.uint64) + np.uint64(1))
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z ^= z >> np.uint64(31)
    return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


class SonarGeometry:
    """Pixel <-> (range, azimuth) <-> body frame of one sonar description (a dict as in sonar.json)."""

    def __init__(self, sonar):
        check_sonar(sonar, "sonar description")
        self.sonar = sonar
        self.rows = sonar["range_bins"]
        self.cols = sonar["beams"]
        self.range_min = float(sonar["range_min_m"])
        self.range_max = float(sonar["range_max_m"])
        self.bin_size = (self.range_max - self.range_min) / self.rows
        self.azimuth_aperture = math.radians(sonar["azimuth_aperture_deg"])
        self.elevation_aperture = math.radians(sonar["elevation_aperture_deg"])
        self.beam_width = self.azimuth_aperture / self.cols
        self.azimuth_samples = sonar.get("azimuth_samples", 1)
        self.rays_per_beam = sonar["rays_per_beam"]
        self.scheme = sonar.get("elevation_scheme", "paper")

    # --- polar image <-> (range, azimuth) -------------------------------------------------------
    def range_of_row(self, row):
        """Range (m) of a continuous row: integers are bin centres."""
        return self.range_min + (self.rows - np.asarray(row, np.float64) - 0.5) * self.bin_size

    def row_of_range(self, r):
        """Continuous row of range r (inverse of range_of_row)."""
        return self.rows - ((np.asarray(r, np.float64) - self.range_min) / self.bin_size + 0.5)

    def azimuth_of_col(self, col):
        """Azimuth (rad) of a continuous column: integers are beam centres."""
        return self.azimuth_aperture / 2 - (np.asarray(col, np.float64) + 0.5) * self.beam_width

    def col_of_azimuth(self, theta):
        return (self.azimuth_aperture / 2 - np.asarray(theta, np.float64)) / self.beam_width - 0.5

    def bin_row(self, r):
        """The image row whose bin holds range r (paper eq. 2: m = ceil((r - Rmin) / dR)), -1 outside (Rmin, Rmax]."""
        r = np.asarray(r, np.float64)
        with np.errstate(invalid="ignore"):
            m = np.clip(np.ceil((r - self.range_min) / (self.range_max - self.range_min) * self.rows), 1, self.rows)
            inside = (r > self.range_min) & (r <= self.range_max)
        return np.where(inside, self.rows - m, -1).astype(np.int64)

    def beam_col(self, theta):
        """The beam (column) whose width holds azimuth theta, -1 outside the aperture."""
        u = (self.azimuth_aperture / 2 - np.asarray(theta, np.float64)) / self.beam_width
        b = np.floor(u)
        return np.where((u >= 0) & (u <= self.cols), np.minimum(b, self.cols - 1), -1).astype(np.int64)

    def pixel_to_polar(self, row, col):
        """(range, azimuth) of continuous pixel coordinates."""
        return self.range_of_row(row), self.azimuth_of_col(col)

    def polar_to_pixel(self, r, theta):
        """Continuous (row, column) of a range and azimuth."""
        return self.row_of_range(r), self.col_of_azimuth(theta)

    # --- (range, azimuth, elevation) <-> body ---------------------------------------------------
    def polar_to_body(self, r, theta, phi):
        """(..., 3) body-frame point at range r, azimuth theta, elevation phi."""
        return np.asarray(r, np.float64)[..., None] * direction(theta, phi)

    def pixel_to_body(self, row, col, phi):
        """(..., 3) body-frame point of a pixel's range and azimuth at elevation phi (any elevation:
        a pixel stands for the whole arc of elevations of its range and azimuth)."""
        r, theta = self.pixel_to_polar(row, col)
        return self.polar_to_body(*np.broadcast_arrays(r, theta, np.asarray(phi, np.float64)))

    @staticmethod
    def body_to_polar(points):
        """(range, azimuth, elevation) of (..., 3) body-frame points."""
        p = np.asarray(points, np.float64)
        r = np.linalg.norm(p, axis=-1)
        theta = np.arctan2(p[..., 1], p[..., 0])
        phi = np.arcsin(np.divide(p[..., 2], r, out=np.zeros_like(r), where=r > 0))
        return r, theta, phi

    def body_to_pixel(self, points):
        """Continuous (row, column) of (..., 3) body-frame points (their elevation is dropped)."""
        r, theta, _ = self.body_to_polar(points)
        return self.polar_to_pixel(r, theta)

    def pixel_to_world(self, row, col, phi, pose):
        return pose.body_to_world(self.pixel_to_body(row, col, phi))

    def world_to_pixel(self, points, pose):
        return self.body_to_pixel(pose.world_to_body(points))

    # --- the rays (the EXR's rays part) ---------------------------------------------------------
    def ray_azimuths(self):
        """(Nb * azimuth_samples,) azimuth of each ray column, port to starboard."""
        s = self.azimuth_samples
        col = np.arange(self.cols * s)
        return (self.azimuth_of_col(col // s) + self.beam_width / 2 - (col % s + 0.5) * self.beam_width / s)

    def ray_elevations(self):
        """(Nr, Nb * azimuth_samples) elevation of each ray, row 0 the highest, as the renderer casts them."""
        E, nr, cols = self.elevation_aperture, self.rays_per_beam, self.cols * self.azimuth_samples
        row = np.arange(nr, dtype=np.float64)
        if self.scheme == "footprint" and nr > 1:
            phi = E / 2 - row * (E / (nr - 1))
            phi[-1] = -E / 2
            return np.repeat(phi[:, None], cols, axis=1)
        h = E / nr
        if self.scheme == "stratified":
            upper = E / 2 - row * h
            lower = np.append(E / 2 - (row[:-1] + 1) * h, -E / 2)
            seed = self.sonar["seed"]
            jitter = _splitmix01(seed, np.arange(nr * cols).reshape(nr, cols))
            return upper[:, None] - jitter * (upper - lower)[:, None]
        return np.repeat((E / 2 - (row + 0.5) * h)[:, None], cols, axis=1)

    def ray_directions(self):
        """(Nr, Nb * azimuth_samples, 3) unit body-frame direction of every ray."""
        return direction(self.ray_azimuths()[None, :], self.ray_elevations())

    def rays_to_body(self, ranges):
        """(Nr, Nb * azimuth_samples, 3) body-frame hit points of an EXR range layer (0 where no hit)."""
        return np.asarray(ranges, np.float64)[..., None] * self.ray_directions()

    def fan(self, height=None):
        """The Cartesian fan of this sonar, `height` pixels high (default: as many as range bins)."""
        from .fan import FanGeometry
        return FanGeometry(self, self.rows if height is None else height)
