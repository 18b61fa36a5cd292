"""Objects of revolution: barrel, bottle, tyre, pipe, mines (profiles turned about an axis)."""
import math

from .mesh import CHORD_M, Builder, arc_steps, rotation_xyz, segments_for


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


def along_x(p):
    """z-axis objects laid along x: (x, y, z) -> (z, x, y), a rotation (keeps the faces outward)."""
    return (p[2], p[0], p[1])


def tyre(values, seed):
    """An elliptic torus about z: section semi-axes a (radial) and b (axial), centre circle Rc."""
    outer, rim = values["outer_diameter"], values["rim_diameter"]
    rc, a, half = (outer + rim) / 4.0, (outer - rim) / 4.0, values["width"] / 2.0
    n = _segments(values, outer / 2.0)
    m = segments_for(max(a, half))
    values["segments"] = n
    values["section_segments"] = m
    section = [(rc + a * math.cos(2.0 * math.pi * j / m), half + half * math.sin(2.0 * math.pi * j / m))
               for j in range(m)]
    b = Builder()
    b.lathe(section, n, closed=True, name="tyre")
    blocks, depth = values["tread_blocks"], values["tread_depth"]
    if blocks:
        # Blocks on the tread, half the pitch long, 0.7 of the width across, sunk to 0.6 a into the tyre.
        pitch = 2.0 * math.pi * (rc + a) / blocks
        inner = rc + 0.6 * a
        size = (rc + a + depth - inner, 0.5 * pitch, 0.7 * values["width"])
        for k in range(blocks):
            rot = rotation_xyz(0.0, 0.0, 2.0 * math.pi * (k + 0.5) / blocks)
            b.box(((inner + rc + a + depth) / 2.0, 0.0, half), size, "tread_block",
                  transform=lambda p, r=rot: tuple(r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2] for i in range(3)))
    return b.mesh("tyre", values)


def pipe(values, seed):
    ro = values["outer_diameter"] / 2.0
    ri, length = ro - values["wall"], values["length"]
    n = _segments(values, ro)
    values["segments"] = n
    b = Builder()
    b.lathe([(ri, 0.0), (ro, 0.0), (ro, length), (ri, length)], n, axis=along_x, closed=True, name="pipe")
    return b.mesh("pipe", values)


def mine_cylinder(values, seed):
    r, length, f = values["diameter"] / 2.0, values["length"], values["end_radius"]
    profile = [(0.0, 0.0)]
    if f > 0.0:
        steps = arc_steps(f, math.pi / 2.0)
        for i in range(steps + 1):  # the lower end's rounded edge, centre (r - f, f)
            t = -math.pi / 2.0 + (math.pi / 2.0) * i / steps
            profile.append((r - f + f * math.cos(t), f + f * math.sin(t)))
        for i in range(steps + 1):  # the upper one, centre (r - f, length - f)
            t = (math.pi / 2.0) * i / steps
            profile.append((r - f + f * math.cos(t), length - f + f * math.sin(t)))
    else:
        profile += [(r, 0.0), (r, length)]
    profile.append((0.0, length))
    n = _segments(values, r)
    values["segments"] = n
    b = Builder()
    b.lathe(profile, n, axis=along_x, name="mine_cylinder")
    return b.mesh("mine_cylinder", values)


def sphere_profile(radius, rings):
    """A half circle from the south pole to the north pole in `rings` equal steps of latitude."""
    return [(radius * math.sin(math.pi * i / rings) if 0 < i < rings else 0.0,
             radius - radius * math.cos(math.pi * i / rings)) for i in range(rings + 1)]


def mine_sphere(values, seed):
    r = values["diameter"] / 2.0
    n = _segments(values, r)
    values["segments"] = n
    b = Builder()
    b.lathe(sphere_profile(r, n // 2), n, name="sphere")
    horns = values["horns"]
    if horns:
        # Hertz horns: one at the top, the rest in a ring 50 degrees from it; each a capped cylinder of
        # radius 0.025 x diameter, from 0.9 r inside the sphere to horn_length beyond its surface.
        rh = 0.025 * values["diameter"]
        m = segments_for(rh)
        profile = [(0.0, 0.9 * r), (rh, 0.9 * r), (rh, r + values["horn_length"]), (0.0, r + values["horn_length"])]
        dirs = [(0.0, 0.0)] + [(math.radians(50.0), 2.0 * math.pi * k / (horns - 1)) for k in range(horns - 1)]
        for polar, azimuth in dirs:
            rot = rotation_xyz(0.0, polar, azimuth)
            b.lathe(profile, m, name="horn",
                    axis=lambda p, q=rot: tuple(q[i][0] * p[0] + q[i][1] * p[1] + q[i][2] * p[2] for i in (0, 1))
                    + (q[2][0] * p[0] + q[2][1] * p[1] + q[2][2] * p[2] + r,))
    return b.mesh("mine_sphere", values)


def bottle_radius(values, z):
    """The bottle's radius at height z: body, cosine shoulder, neck with a lip bead at the top."""
    r, rn, h = values["diameter"] / 2.0, values["neck_diameter"] / 2.0, values["height"]
    z_body = h - values["neck_length"] - values["shoulder"]
    if z <= z_body:
        return r
    if z < z_body + values["shoulder"]:
        s = (z - z_body) / values["shoulder"]
        return rn + (r - rn) * (1.0 + math.cos(math.pi * s)) / 2.0
    return rn * 1.15 if z >= h - lip_height(values) else rn


def lip_height(values):
    return min(0.015, values["neck_length"] / 3.0)


def bottle(values, seed):
    r, rn, h = values["diameter"] / 2.0, values["neck_diameter"] / 2.0, values["height"]
    z_body = h - values["neck_length"] - values["shoulder"]
    z_lip = h - lip_height(values)
    steps = _curve_steps((r - rn) * (math.pi / values["shoulder"]) ** 2 / 2.0, values["shoulder"])
    profile = [(0.0, 0.0), (r, 0.0)]
    for i in range(steps + 1):
        z = z_body + values["shoulder"] * i / steps
        profile.append((bottle_radius(values, z), z))
    profile += [(rn, z_lip), (rn * 1.15, z_lip), (rn * 1.15, h), (0.0, h)]
    n = _segments(values, r)
    values["segments"] = n
    b = Builder()
    b.lathe(profile, n, name="bottle")
    return b.mesh("bottle", values)
