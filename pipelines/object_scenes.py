"""Seeded random object scenes: what each scene holds and where the sonar looks from (Blender-free), and,
inside Blender, building and exporting them (make_object_dataset.py runs it for you):

    blender -b --factory-startup --python-exit-code 1 --python pipelines/object_scenes.py -- \
        --plan OUT/plan.json [--scenes A:B] [--overwrite]

A scene (plan_scene): a square seabed at z = 0 of one of the six kinds (gaussian, perlin_low, perlin_high:
generated, with a random texture seed, mean and std and, for half of them, a relief; photo_mud, photo_gravel,
photo_rock: the shipped photographs), 1 to k library objects (blender_addon.core.objects) of random kinds,
each with parameters drawn from its kind's sampling ranges (sample_params: the class's sizes), a random
yaw, tilt and burial (sample_placement) and a reflectivity drawn around its kind's (x0.7-1.3), set apart on
a disc round the origin; and F sonar poses, each aimed at one of the objects (in turn) from a random
aspect (the compass direction it is seen from), a slant range within the sonar's range window and a
depression below the horizontal, with the object put off the fan's centre by a random share of the fan's
half apertures, and no other object between the sonar and the aim point. A pose aims at a point of the
object's surface, never at empty space (a wreck's or a pipe's bounding box centre is inside its hollow):
the first point of its mesh above the seabed that the line of sight through the centre of its bounding
box (the part above the seabed) meets, coming from the sonar's side (aim "hit"); when that line meets none of it (it passes over a tyre's near side, through
its hole, to the seabed; between a chain's links), the mesh's vertex above the seabed nearest the line
(aim "vertex"). Every object whose aim point (the pose's for the object aimed at; for the others their
surface point, the vertex above the seabed nearest their box centre) lies inside the fan (range window,
azimuth and elevation apertures) is listed for that frame: in_view. The same seed gives the same plan,
and scene i of a plan is the same whatever the number of scenes.
"""
import argparse
import hashlib
import json
import math
import pathlib
import random
import sys

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines.paper_datasets import SEABED_TEXTURES
from blender_addon.core import objects as library

PLAN_VERSION = 2  # 2: poses aim at a point of the object's surface ("aim"), objects carry "surface_offset"
GENERATED_SEABEDS = ("gaussian", "perlin_low", "perlin_high")
SEABED_SIZE_M = 20.0          # square; the sonar stays within 7.5 m of the origin, its fan within 5 m of it
CLUSTER_RADIUS_M = 2.5        # object centres within this disc round the origin
OBJECT_GAP_M = 0.3            # between two objects' footprint circles
SONAR_CLEARANCE_M = 0.3       # the sonar outside every object's footprint circle, or above its top, by this
RANGE_SHARE = (0.3, 0.85)     # the slant range to the aimed object, as shares of the range window
DEPRESSION_DEG = (8.0, 30.0)  # the line of sight to the aimed object below the horizontal
STEEP = ((0.5, 0.95), (30.0, 60.0))  # range shares and depressions for objects no pose of the above sees
OFF_CENTRE_SHARE = 0.6        # the aimed object within this share of the half apertures from the fan's centre
REFLECTIVITY_SCALE = (0.7, 1.3)
MIN_ALTITUDE_M = 0.2
NOISE_SEED_MAX = 2**31 - 1
PLACE_TRIES, POSE_TRIES = 200, 200


def derived_seed(*parts):
    """0 .. 2^31 - 1 from the SHA-256 of the parts joined by ':' (the same on every machine)."""
    digest = hashlib.sha256(":".join(str(p) for p in parts).encode("utf-8")).digest()
    return int.from_bytes(digest[:4], "big") & NOISE_SEED_MAX


def scene_name(index):
    return f"scene_{index:05d}"


def euler_matrix(rotation):
    """Blender's XYZ Euler (rx, ry, rz) as a 3x3 rotation: Rz Ry Rx (body -> world)."""
    return library.rotation_xyz(*rotation)


def boresight(depression, yaw):
    """The unit boresight (body x in the world) of Euler (0, depression, yaw): pitched down by depression."""
    return (math.cos(depression) * math.cos(yaw), math.cos(depression) * math.sin(yaw), -math.sin(depression))


def polar(sonar, location, rotation, point):
    """(range m, azimuth rad, elevation rad) of a world point seen from a sonar pose (body x forward, y port,
    z up): range |d|, azimuth atan2(d_y, d_x), elevation asin(d_z / |d|) of d = R^T (point - location)."""
    r = euler_matrix(rotation)
    v = [point[i] - location[i] for i in range(3)]
    d = [sum(r[j][i] * v[j] for j in range(3)) for i in range(3)]
    distance = math.sqrt(sum(c * c for c in d))
    elevation = math.asin(max(-1.0, min(1.0, d[2] / distance))) if distance > 0 else 0.0
    return distance, math.atan2(d[1], d[0]), elevation


def inside_fan(sonar, polar_coordinates):
    """Whether (range, azimuth, elevation) lies inside the sonar's range window and apertures."""
    rng, azimuth, elevation = polar_coordinates
    return (sonar["range_min_m"] <= rng <= sonar["range_max_m"]
            and abs(azimuth) <= math.radians(sonar["azimuth_aperture_deg"]) / 2
            and abs(elevation) <= math.radians(sonar["elevation_aperture_deg"]) / 2)


def available_kinds(kinds=None):
    """The library kinds asked for (default all) whose generators are written; ValueError for unknown ones."""
    kinds = list(library.KINDS) if kinds is None else list(kinds)
    for k in kinds:
        library.kind(k)
    usable = []
    for k in kinds:
        try:
            library.generate(k, 0)
        except NotImplementedError:
            continue
        usable.append(k)
    if not usable:
        raise ValueError(f"no object kind has its generator yet among {', '.join(kinds)}")
    return usable


def _object(rng, kind, index):
    """An object of `kind`: parameters, placement and reflectivity drawn, its mesh made to find its extent;
    returns (the plan's entry, (its triangles, T x 3 x 3, and vertices, V x 3, above the seabed, about its
    base centre))."""
    params = library.sample_params(kind, rng)
    seed = rng.randrange(NOISE_SEED_MAX + 1)
    placed = library.sample_placement(kind, rng)
    reflectivity = min(1.0, library.KINDS[kind].reflectivity * rng.uniform(*REFLECTIVITY_SCALE))
    mesh = library.place(library.generate(kind, seed, **params), placed["burial"], placed["tilt"], placed["yaw"])
    (x0, y0, z0), (x1, y1, z1) = library.bounds(mesh)
    triangles = _triangles_above_seabed(mesh)
    up = sorted({i for f in mesh.faces for i in f if mesh.vertices[i][2] >= 0.0})
    lo = [min(mesh.vertices[i][k] for i in up) for k in range(3)]
    hi = [max(mesh.vertices[i][k] for i in up) for k in range(3)]
    centre = [(lo[k] + hi[k]) / 2 for k in range(3)]
    surface = min(up, key=lambda i: (sum((mesh.vertices[i][k] - centre[k]) ** 2 for k in range(3)), i))
    return {"name": f"{kind}_{index + 1}", "kind": kind, "class": library.KINDS[kind].name, "seed": seed,
            "params": params, "burial": placed["burial"], "tilt": list(placed["tilt"]), "yaw": placed["yaw"],
            "reflectivity": reflectivity,
            # In the object's frame turned and set on the seabed (x, y about its base centre): its footprint
            # circle's radius, the centre of the bounding box of its part above the seabed (lines of sight
            # pass through it) and the vertex above the seabed nearest that centre (its surface point).
            "radius_m": math.hypot(max(-x0, x1), max(-y0, y1)),
            "centre_offset": centre, "surface_offset": list(mesh.vertices[surface]),
            "top_m": z1, "triangles": library.triangle_count(mesh)}, (triangles, np.array(
                [mesh.vertices[i] for i in up], dtype=float).reshape(-1, 3))


def _triangles_above_seabed(mesh):
    """The mesh's faces as triangles (fans of its quads), those with a corner at z >= 0: T x 3 x 3."""
    v = mesh.vertices
    tris = [(v[f[0]], v[f[j]], v[f[j + 1]]) for f in mesh.faces for j in range(1, len(f) - 1)]
    return np.array([t for t in tris if max(p[2] for p in t) >= 0.0], dtype=float).reshape(-1, 3, 3)


def first_hit(triangles, origin, direction):
    """The first point, from `origin` along `direction`, where the ray meets one of `triangles` (T x 3 x 3)
    at z >= 0, or None (Moller-Trumbore, written with elementwise products only: the same bits on every
    machine)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2 = b - a, c - a
    d = [float(x) for x in direction]

    def dot(u, w):
        return u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1] + u[:, 2] * w[:, 2]

    def cross(u, w):
        return np.stack([u[:, 1] * w[:, 2] - u[:, 2] * w[:, 1], u[:, 2] * w[:, 0] - u[:, 0] * w[:, 2],
                         u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]], axis=1)

    p = np.stack([d[1] * e2[:, 2] - d[2] * e2[:, 1], d[2] * e2[:, 0] - d[0] * e2[:, 2],
                  d[0] * e2[:, 1] - d[1] * e2[:, 0]], axis=1)
    det = dot(e1, p)
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = np.asarray(origin, dtype=float)[None, :] - a
    q = cross(s, e1)
    u = dot(s, p) * inv
    v = (d[0] * q[:, 0] + d[1] * q[:, 1] + d[2] * q[:, 2]) * inv
    t = dot(e2, q) * inv
    z = origin[2] + t * d[2]
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (z >= 0)
    if not hit.any():
        return None
    i = int(np.flatnonzero(hit)[np.argmin(t[hit])])
    return [float(origin[k] + t[i] * d[k]) for k in range(3)]


def _scatter(rng, objects):
    """Locations (x, y) on the cluster disc, footprints OBJECT_GAP_M apart; objects that find no room are
    dropped (the first always stays, at the origin if need be). objects: (entry, (triangles, vertices))
    pairs; returns the kept ones' entries and their triangles and vertices moved to their locations."""
    kept, meshes = [], []
    for obj, (triangles, vertices) in objects:
        for _ in range(PLACE_TRIES):
            a, d = rng.uniform(-math.pi, math.pi), CLUSTER_RADIUS_M * math.sqrt(rng.random())
            x, y = d * math.cos(a), d * math.sin(a)
            if all(math.hypot(x - o["location"][0], y - o["location"][1])
                   >= obj["radius_m"] + o["radius_m"] + OBJECT_GAP_M for o in kept):
                obj["location"] = [x, y, 0.0]
                break
        else:
            if kept:
                continue
            obj["location"] = [0.0, 0.0, 0.0]
        kept.append(obj)
        at = np.asarray(obj["location"], dtype=float)
        meshes.append((triangles + at, vertices + at))
    return kept, meshes


def surface_point(obj):
    """The object's vertex above the seabed nearest the centre of its bounding box, in the world."""
    return [obj["location"][i] + obj["surface_offset"][i] for i in range(3)]


def box_centre(obj):
    return [obj["location"][i] + obj["centre_offset"][i] for i in range(3)]


def aim_point(obj, mesh, direction):
    """(point, "hit"): where a line of sight along the unit `direction` through the object's box centre first
    meets its surface above the seabed, coming from far on the sonar's side; else (point, "vertex"): the
    object's vertex above the seabed nearest that line (the first in the mesh's order of the nearest)."""
    triangles, vertices = mesh
    centre = box_centre(obj)
    reach = 2.0 * (obj["radius_m"] + obj["top_m"]) + 1.0  # from outside the object
    hit = first_hit(triangles, [centre[k] - reach * direction[k] for k in range(3)], direction)
    if hit is not None:
        return hit, "hit"
    w = vertices - np.asarray(centre, dtype=float)
    along = w[:, 0] * direction[0] + w[:, 1] * direction[1] + w[:, 2] * direction[2]
    off = w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1] + w[:, 2] * w[:, 2] - along * along
    return [float(c) for c in vertices[int(np.argmin(off))]], "vertex"


def _blocks(triangles, origin, direction, distance):
    """Whether the ray from `origin` along `direction` meets `triangles` (above the seabed) within `distance`."""
    hit = first_hit(triangles, origin, direction)
    return hit is not None and sum((hit[k] - origin[k]) ** 2 for k in range(3)) < distance * distance


def _pose(rng, sonar, objects, meshes, target, range_share=RANGE_SHARE, depression_deg=DEPRESSION_DEG):
    """A sonar pose aimed at objects[target]: (location, rotation, aspect, range, depression, aim point, how it
    was found), or None."""
    lo, hi = sonar["range_min_m"], sonar["range_max_m"]
    half_az, half_el = (math.radians(sonar[k]) / 2 for k in ("azimuth_aperture_deg", "elevation_aperture_deg"))
    for _ in range(POSE_TRIES):
        aspect = rng.uniform(-math.pi, math.pi)      # compass direction from the object to the sonar
        slant = lo + (hi - lo) * rng.uniform(*range_share)
        depression = math.radians(rng.uniform(*depression_deg))
        look = aspect + math.pi
        d = boresight(depression, look)
        point, how = aim_point(objects[target], meshes[target], d)
        location = [point[i] - slant * d[i] for i in range(3)]
        if location[2] < MIN_ALTITUDE_M:
            continue
        if any(math.hypot(location[0] - o["location"][0], location[1] - o["location"][1])
               < o["radius_m"] + SONAR_CLEARANCE_M and location[2] < o["top_m"] + SONAR_CLEARANCE_M
               for o in objects):
            continue  # inside an object's footprint circle, below its top
        # Off the fan's centre: turn and tilt the sonar by a share of the half apertures.
        yaw = look + rng.uniform(-1, 1) * OFF_CENTRE_SHARE * half_az
        pitch = depression + rng.uniform(-1, 1) * OFF_CENTRE_SHARE * half_el
        rotation = [0.0, pitch, math.atan2(math.sin(yaw), math.cos(yaw))]
        if not inside_fan(sonar, polar(sonar, location, rotation, point)):
            continue
        if any(_blocks(meshes[i][0], location, d, slant) for i in range(len(objects)) if i != target):
            continue  # another object stands between the sonar and the aim point
        return location, rotation, aspect, slant, depression, point, how
    return None


def plan_scene(seed, index, sonar, max_objects, frames, seabeds=SEABED_TEXTURES, kinds=None):
    """Scene `index` of the dataset of `seed` (a dict, JSON-ready; see the module's docstring)."""
    rng = random.Random(derived_seed("objects", seed, index))
    kinds = list(library.KINDS) if kinds is None else list(kinds)
    texture = rng.choice(list(seabeds))
    seabed = {"texture": texture, "seed": rng.randrange(1, NOISE_SEED_MAX + 1)}
    if texture in GENERATED_SEABEDS:
        seabed.update(mean=rng.uniform(0.35, 0.6), std=rng.uniform(0.1, 0.25),
                      relief_m=rng.uniform(0.002, 0.01) if rng.random() < 0.5 else 0.0)
    count = rng.randint(1, max_objects)
    objects, meshes = _scatter(rng, [_object(rng, rng.choice(kinds), i) for i in range(count)])
    for i, obj in enumerate(objects):
        obj["name"] = f"{obj['kind']}_{i + 1}"
    order = list(range(len(objects)))
    rng.shuffle(order)
    poses = []
    for f in range(frames):
        # The objects in turn; one that no pose sees (a wreck larger than the range window, hemmed in by
        # others) is looked at from higher up and farther, else the next one is.
        for target in order[f % len(order):] + order[:f % len(order)]:
            found = (_pose(rng, sonar, objects, meshes, target)
                     or _pose(rng, sonar, objects, meshes, target, *STEEP))
            if found is not None:
                break
        else:
            raise ValueError(f"{scene_name(index)}: no pose sees any of its objects ({POSE_TRIES} tries each)")
        location, rotation, aspect, slant, depression, point, how = found
        in_view = [i for i, o in enumerate(objects)
                   if inside_fan(sonar, polar(sonar, location, rotation, point if i == target else surface_point(o)))]
        poses.append({"frame": f + 1, "location": location, "rotation": rotation, "target": target,
                      "aim": point, "aim_on": how, "aspect_deg": math.degrees(aspect), "range_m": slant,
                      "depression_deg": math.degrees(depression), "in_view": in_view})
    return {"name": scene_name(index), "index": index, "noise_seed": derived_seed("objects-noise", seed, index),
            "seabed": seabed, "objects": objects, "poses": poses}


def parse_scenes(text):
    """'A:B' -> (A, B), scenes A <= i < B."""
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected A:B (scene indices, half-open)") from None
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"{text!r}: needs 0 <= A < B")
    return a, b


# Inside Blender ---------------------------------------------------------------------------------------

def build_scene(context, api, plan, scene):
    """Builds one planned scene in the (empty) Blender scene; returns the sonar object."""
    collection = context.collection
    first = scene["poses"][0]
    sonar = api.add_sonar(collection, plan["sonar_preset"], location=first["location"], rotation=first["rotation"])
    sonar.sonar.seed = scene["noise_seed"]
    api.keyframe_waypoints(context, sonar, [api.trajectory.Waypoint(p["frame"], tuple(p["location"]),
                                                                    tuple(p["rotation"])) for p in scene["poses"]])
    context.scene.frame_set(context.scene.frame_start)  # the texture is scaled to the sonar at its first pose
    seabed = dict(scene["seabed"])
    api.add_seabed(collection, size=(SEABED_SIZE_M, SEABED_SIZE_M), texture=seabed.pop("texture"),
                   resolution=plan["texture_resolution"], sonar=sonar, **seabed)
    for obj in scene["objects"]:
        api.add_object(collection, obj["kind"], location=tuple(obj["location"]), rotation_z=obj["yaw"],
                       seed=obj["seed"], burial=obj["burial"], tilt=tuple(obj["tilt"]),
                       reflectivity=obj["reflectivity"], name=obj["name"], **obj["params"])
    return sonar


def main(argv):
    import bpy
    import blender_addon.api as api
    from pipelines.fig5 import empty_scene

    p = argparse.ArgumentParser(prog="object_scenes.py", description="Build and export planned object scenes")
    p.add_argument("--plan", required=True, help="plan.json written by make_object_dataset.py")
    p.add_argument("--scenes", type=parse_scenes, metavar="A:B", help="only scenes A <= i < B (default all)")
    p.add_argument("--overwrite", action="store_true")
    args = p.parse_args(argv)
    plan_path = pathlib.Path(args.plan).resolve()
    plan = json.loads(plan_path.read_text(encoding="utf-8"))
    scenes = plan["scenes"][slice(*args.scenes) if args.scenes else slice(None)]
    api.register()
    try:
        for scene in scenes:
            empty_scene(bpy)
            build_scene(bpy.context, api, plan, scene)
            folder = api.export_dataset(bpy.context, plan_path.parent / "scenes" / scene["name"] / "export",
                                        overwrite=args.overwrite)
            print(f"object_scenes: exported {folder}", flush=True)
    except (api.SonarError, ValueError) as error:
        print(f"object_scenes: {error}", file=sys.stderr)
        raise SystemExit(1)
    finally:
        api.unregister()


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
