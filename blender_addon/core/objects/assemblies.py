"""Objects made of several closed shells: the cannon (barrel, trunnions, carriage) and the anchor.

Shells may overlap (a trunnion goes through the barrel): each is closed and outward on its own, which
is what the renderer needs; the mesh's signed volume is then the sum of the parts' volumes.
"""
import math

from .mesh import Builder, arc_steps, rotation_xyz, segments_for


def _mapper(rot, offset=(0.0, 0.0, 0.0)):
    return lambda p: tuple(rot[k][0] * p[0] + rot[k][1] * p[1] + rot[k][2] * p[2] + offset[k] for k in range(3))


Z_TO_X = rotation_xyz(0.0, math.pi / 2.0, 0.0)   # Ry(90 deg): z -> x
Z_TO_Y = rotation_xyz(-math.pi / 2.0, 0.0, 0.0)  # Rx(-90 deg): z -> y


def cylinder(b, centre, rot, radius, length, name, radius_end=None):
    """A capped (optionally tapered) cylinder along the z axis turned by `rot`, centred on `centre`."""
    r1 = radius if radius_end is None else radius_end
    profile = [(0.0, -length / 2.0), (radius, -length / 2.0), (r1, length / 2.0), (0.0, length / 2.0)]
    b.lathe(profile, segments_for(max(radius, r1)), axis=_mapper(rot, centre), name=name)


def cannon_profile(values):
    """The barrel's (r, z) profile along its axis, z = 0 at the base ring, z = length at the muzzle face;
    from the cascabel's knob (z = -0.75 Rb) to the muzzle, then down the bore to 0.1 length."""
    length, rb, rm, rbore = values["length"], values["breech_diameter"] / 2.0, values["muzzle_diameter"] / 2.0, \
        values["bore"] / 2.0
    knob = [(0.0, -0.75 * rb), (0.22 * rb, -0.72 * rb), (0.32 * rb, -0.6 * rb), (0.25 * rb, -0.45 * rb),
            (0.18 * rb, -0.35 * rb), (0.55 * rb, -0.22 * rb), (0.85 * rb, -0.08 * rb), (rb, 0.0)]

    def chase(z):  # from 0.95 Rb at the base ring's end to Rm at the neck (0.85 length), straight
        return 0.95 * rb + (rm - 0.95 * rb) * (z - 0.04 * length) / (0.81 * length)
    body = [(rb, 0.04 * length), (0.95 * rb, 0.04 * length)]
    for zf in (0.3, 0.45):  # the reinforce rings' steps
        z = zf * length
        body += [(chase(z) + 0.03 * rb, z), (chase(z), z)]
    swell = [(rm, 0.85 * length), (1.12 * rm, 0.93 * length), (1.25 * rm, 0.97 * length), (1.3 * rm, 0.97 * length),
             (1.3 * rm, 0.985 * length), (1.2 * rm, length)]
    bore = [(rbore, length), (rbore, 0.1 * length), (0.0, 0.1 * length)]
    return knob + body + swell + bore


def cannon(values, seed):
    length, rb = values["length"], values["breech_diameter"] / 2.0
    n = values["segments"] or segments_for(rb)
    values["segments"] = n
    b = Builder()
    b.lathe(cannon_profile(values), n, axis=_mapper(Z_TO_X), name="barrel")
    # Trunnions, as wide as the bore, 3/7 of the length from the base ring, through the barrel.
    xt = 3.0 / 7.0 * length
    rt = _radius_at(cannon_profile(values), xt)
    s = length / 2.7  # the carriage's scale: sized for the 9 ft 12-pounder
    cheek = 0.13 * s
    span = 2.0 * (rt + (cheek if values["mount"] == "carriage" else values["bore"]))
    cylinder(b, (xt, 0.0, 0.0), Z_TO_Y, values["bore"] / 2.0, span, "trunnions")
    if values["mount"] == "carriage":
        # A naval truck carriage: two stepped cheeks the trunnions rest on, two axletrees, four trucks.
        za = 0.77 * s  # the barrel's axis above the ground: lift the barrel and trunnions onto it
        b.vertices = [(x, y, z + za) for x, y, z in b.vertices]
        for side in (-1.0, 1.0):
            y = side * (rt + cheek / 2.0)
            b.box((xt - 0.1 * s, y, (0.22 * s + za) / 2.0), (0.7 * s, cheek, za - 0.22 * s), "cheek")
            b.box((xt - 0.725 * s, y, (0.22 * s + za - 0.18 * s) / 2.0), (0.75 * s, cheek, za - 0.4 * s), "cheek")
        for xa, rw in ((xt - 0.05 * s, 0.225 * s), (xt - 0.85 * s, 0.2 * s)):
            width = 2.0 * (rt + cheek + 0.1 * s)
            b.box((xa, 0.0, rw), (0.16 * s, width, 0.14 * s), "axletree")
            for side in (-1.0, 1.0):
                cylinder(b, (xa, side * (rt + cheek + 0.05 * s), rw), Z_TO_Y, rw, 0.1 * s, "truck")
    return b.mesh("cannon", values)


def _radius_at(profile, z):
    """The outer radius of a profile at z (the outer part: before the bore), by linear interpolation."""
    outer = profile[:-3]
    for (r0, z0), (r1, z1) in zip(outer, outer[1:]):
        if z0 <= z <= z1 and z1 > z0:
            return r0 + (r1 - r0) * (z - z0) / (z1 - z0)
    raise ValueError(f"z = {z} is outside the profile")


def _prism(b, plan, z0, z1, name):
    """A convex plan polygon (x, y) extruded from z0 to z1."""
    pts = [(x, y, z0) for x, y in plan] + [(x, y, z1) for x, y in plan]
    k = len(plan)
    faces = [tuple(range(k)), tuple(range(k, 2 * k))] + [(i, (i + 1) % k, k + (i + 1) % k, k + i) for i in range(k)]
    b.convex(pts, faces, name)


def anchor(values, seed):
    s = values["shank_length"]
    n = values["segments"]
    b = Builder()
    if values["style"] == "stockless":
        # Lying flat: shank (tapered), crown, two flukes reaching towards the shank's end, a ring.
        cylinder(b, (s / 2.0, 0.0, 0.045 * s), Z_TO_X, 0.045 * s, s, "shank", radius_end=0.035 * s)
        b.box((0.01 * s, 0.0, 0.06 * s), (0.22 * s, 0.4 * s, 0.12 * s), "crown")
        for side in (-1.0, 1.0):
            plan = [(-0.05 * s, 0.06 * s), (0.15 * s, 0.06 * s), (0.55 * s, 0.24 * s), (0.35 * s, 0.34 * s),
                    (0.0 * s, 0.25 * s)]
            _prism(b, [(x, side * y) for x, y in plan], 0.0, 0.06 * s, "fluke")
        _ring(b, s, n, rotation_xyz(0.0, 0.0, 0.0), (1.06 * s, 0.0, 0.02 * s))
        return b.mesh("anchor", values)
    # Admiralty: shank along x, curved arms in the x-z plane ending in flukes, the stock across (y) at the top.
    zs = 0.0
    cylinder(b, (s / 2.0, 0.0, zs), Z_TO_X, 0.04 * s, s, "shank", radius_end=0.032 * s)
    rho, tube = 0.4 * s, 0.035 * s
    m = segments_for(tube)
    section = [(tube * math.cos(2 * math.pi * j / m), tube * math.sin(2 * math.pi * j / m)) for j in range(m)]
    for side in (-1.0, 1.0):
        steps = arc_steps(rho, 1.0, minimum=4)
        frames = []
        for i in range(steps + 1):
            phi = math.pi - side * 1.0 * i / steps
            p = (rho + rho * math.cos(phi), 0.0, zs + rho * math.sin(phi))
            t = (side * math.sin(phi), 0.0, -side * math.cos(phi))  # d p / d (arc), unit
            v = (0.0, 1.0, 0.0)
            u = (v[1] * t[2] - v[2] * t[1], v[2] * t[0] - v[0] * t[2], v[0] * t[1] - v[1] * t[0])
            frames.append((p, u, v))
        b.sweep(frames, section, name="arm")
        tip, t = frames[-1][0], _cross_y(frames[-1][1])
        angle = math.atan2(-t[2], t[0])  # rotation about y taking x onto the arm's end tangent
        rot = rotation_xyz(0.0, angle, 0.0)
        centre = (tip[0] - 0.08 * s * t[0], 0.0, tip[2] - 0.08 * s * t[2])
        b.box((0.0, 0.0, 0.0), (0.2 * s, 0.18 * s, 0.025 * s), "fluke", transform=_mapper(rot, centre))
    cylinder(b, (0.9 * s, 0.0, zs), Z_TO_Y, 0.035 * s, s, "stock")
    _ring(b, s, n, Z_TO_Y, (1.06 * s, 0.0, zs))
    return b.mesh("anchor", values)


def _ring(b, s, n, rot, centre):
    """The shackle ring: a torus of radius 0.08 s, wire 0.02 s, its axis along rot's image of z."""
    ring_r, ring_t = 0.08 * s, 0.02 * s
    m = segments_for(ring_t)
    section = [(ring_r + ring_t * math.cos(2 * math.pi * j / m), ring_t * math.sin(2 * math.pi * j / m))
               for j in range(m)]
    b.lathe(section, n or segments_for(ring_r + ring_t), axis=_mapper(rot, centre), closed=True, name="ring")


def _cross_y(u):
    """The path's tangent from a frame's u, with v = +y: t = u x v."""
    return (-u[2], 0.0, u[0])
