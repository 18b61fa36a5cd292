"""The sonar description a run resolved (sonar.json) and the geometry of its images.

Conventions (README): body frame x forward, y port, z up; azimuth theta from
+x towards +y, elevation phi from the x-y plane towards +z. The polar image
has M rows (range bins) by Nb columns (beams): row 0 is the farthest bin,
column 0 the port-most beam. Bin m (1-based) holds ranges in
(Rmin + (m - 1) dR, Rmin + m dR] and sits on row M - m; beam b is centred at
theta_b = A/2 - (b + 1/2) A/Nb. Continuous (row, column) coordinates put
integers at bin and beam centres.
"""
import math

import numpy as np

from . import description
from .errors import DatasetError

SCHEMES = next(f.items for f in description.FIELDS if f.key == "elevation_scheme")


def read_sonar_json(path):
    """The description, complete (defaults filled in) and checked (DatasetError naming the file and field)."""
    data = description.load(path)
    _check_geometry(data, path)
    return data


def check_sonar(data, source):
    """The complete description of `data` (a dict as in sonar.json), checked as read_sonar_json checks it."""
    data = description.parse(data, source)
    _check_geometry(data, source)
    return data


def _check_geometry(data, source):
    if data["beam_bearings_deg"]:
        raise DatasetError(source, "field beam_bearings_deg", "unequally spaced beams are not supported by this "
                                                               "version of sonarsim (equal beams only)")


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
        self.sonar = sonar = check_sonar(sonar, "sonar description")
        self.rows = sonar["range_bins"]
        self.cols = sonar["beams"]
        self.range_min = float(sonar["range_min_m"])
        self.range_max = float(sonar["range_max_m"])
        self.bin_size = (self.range_max - self.range_min) / self.rows
        self.azimuth_aperture = math.radians(sonar["azimuth_aperture_deg"])
        self.elevation_aperture = math.radians(sonar["elevation_aperture_deg"])
        self.beam_width = self.azimuth_aperture / self.cols
        self.azimuth_samples = sonar["azimuth_samples"]
        self.rays_per_beam = sonar["rays_per_beam"]
        self.scheme = sonar["elevation_scheme"]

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
