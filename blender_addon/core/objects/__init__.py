"""The sonar object library: parametric, seeded meshes of objects found on the seabed (Blender-free).

    mesh = generate("barrel", seed=0, diameter=0.6)    # a Mesh in the object's frame
    params = sample_params("cannon", random.Random(3))  # random parameters within the kind's ranges
    moved = place(mesh, burial=0.3, tilt=(0.1, 0.0), yaw=1.0)

Object frame: metres, z up, centred on x/y (the bounding box's centre), lowest point at z = 0. Faces
are triangles and quads, counter-clockwise seen from outside; every shell is closed (check_closed).
KINDS lists each kind's class name (the class catalogue's), default parameters with their sources,
the ranges sample_params draws from, its default reflectivity and `acoustic` (a dict left for the
scattering parameters). docs/objects/README.md describes the kinds, sizes and triangle counts.
"""
import math

from . import catalogue
from .catalogue import KINDS, ObjectKind, Param  # noqa: F401  (the public API)
from .mesh import (CHORD_M, Mesh, bounds, check_closed, part_volume, rotation_xyz,  # noqa: F401
                   segments_for, signed_volume, surface_area, transform_points, triangle_count)

__all__ = ["KINDS", "Mesh", "ObjectKind", "Param", "generate", "sample_params", "sample_placement",
           "place", "placement", "check_closed", "signed_volume", "bounds", "triangle_count",
           "surface_area", "part_volume", "segments_for", "CHORD_M"]


def kind(name):
    """The ObjectKind called `name`; ValueError naming it when there is none."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown object kind {name!r} (known: {', '.join(KINDS)})") from None


def resolve_params(name, params):
    """The kind's defaults overridden by `params`, checked: ValueError naming the parameter."""
    k = kind(name)
    unknown = sorted(set(params) - set(k.params))
    if unknown:
        raise ValueError(f"{name}: unknown parameter {unknown[0]!r} (known: {', '.join(k.params)})")
    values = {p: spec.default for p, spec in k.params.items()}
    for p, value in params.items():
        values[p] = k.params[p].check(name, p, value)
    if k.validate:
        k.validate(values)
    return values


def generate(kind_name, seed=0, **params):
    """The Mesh of `kind_name` with `params` (the rest at their defaults); the same seed, the same mesh.

    Unknown kinds and parameters, values of the wrong type or out of range: ValueError naming them.
    """
    k = kind(kind_name)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValueError(f"{kind_name}: seed must be an integer, not {seed!r}")
    values = resolve_params(kind_name, params)
    mesh = k.build(values, seed)
    mesh.kind = kind_name
    mesh.params = dict(values, seed=seed)
    _to_object_frame(mesh)
    return mesh


def sample_params(kind_name, rng):
    """Parameters of `kind_name` drawn uniformly from its sampling ranges (choices: uniformly).

    rng: a random.Random, a numpy Generator, or an int seed. `segments` stays automatic.
    """
    k = kind(kind_name)
    rng = _rng(rng)
    for _ in range(1000):  # draws whose combination does not fit (a bore wider than the muzzle) are drawn again
        out = {p: spec.draw(rng) for p, spec in k.params.items() if spec.sample is not None}
        try:
            resolve_params(kind_name, out)
            return out
        except ValueError:
            continue
    raise ValueError(f"{kind_name}: the sampling ranges give no valid parameters")  # a catalogue error


def sample_placement(kind_name, rng):
    """burial, tilt and yaw drawn from the kind's ranges (yaw uniform over a turn)."""
    k = kind(kind_name)
    rng = _rng(rng)
    lo, hi = k.burial_range
    t = k.tilt_max
    return {"burial": rng.uniform(lo, hi), "tilt": (rng.uniform(-t, t), rng.uniform(-t, t)),
            "yaw": rng.uniform(-math.pi, math.pi)}


def placement(mesh, burial=0.0, tilt=(0.0, 0.0), yaw=0.0):
    """How to set the object on the seabed (z = 0): rotation, then the drop that rests and buries it.

    The object is turned about its base centre (the origin) by R = Rz(yaw) Ry(tilt[1]) Rx(tilt[0]) --
    Blender's XYZ Euler (tilt[0], tilt[1], yaw) -- then moved along z by offset_z = -zmin - burial * H,
    where zmin and H are the lowest point and the height of the turned mesh: the tilted object rests
    on the seabed, and a share `burial` of its height goes below it (the mesh is not cut: the seabed
    hides that part). Returns {"rotation_euler", "offset_z", "matrix" (4x4, row-major)}; Blender sets
    the object's rotation_euler and adds offset_z to its location's z.
    """
    burial = _check_float("burial", burial, 0.0, 1.0)
    try:
        rx, ry = (float(a) for a in tilt)
    except (TypeError, ValueError):
        raise ValueError(f"tilt must be two angles in radians (about x, about y), not {tilt!r}") from None
    for label, a in (("tilt", rx), ("tilt", ry), ("yaw", float(yaw))):
        if not math.isfinite(a):
            raise ValueError(f"{label} must be finite, not {a!r}")
    r = rotation_xyz(rx, ry, float(yaw))
    zs = [r[2][0] * x + r[2][1] * y + r[2][2] * z for x, y, z in _used_vertices(mesh)]
    zmin, zmax = min(zs), max(zs)
    dz = -zmin - burial * (zmax - zmin)
    matrix = [r[0] + [0.0], r[1] + [0.0], r[2] + [dz], [0.0, 0.0, 0.0, 1.0]]
    return {"rotation_euler": (rx, ry, float(yaw)), "offset_z": dz, "matrix": matrix}


def place(mesh, burial=0.0, tilt=(0.0, 0.0), yaw=0.0):
    """A copy of `mesh` with its vertices moved as placement() says (faces, kind, params shared)."""
    t = placement(mesh, burial, tilt, yaw)
    return Mesh(transform_points(mesh.vertices, t["matrix"]), list(mesh.faces), mesh.kind,
                dict(mesh.params, burial=burial, tilt=tuple(t["rotation_euler"][:2]), yaw=t["rotation_euler"][2]),
                list(mesh.parts))


def _used_vertices(mesh):
    used = sorted({i for f in mesh.faces for i in f})
    return [mesh.vertices[i] for i in used]


def _to_object_frame(mesh):
    (x0, y0, z0), (x1, y1, _) = bounds(mesh)
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    mesh.vertices = [(x - cx, y - cy, z - z0) for x, y, z in mesh.vertices]


def _check_float(name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a number, not {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} = {value} is out of range [{lo}, {hi}]")
    return float(value)


class _NumpyRng:
    def __init__(self, gen):
        self.gen = gen

    def uniform(self, a, b):
        return float(self.gen.uniform(a, b))

    def randint(self, a, b):
        return int(self.gen.integers(a, b + 1))

    def choice(self, seq):
        return seq[int(self.gen.integers(0, len(seq)))]


def _rng(rng):
    import random
    if isinstance(rng, int) and not isinstance(rng, bool):
        return random.Random(rng)
    if hasattr(rng, "integers"):
        return _NumpyRng(rng)
    if hasattr(rng, "randint"):
        return rng
    raise ValueError(f"rng must be a random.Random, a numpy Generator or an int seed, not {rng!r}")


catalogue.check_class_names()
