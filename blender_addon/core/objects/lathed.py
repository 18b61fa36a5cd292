"""Objects of revolution: barrel, bottle, tyre, pipe, mines (profiles turned about an axis)."""
import math

from .mesh import CHORD_M, Builder, arc_steps, segments_for


def _segments(values, radius):
    return values["segments"] or segments_for(radius)


def _curve_steps(curvature, length):
    """Steps along a profile of that greatest curvature (1/m) whose chord error stays below CHORD_M."""
    if curvature <= 0.0:
        return 1
    return max(1, math.ceil(length / math.sqrt(8.0 * CHORD_M / curvature)))


def barrel_radius(values, z):
    """The body's radius at height z: the end radius plus a parabolic bulge (without hoops)."""
    r, h = values["diameter"] / 2.0, values["height"]
    u = 2.0 * z / h - 1.0
    return r * (1.0 + values["bulge"] * (1.0 - u * u))


def barrel(values, seed):
    h, t = values["height"], values["hoop_height"]
    r_end = values["diameter"] / 2.0
    curvature = 8.0 * r_end * values["bulge"] / (h * h)
    zs = {0.0, h}
    n = _curve_steps(curvature, h)
    zs.update(h * i / n for i in range(n + 1))
    hoops = []
    if t > 0.0:
        for i in range(values["hoops"]):
            zc = h * (i + 1) / (values["hoops"] + 1)
            hoops.append((zc - values["hoop_width"] / 2.0, zc + values["hoop_width"] / 2.0))
    for a, b in hoops:
        zs = {z for z in zs if not a < z < b}
        zs.update((a, b))
    profile = [(0.0, 0.0)]
    for z in sorted(zs):
        r = barrel_radius(values, z)
        edge = [e for e in hoops if z in e]
        if edge:  # a step up onto the hoop at its lower edge, down at its upper edge
            lower = z == edge[0][0]
            profile += [(r, z), (r + t, z)] if lower else [(r + t, z), (r, z)]
        else:
            profile.append((r, z))
    profile.append((0.0, h))
    segments = _segments(values, r_end * (1.0 + values["bulge"]) + t)
    values["segments"] = segments
    b = Builder()
    b.lathe(profile, segments, name="barrel")
    return b.mesh("barrel", values)


def _not_yet(values, seed):
    raise NotImplementedError("this kind's generator is not written yet")


bottle = tyre = pipe = mine_cylinder = mine_sphere = _not_yet
