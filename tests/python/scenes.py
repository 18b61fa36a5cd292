"""Tiny known scenes for the sonarsim tests: a flat seabed and a box, written as glTF by hand."""
import base64
import json
import math
import struct

SEABED_Z = 0.0
BOX_LO, BOX_HI = (2.3, 0.1, 0.0), (2.7, 0.5, 0.4)   # world, metres
SEABED_REFLECTIVITY, BOX_REFLECTIVITY = 0.5, 0.9


def _to_gltf(p):
    """World (Z up) -> glTF (Y up)."""
    return (p[0], p[2], -p[1])


def _box_triangles(lo, hi):
    corners = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return corners, [i for a, b, c, d in faces for i in (a, b, c, a, c, d)]


def write_scene(folder, box_class=None):
    """scene.gltf in `folder`: node 0 an empty root, node 1 the seabed (20 m square at z = 0), node 2 the box,
    of class `box_class` if given (its node's extras.sonar_class, as the add-on exports it)."""
    blob = bytearray()
    accessors, views, meshes = [], [], []

    def add(values, fmt, component, kind, count, minmax=None):
        while len(blob) % 4:
            blob.append(0)
        start = len(blob)
        blob.extend(struct.pack("<" + fmt * len(values), *values))
        views.append({"buffer": 0, "byteOffset": start, "byteLength": len(blob) - start})
        accessor = {"bufferView": len(views) - 1, "componentType": component, "count": count, "type": kind}
        if minmax:
            accessor["min"], accessor["max"] = minmax
        accessors.append(accessor)
        return len(accessors) - 1

    def mesh(name, points, indices, material):
        g = [_to_gltf(p) for p in points]
        flat = [c for p in g for c in p]
        bounds = ([min(p[k] for p in g) for k in range(3)], [max(p[k] for p in g) for k in range(3)])
        position = add(flat, "f", 5126, "VEC3", len(g), bounds)
        index = add(indices, "I", 5125, "SCALAR", len(indices))
        meshes.append({"name": name, "primitives": [{"attributes": {"POSITION": position}, "indices": index,
                                                     "material": material}]})

    h = 10.0
    mesh("seabed", [(3 - h, -h, SEABED_Z), (3 + h, -h, SEABED_Z), (3 + h, h, SEABED_Z), (3 - h, h, SEABED_Z)],
         [0, 1, 2, 0, 2, 3], 0)
    mesh("box", *_box_triangles(BOX_LO, BOX_HI), 1)
    box = {"name": "box", "mesh": 1, **({"extras": {"sonar_class": box_class}} if box_class else {})}
    gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"name": "root", "children": [1, 2]}, {"name": "seabed", "mesh": 0}, box],
            "meshes": meshes, "accessors": accessors, "bufferViews": views,
            "materials": [{"name": "sand", "pbrMetallicRoughness": {"baseColorFactor": [SEABED_REFLECTIVITY, 1, 1, 1]}},
                          {"name": "steel", "pbrMetallicRoughness": {"baseColorFactor": [BOX_REFLECTIVITY, 1, 1, 1]}}],
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}]}
    path = folder / "scene.gltf"
    path.write_text(json.dumps(gltf))
    return path


def quaternion(axis, angle):
    s = math.sin(angle / 2)
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def multiply(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def poses():
    """(frame, time, position, quaternion) of three frames: 1.2 m up, pitched 25-30 deg down, a turn and a roll."""
    out = []
    for f in range(3):
        yaw, pitch, roll = math.radians(8 * f - 5), math.radians(25 + 2.5 * f), math.radians(3 - 2 * f)
        q = multiply(quaternion((0, 0, 1), yaw), multiply(quaternion((0, 1, 0), pitch), quaternion((1, 0, 0), roll)))
        out.append((f + 10, f * 0.1, (0.05 * f, -0.03 * f, 1.2), q))
    return out


def write_poses(folder):
    path = folder / "poses.csv"
    rows = ["frame,time_s,x,y,z,qw,qx,qy,qz"]
    rows += [",".join(repr(v) for v in (f, t, *p, *q)) for f, t, p, q in poses()]
    path.write_text("\n".join(rows) + "\n")
    return path


def write_sonar(folder, scheme):
    description = {"name": "tiny", "azimuth_aperture_deg": 30, "elevation_aperture_deg": 20, "beams": 32,
                   "rays_per_beam": 48, "azimuth_samples": 2, "range_bins": 120, "range_min_m": 0.5,
                   "range_max_m": 5.0, "elevation_scheme": scheme, "edge_subdivisions": 1,
                   "intensity": {"mode": "paper", "gain": 1.0, "max": 255}, "seed": 7}
    path = folder / f"sonar_{scheme}.json"
    path.write_text(json.dumps(description))
    return path


def on_seabed(points, tolerance):
    """Whether each (..., 3) world point lies on the seabed plane."""
    import numpy as np

    return np.abs(np.asarray(points)[..., 2] - SEABED_Z) < tolerance


def on_box(points, tolerance):
    """Whether each (..., 3) world point lies on the box's surface (a negative tolerance: well inside a face)."""
    import numpy as np

    p = np.asarray(points)
    lo, hi = np.array(BOX_LO), np.array(BOX_HI)
    within = np.all((p > lo - tolerance) & (p < hi + tolerance), axis=-1)
    on_face = np.any((np.abs(p - lo) < abs(tolerance)) | (np.abs(p - hi) < abs(tolerance)), axis=-1)
    return within & on_face
