"""Chain, rock, concrete block and box."""
import math
import random

from .mesh import CHORD_M, Builder, arc_steps, rotation_xyz, segments_for

# Stud-less common link (ISO 1704 proportions): 6 d long and 3.6 d wide outside, for wire diameter d.
LINK_LENGTH, LINK_WIDTH = 6.0, 3.6


def link_geometry(d):
    """(tube radius, bend radius of the centre line, straight length of each side) of a link of wire d."""
    r = d / 2.0
    bend = (LINK_WIDTH * d - d) / 2.0
    straight = LINK_LENGTH * d - 2.0 * bend - d
    return r, bend, straight


def _link_frames(bend, straight, steps):
    """Frames (origin, u, v) around a link's stadium centre line in its x-y plane, u x v along the path."""
    frames = []
    for cx, a0 in ((straight / 2.0, -math.pi / 2.0), (-straight / 2.0, math.pi / 2.0)):
        for i in range(steps + 1):
            a = a0 + math.pi * i / steps
            u = (math.cos(a), math.sin(a), 0.0)
            frames.append(((cx + bend * u[0], bend * u[1], 0.0), u, (0.0, 0.0, -1.0)))
    return frames


def chain(values, seed):
    d = values["wire_diameter"]
    r, bend, straight = link_geometry(d)
    m = values["segments"] or segments_for(r)
    steps = arc_steps(bend + r, math.pi, minimum=2)
    values["segments"], values["bend_steps"] = m, steps
    section = [(r * math.cos(2.0 * math.pi * j / m), r * math.sin(2.0 * math.pi * j / m)) for j in range(m)]
    frames = _link_frames(bend, straight, steps)
    pitch = LINK_LENGTH * d - 2.0 * d  # the inside length: neighbouring links touch
    kappa = values["curvature"]
    b = Builder()
    for i in range(values["links"]):
        s = i * pitch
        if kappa > 0.0:
            centre, yaw = (math.sin(kappa * s) / kappa, (1.0 - math.cos(kappa * s)) / kappa), kappa * s
        else:
            centre, yaw = (s, 0.0), 0.0
        rot = rotation_xyz(math.pi / 4.0 if i % 2 == 0 else -math.pi / 4.0, 0.0, yaw)

        def move(p, q=rot, c=centre):
            return tuple(q[k][0] * p[0] + q[k][1] * p[1] + q[k][2] * p[2] + (c[k] if k < 2 else 0.0) for k in range(3))

        def move_dir(p, q=rot):
            return tuple(q[k][0] * p[0] + q[k][1] * p[1] + q[k][2] * p[2] for k in range(3))

        b.sweep([(move(o), move_dir(u), move_dir(v)) for o, u, v in frames], section, closed=True, name="link")
    return b.mesh("chain", values)


def icosphere(level):
    """Unit icosphere: (vertices on the unit sphere, triangles outward), 20 * 4**level faces."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [tuple(c / math.sqrt(1.0 + t * t) for c in v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache, out = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = [(verts[a][k] + verts[b][k]) / 2.0 for k in range(3)]
                n = math.sqrt(sum(c * c for c in p))
                verts.append(tuple(c / n for c in p))
                cache[key] = len(verts) - 1
            return cache[key]
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    return verts, faces


def rock_level(radius):
    """Icosphere subdivisions of a rock of `radius`: at least ROCK_MIN_LEVEL, whose edges (about 1.1 r / 16)
    put four or more along the grain's shortest waves and draw the facets' ridges; more where the chord
    rule (edges below sqrt(8 CHORD_M r)) asks for them, on rocks over about 4 m."""
    edge = math.sqrt(8.0 * CHORD_M * radius)
    level = ROCK_MIN_LEVEL
    while level < 6 and 1.1 * radius / 2 ** level > edge:
        level += 1
    return level


# The rock's displacement, as shares of `roughness` (rho): lumps up to ROCK_LUMPS rho out or in, facets
# cut ROCK_CUT[0] rho to ROCK_CUT[1] rho deep into the sphere, and a ridged grain of ROCK_GRAIN rho on top:
# the radius stays within 1 +- rho of the ellipsoid's (ROCK_CUT[1] + ROCK_GRAIN = 1, ROCK_LUMPS + ROCK_GRAIN < 1).
ROCK_LUMPS, ROCK_CUT, ROCK_GRAIN = 0.5, (0.3, 0.85), 0.15
ROCK_MIN_LEVEL = 4
ROCK_WAVES = 6  # plane waves an octave


def _waves(rng, octaves, base):
    """Plane waves (direction, angular frequency, phase, amplitude) of `octaves` octaves from `base`."""
    out = []
    for o in range(octaves):
        for _ in range(ROCK_WAVES):
            out.append((_unit(rng), base * 2 ** o * rng.uniform(0.8, 1.25), rng.uniform(0.0, 2.0 * math.pi),
                        0.5 ** o))
    return out


def _unit(rng):
    z = rng.uniform(-1.0, 1.0)
    a = rng.uniform(0.0, 2.0 * math.pi)
    w = math.sqrt(1.0 - z * z)
    return (w * math.cos(a), w * math.sin(a), z)


def rock(values, seed):
    """A seeded boulder on the unit sphere, then scaled to the ellipsoid (elongation, flatness).

    Radius s(p) of direction p (|p| = 1), rho = roughness:
      lumps    c(p) = 1 + 0.5 rho L(p), L in [-1, 1]: two octaves of plane waves (smooth, large);
      facets   s0(p) = min(c(p), min_i h_i / (n_i . p) over n_i . p > 0): planes cut flat fracture faces
               into the lumps, meeting in ridges; 1 - h_i in [0.3 rho, 0.85 rho]; n_0 = -z, cut the deepest:
               the face it rests on;
      grain    s(p) = s0(p) + 0.15 rho G(p), G in [-1, 1]: three octaves of ridged waves (1 - 2|sin|),
               the creases of a weathered face.
    So 1 - rho <= s <= 1 + rho. Every vertex moves along its own direction, so the surface stays star-shaped
    about the centre: closed and outward for any parameters.
    """
    ry = values["diameter"] / 2.0
    axes = (ry * values["elongation"], ry, ry * values["flatness"])
    level = values["subdivisions"] or rock_level(max(axes))
    values["subdivisions"] = level
    rho = values["roughness"]
    rng = random.Random(seed)
    lumps = _waves(rng, 2, 1.5)
    grain = _waves(rng, 3, 5.0)
    planes = [((0.0, 0.0, -1.0), 1.0 - ROCK_CUT[1] * rho)]  # the face it rests on
    planes += [(_unit(rng), 1.0 - rho * rng.uniform(*ROCK_CUT)) for _ in range(values["facets"] - 1)]
    lump_norm = sum(w[3] for w in lumps)
    grain_norm = sum(w[3] for w in grain)

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    verts, faces = icosphere(level)
    out = []
    for p in verts:
        s = 1.0 + ROCK_LUMPS * rho * sum(a * math.sin(f * dot(n, p) + ph) for n, f, ph, a in lumps) / lump_norm
        for n, h in planes[:values["facets"]]:
            c = dot(n, p)
            if c * s > h:
                s = h / c
        g = sum(a * (1.0 - 2.0 * abs(math.sin(f * dot(n, p) + ph))) for n, f, ph, a in grain) / grain_norm
        s += ROCK_GRAIN * rho * g
        out.append(tuple(s * axes[k] * p[k] for k in range(3)))
    b = Builder()
    b.begin("rock")
    for p in out:
        b.vertex(p)
    for f in faces:
        b.face(f)
    b.end()
    return b.mesh("rock", values)


def box(values, seed):
    b = Builder()
    b.box((0.0, 0.0, values["height"] / 2.0), (values["width"], values["depth"], values["height"]), "box")
    return b.mesh("box", values)


def concrete_block(values, seed):
    half = (values["width"] / 2.0, values["depth"] / 2.0, values["height"] / 2.0)
    c = values["bevel"]
    b = Builder()
    if c == 0.0:
        b.box((0.0, 0.0, half[2]), (values["width"], values["depth"], values["height"]), "block")
        return b.mesh("concrete_block", values)
    corners = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]

    def index(signs, axis):  # the corner's point lying on the face of `axis`
        return corners.index(tuple(signs)) * 3 + axis
    points = []
    for signs in corners:
        for axis in range(3):
            points.append(tuple(signs[k] * (half[k] if k == axis else half[k] - c) + (half[2] if k == 2 else 0.0)
                                for k in range(3)))
    faces = []
    for a in range(3):
        bb, g = (a + 1) % 3, (a + 2) % 3
        for s in (-1, 1):
            quad = []
            for sb, sg in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                signs = [0, 0, 0]
                signs[a], signs[bb], signs[g] = s, sb, sg
                quad.append(index(signs, a))
            faces.append(tuple(quad))
        for sb in (-1, 1):  # the chamfers along axis a, between the faces of bb and g
            for sg in (-1, 1):
                quad = []
                for sa, axis in ((-1, bb), (1, bb), (1, g), (-1, g)):
                    signs = [0, 0, 0]
                    signs[a], signs[bb], signs[g] = sa, sb, sg
                    quad.append(index(signs, axis))
                faces.append(tuple(quad))
    for signs in corners:
        faces.append(tuple(index(signs, axis) for axis in range(3)))
    b.convex(points, faces, "block")
    return b.mesh("concrete_block", values)
