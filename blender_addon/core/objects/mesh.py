"""Meshes as plain lists, the builders the generators share, and the checks the tests use.

A Mesh is vertices (x, y, z) in metres and faces (index tuples, triangles or quads, counter-clockwise
seen from outside, so the right-hand normal points out). An object may be several closed shells (a
cannon and its trunnions, a chain's links): closed means every edge of a shell is in exactly two faces,
once in each direction, which a whole mesh of closed shells is too.
"""
import math
from dataclasses import dataclass, field

# The largest chord error (sagitta) a curved surface may have at an object's default size: a quarter of
# the DIDSON 300's range bin (5 m / 512 bins = 9.8 mm), so facets stay below what one bin resolves.
CHORD_M = 0.0025
MIN_SEGMENTS, MAX_SEGMENTS = 8, 128


@dataclass
class Mesh:
    vertices: list
    faces: list
    kind: str = ""
    params: dict = field(default_factory=dict)
    parts: list = field(default_factory=list)  # (name, first face, face count), in face order

    @property
    def triangle_count(self):
        return triangle_count(self)


def segments_for(radius, chord=CHORD_M, minimum=MIN_SEGMENTS, maximum=MAX_SEGMENTS):
    """Segments around a circle of `radius` whose chord error r(1 - cos(pi/n)) stays below `chord`.

    A multiple of 4, so that the polygon reaches the circle's radius on both axes (exact bounding boxes).
    """
    if radius <= chord:
        n = minimum
    else:
        n = math.ceil(math.pi / math.acos(1.0 - chord / radius))
    n = max(minimum, min(maximum, n))
    return n + (-n) % 4


def arc_steps(radius, angle, chord=CHORD_M, minimum=1):
    """Steps along an arc of `radius` and `angle` (radians) with chord error below `chord`."""
    if radius <= chord:
        return minimum
    step = 2.0 * math.acos(1.0 - chord / radius)
    return max(minimum, math.ceil(abs(angle) / step))


class Builder:
    """Collects the vertices and faces of one or more shells, each named as a part."""

    def __init__(self):
        self.vertices = []
        self.faces = []
        self.parts = []

    def vertex(self, p):
        self.vertices.append((float(p[0]), float(p[1]), float(p[2])))
        return len(self.vertices) - 1

    def begin(self, name):
        self._part = (name, len(self.faces))

    def end(self):
        name, first = self._part
        self.parts.append((name, first, len(self.faces) - first))

    def face(self, indices):
        out = []
        for i in indices:  # a quad with a collapsed edge (at a pole) is a triangle
            if not out or out[-1] != i:
                out.append(i)
        if len(out) > 1 and out[0] == out[-1]:
            out.pop()
        if len(out) >= 3:
            self.faces.append(tuple(out))

    def grid(self, rows, wrap_rows=False, wrap_cols=True):
        """Quads between consecutive rows of vertex indices (a row may be one index repeated: a pole).

        Orientation: with rows advancing along t and columns along s, the normal is s x t.
        """
        n_rows = len(rows)
        for i in range(n_rows if wrap_rows else n_rows - 1):
            a, b = rows[i], rows[(i + 1) % n_rows]
            cols = len(a)
            for j in range(cols if wrap_cols else cols - 1):
                k = (j + 1) % cols
                self.face((a[j], a[k], b[k], b[j]))

    def lathe(self, profile, segments, axis=None, closed=False, name="lathe"):
        """A solid of revolution about z (then mapped by `axis`, a function of a point).

        profile: (r, z) points, counter-clockwise in the (r, z) half-plane around the material: for a
        solid, from the bottom of the axis (r = 0) out, up the outside and back to the axis. closed: the
        profile is a loop (a torus, a tube's wall) that never reaches the axis.
        """
        self.begin(name)
        rows = []
        for r, z in profile:
            if r == 0.0 and not closed:
                i = self.vertex(axis((0.0, 0.0, z)) if axis else (0.0, 0.0, z))
                rows.append([i] * segments)
                continue
            row = []
            for j in range(segments):
                t = 2.0 * math.pi * j / segments
                p = (r * math.cos(t), r * math.sin(t), z)
                row.append(self.vertex(axis(p) if axis else p))
            rows.append(row)
        self.grid(rows, wrap_rows=closed)
        self.end()

    def sweep(self, frames, section, closed=False, name="sweep"):
        """A section polygon carried along frames (origin, u, v): ring k is origin + a u + b v.

        section: (a, b) counter-clockwise in (u, v); with u x v along the path's direction the surface
        faces out. An open path gets flat caps (fans from the section's centroid: a convex section).
        """
        self.begin(name)
        rows = []
        for o, u, v in frames:
            rows.append([self.vertex(_add(o, _add(_scale(u, a), _scale(v, b)))) for a, b in section])
        self.grid(rows, wrap_rows=closed)
        if not closed:
            ca = sum(a for a, _ in section) / len(section)
            cb = sum(b for _, b in section) / len(section)
            for (o, u, v), row, sign in ((frames[0], rows[0], -1), (frames[-1], rows[-1], 1)):
                c = self.vertex(_add(o, _add(_scale(u, ca), _scale(v, cb))))
                n = len(row)
                for j in range(n):
                    k = (j + 1) % n
                    self.face((c, row[j], row[k]) if sign > 0 else (c, row[k], row[j]))
        self.end()

    def loft(self, rows, name="loft"):
        """A closed band section carried through rows of 3-D points, with flat strip caps at both ends.

        Each row is a closed loop of 2 (m + 1) points: an outer curve of m + 1 points, then the inner one
        back (point j pairs with point 2m + 1 - j); the loop turns counter-clockwise seen from behind
        the first row (looking along the rows' advance), so the shell's faces point out.
        """
        self.begin(name)
        idx = [[self.vertex(p) for p in row] for row in rows]
        self.grid(idx)
        n = len(idx[0])
        m = n // 2 - 1
        for row, sign in ((idx[0], -1), (idx[-1], 1)):
            for j in range(m):
                quad = (row[j], row[j + 1], row[n - 2 - j], row[n - 1 - j])
                self.face(quad if sign > 0 else tuple(reversed(quad)))
        self.end()

    def convex(self, points, faces, name):
        """A convex shell from its points and planar convex faces (any winding): each turned away from the centroid."""
        self.begin(name)
        base = len(self.vertices)
        for p in points:
            self.vertex(p)
        c = [sum(p[i] for p in points) / len(points) for i in range(3)]
        for f in faces:
            pts = [points[i] for i in f]
            n = _newell(pts)
            m = [sum(p[i] for p in pts) / len(pts) for i in range(3)]
            if sum(n[i] * (m[i] - c[i]) for i in range(3)) < 0:
                f = tuple(reversed(f))
            for i in range(1, len(f) - 1, 2):  # a polygon of 5+ sides as a fan of quads (and a triangle)
                self.face(tuple(base + j for j in (f[0],) + tuple(f[i:i + 3])))
        self.end()

    def box(self, center, size, name="box", transform=None):
        """A box of size (w, d, h) centred on `center`, optionally mapped by `transform` (a function of a point)."""
        hw, hd, hh = (s / 2.0 for s in size)
        pts = [(center[0] + sx * hw, center[1] + sy * hd, center[2] + sz * hh)
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        if transform:
            pts = [transform(p) for p in pts]
        faces = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
        self.convex(pts, faces, name)

    def mesh(self, kind, params):
        return Mesh(self.vertices, self.faces, kind, params, self.parts)


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _newell(pts):
    n = [0.0, 0.0, 0.0]
    for i, p in enumerate(pts):
        q = pts[(i + 1) % len(pts)]
        n[0] += (p[1] - q[1]) * (p[2] + q[2])
        n[1] += (p[2] - q[2]) * (p[0] + q[0])
        n[2] += (p[0] - q[0]) * (p[1] + q[1])
    return n


def triangles(mesh):
    """The faces as triangles (quads split along their first diagonal, as a fan)."""
    for f in mesh.faces:
        for i in range(1, len(f) - 1):
            yield f[0], f[i], f[i + 1]


def triangle_count(mesh):
    return sum(len(f) - 2 for f in mesh.faces)


def signed_volume(mesh, faces=None):
    """Volume enclosed (divergence theorem over the triangles): positive when the faces point out."""
    v = mesh.vertices
    total = 0.0
    for f in (faces if faces is not None else mesh.faces):
        a = v[f[0]]
        for i in range(1, len(f) - 1):
            b, c = v[f[i]], v[f[i + 1]]
            total += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                      + a[2] * (b[0] * c[1] - b[1] * c[0]))
    return total / 6.0


def part_volume(mesh, name):
    """Signed volume of the faces of the parts called `name` (each a closed shell)."""
    faces = [f for part, first, count in mesh.parts if part == name for f in mesh.faces[first:first + count]]
    if not faces:
        raise ValueError(f"{mesh.kind}: no part '{name}'")
    return signed_volume(mesh, faces)


def surface_area(mesh):
    v = mesh.vertices
    total = 0.0
    for a, b, c in triangles(mesh):
        n = _cross(_sub(v[b], v[a]), _sub(v[c], v[a]))
        total += math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2) / 2.0
    return total


def bounds(mesh):
    """((xmin, ymin, zmin), (xmax, ymax, zmax)) of the vertices that faces use."""
    used = {i for f in mesh.faces for i in f}
    pts = [mesh.vertices[i] for i in used]
    return (tuple(min(p[k] for p in pts) for k in range(3)), tuple(max(p[k] for p in pts) for k in range(3)))


def check_closed(mesh):
    """Problems that keep the mesh from being closed and consistently oriented; [] when it is.

    Every directed edge must occur exactly once and its reverse exactly once (each edge in exactly two
    faces, which run along it in opposite directions); faces need 3+ distinct, existing vertices.
    """
    problems = []
    n = len(mesh.vertices)
    directed = {}
    for fi, f in enumerate(mesh.faces):
        if len(f) < 3 or len(set(f)) != len(f) or any(not 0 <= i < n for i in f):
            problems.append(f"face {fi} {tuple(f)}: needs 3 or more distinct existing vertices")
            continue
        for i in range(len(f)):
            e = (f[i], f[(i + 1) % len(f)])
            directed[e] = directed.get(e, 0) + 1
    for (a, b), count in directed.items():
        if count > 1:
            problems.append(f"edge {a}-{b}: in {count} faces in the same direction (orientation flipped)")
        elif (b, a) not in directed:
            problems.append(f"edge {a}-{b}: in one face only (a hole)")
        if len(problems) >= 20:
            problems.append("...")
            break
    return problems


def transform_points(points, matrix):
    """Points mapped by a 4x4 (row-major, column vectors) affine matrix."""
    m = matrix
    return [(m[0][0] * x + m[0][1] * y + m[0][2] * z + m[0][3],
             m[1][0] * x + m[1][1] * y + m[1][2] * z + m[1][3],
             m[2][0] * x + m[2][1] * y + m[2][2] * z + m[2][3]) for x, y, z in points]


def rotation_xyz(rx, ry, rz):
    """R = Rz(rz) Ry(ry) Rx(rx): Blender's XYZ Euler rotation, as a 3x3 row-major matrix."""
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    return [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx]]
