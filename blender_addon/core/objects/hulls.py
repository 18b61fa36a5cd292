"""Hulls: the small open boat and the wreck section, lofted from half-elliptic sections with thickness.

A station's section is the half ellipse y = -b cos(theta), z = z_top - d sin(theta), theta in [0, pi]
(port gunwale, keel, starboard gunwale), and inside it the same with b - t and d - t: a band of
thickness t at the sides and the keel, closed along the gunwale. Band area with m chords per half:
(m / 2) sin(pi / m) (b d - (b - t)(d - t)).
"""
import math
import random

from .mesh import Builder, segments_for


def _band(x, z_top, b, d, t, thetas):
    """One station's closed loop: the outer half ellipse from port to starboard, the inner one back."""
    outer = [(x, -b * math.cos(a), z_top - d * math.sin(a)) for a in thetas]
    inner = [(x, -(b - t) * math.cos(a), z_top - (d - t) * math.sin(a)) for a in thetas]
    return outer + inner[::-1]


def boat_lines(values, u):
    """(gunwale height, half-breadth, depth) of the boat's outer surface at u = 2x / length (stern -1, bow +1)."""
    half, depth, t = values["beam"] / 2.0, values["depth"], values["thickness"]
    z_top = depth + values["sheer"] * u * u
    if u >= 0.0:  # fine bow: an elliptic waterline closing on a stem 4 t wide; the forefoot rises
        b = max(2.0 * t, half * math.sqrt(max(0.0, 1.0 - u * u)))
        z_keel = 0.7 * depth * u ** 3
    else:  # full stern ending in a transom
        tau = values["transom"]
        b = half * (tau + (1.0 - tau) * (1.0 - u * u))
        z_keel = 0.25 * depth * u * u
    return z_top, b, z_top - z_keel


def boat(values, seed):
    length, t = values["length"], values["thickness"]
    n = values["segments"] or segments_for(max(values["beam"] / 2.0, values["depth"]))
    n += n % 2
    m = n // 2
    stations = max(16, math.ceil(length / 0.3) * 2)  # even: a station amidships (u = 0), about 0.15 m apart
    values["segments"], values["stations"] = n, stations
    thetas = [math.pi * j / m for j in range(m + 1)]
    rows = []
    for i in range(stations + 1):
        u = -1.0 + 2.0 * i / stations
        z_top, b, d = boat_lines(values, u)
        rows.append(_band(u * length / 2.0, z_top, b, d, t, thetas))
    bld = Builder()
    bld.loft(rows, name="hull")
    count = values["thwarts"]
    for k in range(count):
        # Seats 0.22 m fore and aft, 25 mm thick, 0.25 x depth below the gunwale, reaching into the shell.
        u = -0.6 + 1.1 * (k + 0.5) / count
        z_top, b, d = boat_lines(values, u)
        drop = 0.25 * values["depth"]
        span = (b - t) * math.sqrt(max(0.0, 1.0 - (drop / (d - t)) ** 2)) + t / 2.0
        bld.box((u * length / 2.0, 0.0, z_top - drop - 0.0125), (0.22, 2.0 * span, 0.025), name="thwart")
    return bld.mesh("boat", values)


def tear(values, seed):
    """The wreck's torn sides: for each side a smooth seeded function of x giving the angle (from the
    gunwale, theta) down to which the side is gone; damage 0: intact, 1: up to 0.4 pi torn."""
    rng = random.Random(seed)
    sides = []
    for _ in range(2):
        waves = [(rng.uniform(0.5, 3.0), rng.uniform(0.0, 2.0 * math.pi)) for _ in range(3)]
        sides.append(waves)
    length = values["length"]

    def angle(side, x):
        s = sum(math.sin(2.0 * math.pi * f * x / length + ph) for f, ph in sides[side]) / 3.0  # in [-1, 1]
        return values["damage"] * 0.4 * math.pi * (0.5 + 0.5 * s)
    return angle


def wreck(values, seed):
    length, half, depth, t = values["length"], values["beam"] / 2.0, values["depth"], values["thickness"]
    n = values["segments"] or segments_for(max(half, depth))
    n += n % 2
    m = n // 2
    stations = max(8, math.ceil(length / 0.3) * 2)
    values["segments"], values["stations"] = n, stations
    angle = tear(values, seed)

    def thetas(x):
        a, b = angle(0, x), math.pi - angle(1, x)
        return [a + (b - a) * j / m for j in range(m + 1)]
    rows = []
    for i in range(stations + 1):
        x = -length / 2.0 + length * i / stations
        rows.append(_band(x, depth, half, depth, t, thetas(x)))
    bld = Builder()
    bld.loft(rows, name="shell")
    f = values["frame_size"]
    if f > 0.0:
        # Frames (ribs) inside the shell: bands f deep, sided min(f, spacing / 2), sunk t / 2 into the shell.
        siding = min(f, values["frame_spacing"] / 2.0)
        count = int((length - siding) // values["frame_spacing"]) + 1
        start = -(count - 1) * values["frame_spacing"] / 2.0
        for k in range(count):
            xc = start + k * values["frame_spacing"]
            th = thetas(xc)
            rows = [_band(x, depth, half - t / 2.0, depth - t / 2.0, t / 2.0 + f, th)
                    for x in (xc - siding / 2.0, xc + siding / 2.0)]
            bld.loft(rows, name="frame")
    return bld.mesh("wreck", values)
