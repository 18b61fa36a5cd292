"""Wire outline of a sonar's field of view, in the sonar body frame (x forward, y port, z up)."""
import math

from . import sonarsim


def fan_wireframe(azimuth_aperture_deg, elevation_aperture_deg, range_min, range_max, segments=16):
    """(vertices, edges): arcs of the window's four corners' edges at both ranges, and the radial edges."""
    half_az = math.radians(azimuth_aperture_deg) / 2
    half_el = math.radians(elevation_aperture_deg) / 2
    verts, edges = [], []

    def point(r, az, el):
        verts.append(tuple(float(c) for c in r * sonarsim.direction(az, el)))
        return len(verts) - 1

    def arc(r, fixed_el=None, fixed_az=None):
        ids = []
        for i in range(segments + 1):
            t = i / segments
            if fixed_el is not None:
                ids.append(point(r, half_az - 2 * half_az * t, fixed_el))
            else:
                ids.append(point(r, fixed_az, half_el - 2 * half_el * t))
        edges.extend(zip(ids, ids[1:]))

    ranges = [r for r in (range_min, range_max) if r > 0]
    for r in ranges:
        arc(r, fixed_el=half_el)
        arc(r, fixed_el=-half_el)
        arc(r, fixed_az=half_az)
        arc(r, fixed_az=-half_az)
    inner = range_min if range_min > 0 else 0.0
    for az in (half_az, -half_az):
        for el in (half_el, -half_el):
            edges.append((point(inner, az, el), point(range_max, az, el)))
    # The boresight, so that the forward direction reads at a glance.
    edges.append((point(inner, 0.0, 0.0), point(range_max, 0.0, 0.0)))
    return verts, edges
