"""The Cartesian fan (fan_NNNNNN.png): the polar image drawn in the sonar's x-y plane.

The sonar is at the bottom centre, range upwards, port on the left. One pixel
is Rmax / height metres; the image is as wide as the fan's widest point, with
an odd width so that the boresight runs down the centre column. Pixel centres
are at integer (x, y), x to the right, y down; the apex is at
x = (width - 1) / 2, y = height - 1/2. Each fan pixel inside the window
(Rmin < r <= Rmax, |theta| <= A/2) is the bilinear value of the polar image at
its (row, column), as the renderer draws it; the rest are 0. The label masks'
fans (--labels --fan) take the nearest polar pixel instead (nearest()).
"""
import math

import numpy as np


class FanGeometry:
    def __init__(self, geometry, height):
        if not height >= 1:
            raise ValueError(f"fan height must be at least 1, got {height}")
        self.geometry = geometry
        self.height = int(height)
        self.pixels_per_metre = self.height / geometry.range_max
        half_extent = self.height * math.sin(min(geometry.azimuth_aperture, math.pi) / 2)
        self.half_width = max(0, math.ceil(half_extent - 0.5))
        self.width = 2 * self.half_width + 1
        self._taps = None

    @property
    def shape(self):
        return self.height, self.width

    def pixel_to_plane(self, x, y):
        """(forward, port) metres in the body x-y plane of fan pixel coordinates (x, y)."""
        forward = (self.height - (np.asarray(y, np.float64) + 0.5)) / self.pixels_per_metre
        port = (self.half_width - np.asarray(x, np.float64)) / self.pixels_per_metre
        return forward, port

    def plane_to_pixel(self, forward, port):
        x = self.half_width - np.asarray(port, np.float64) * self.pixels_per_metre
        y = self.height - 0.5 - np.asarray(forward, np.float64) * self.pixels_per_metre
        return x, y

    def pixel_to_polar(self, x, y):
        """(range, azimuth) of fan pixel coordinates."""
        forward, port = self.pixel_to_plane(x, y)
        return np.hypot(forward, port), np.arctan2(port, forward)

    def polar_to_pixel(self, r, theta):
        r, theta = np.asarray(r, np.float64), np.asarray(theta, np.float64)
        return self.plane_to_pixel(r * np.cos(theta), r * np.sin(theta))

    def mask(self):
        """(height, width) bool: the pixels inside the fan's window."""
        g = self.geometry
        y, x = np.mgrid[0:self.height, 0:self.width]
        r, theta = self.pixel_to_polar(x, y)
        return (r > g.range_min) & (r <= g.range_max) & (np.abs(theta) <= g.azimuth_aperture / 2)

    def _lookup(self):
        if self._taps is None:
            g = self.geometry
            inside = self.mask()
            y, x = np.nonzero(inside)
            r, theta = self.pixel_to_polar(x, y)
            taps = []
            for u, n in ((g.row_of_range(r), g.rows), (g.col_of_azimuth(theta), g.cols)):
                u = np.clip(u, 0.0, n - 1)
                i0 = np.minimum(u.astype(np.int64), n - 1)
                taps.append((i0, np.minimum(i0 + 1, n - 1), (u - i0).astype(np.float32)))
            self._taps = (y, x, taps)
        return self._taps

    def from_polar(self, polar):
        """The fan of a polar image (rows x beams): uint8 in -> uint8 out, rounded as the renderer rounds
        (float32 arithmetic, the same order); float in -> float32 out, not rounded."""
        g = self.geometry
        polar = np.asarray(polar)
        if polar.shape != (g.rows, g.cols):
            raise ValueError(f"polar image is {polar.shape}, the sonar's is {(g.rows, g.cols)}")
        y, x, ((r0, r1, rt), (c0, c1, ct)) = self._lookup()
        p = polar.astype(np.float32)
        upper = p[r0, c0] + ct * (p[r0, c1] - p[r0, c0])
        lower = p[r1, c0] + ct * (p[r1, c1] - p[r1, c0])
        value = upper + rt * (lower - upper)
        if polar.dtype == np.uint8:
            out = np.zeros(self.shape, np.uint8)
            out[y, x] = (value + np.float32(0.5)).astype(np.uint8)
        else:
            out = np.zeros(self.shape, np.float32)
            out[y, x] = value
        return out

    def nearest(self, polar):
        """The fan of a polar mask (rows x beams) as the renderer draws the label masks: each fan pixel inside the
        window takes the value of its nearest polar pixel, never a blend (the bilinear taps' row and column whose
        weight is at least 1/2, a tie going to the second tap); the rest are 0. Same dtype as `polar`."""
        g = self.geometry
        polar = np.asarray(polar)
        if polar.shape != (g.rows, g.cols):
            raise ValueError(f"polar mask is {polar.shape}, the sonar's is {(g.rows, g.cols)}")
        y, x, ((r0, r1, rt), (c0, c1, ct)) = self._lookup()
        out = np.zeros(self.shape, polar.dtype)
        out[y, x] = polar[np.where(rt < 0.5, r0, r1), np.where(ct < 0.5, c0, c1)]
        return out
