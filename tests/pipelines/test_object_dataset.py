"""make_object_dataset.py's Blender-free parts: the plan (same seed, same scenes; every pose sees its object
inside the fan, from within the range window, aimed at a point of the object's surface that nothing (of it
or of the other objects) hides from the sonar; the sonar clear of the objects), the split by scene, and the card's counts and
the splits' COCO files on hand-made label files."""
import json
import math
import pathlib
import random
import sys
import tempfile
import unittest
from unittest import mock

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines import make_object_dataset as mod  # noqa: E402
from pipelines import object_scenes  # noqa: E402
from blender_addon.core import objects as library  # noqa: E402
import sonarsim  # noqa: E402

SONAR = sonarsim.presets.load_preset("didson300")


def euler_quaternion(rx, ry, rz):
    """Blender's XYZ Euler as the quaternion qz * qy * qx (w, x, y, z), written out independently."""
    cx, sx, cy, sy, cz, sz = (f(a / 2) for a in (rx, ry, rz) for f in (math.cos, math.sin))
    return (cz * cy * cx + sz * sy * sx, cz * cy * sx - sz * sy * cx, cz * sy * cx + sz * cy * sx,
            sz * cy * cx - cz * sy * sx)


def seen_from(pose, point):
    """(range, azimuth, elevation) of a world point from a planned pose, through sonarsim's quaternion."""
    r = sonarsim.quaternion_matrix(euler_quaternion(*pose["rotation"]))
    d = r.T @ (np.asarray(point) - np.asarray(pose["location"]))
    rng = float(np.linalg.norm(d))
    return rng, math.atan2(d[1], d[0]), math.asin(d[2] / rng)


def world_mesh(obj):
    """The object's mesh as Blender builds it from the plan (library.place, then its location): vertices V x 3,
    triangles T x 3 x 3 (its quads split in two)."""
    mesh = library.place(library.generate(obj["kind"], obj["seed"], **obj["params"]), obj["burial"],
                         tuple(obj["tilt"]), obj["yaw"])
    v = np.asarray(mesh.vertices) + np.asarray(obj["location"])
    tris = [(f[0], f[j], f[j + 1]) for f in mesh.faces for j in range(1, len(f) - 1)]
    return v, v[np.asarray(tris)]


def distance_to_mesh(point, triangles):
    """The distance from a point to the nearest triangle's plane, among the triangles whose projection of the
    point has barycentric coordinates >= -1e-9 (inf when there is none)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)
    keep = area2 > 1e-15
    a, b, c, n, area2 = a[keep], b[keep], c[keep], n[keep] / area2[keep, None], area2[keep]
    p = np.asarray(point, dtype=float)
    q = p - ((p - a) * n).sum(axis=1)[:, None] * n  # the projection on each plane
    bary = [(np.cross(y - q, z - q) * n).sum(axis=1) / area2 for y, z in ((b, c), (c, a), (a, b))]
    inside = (bary[0] >= -1e-9) & (bary[1] >= -1e-9) & (bary[2] >= -1e-9)
    return float(np.abs(((p - a) * n).sum(axis=1))[inside].min()) if inside.any() else math.inf


def crossings(p, q, triangles):
    """How many triangles the segment p-q passes through (the signs of four tetrahedra's volumes)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]

    def vol(w, x, y, z):
        return (np.cross(x - w, y - w) * (z - w)).sum(axis=-1)
    p, q = np.broadcast_to(p, a.shape), np.broadcast_to(q, a.shape)
    sides = np.sign(vol(a, b, c, p)) != np.sign(vol(a, b, c, q))
    s1, s2, s3 = np.sign(vol(p, q, a, b)), np.sign(vol(p, q, b, c)), np.sign(vol(p, q, c, a))
    return int((sides & (s1 == s2) & (s2 == s3) & (s1 != 0)).sum())


class PlanTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenes = [object_scenes.plan_scene(7, i, SONAR, 4, 6) for i in range(8)]

    def test_same_seed_same_scene_whatever_the_count(self):
        again = object_scenes.plan_scene(7, 5, SONAR, 4, 6)
        self.assertEqual(json.dumps(again), json.dumps(self.scenes[5]))
        self.assertNotEqual(json.dumps(object_scenes.plan_scene(8, 5, SONAR, 4, 6)), json.dumps(again))

    def test_every_pose_sees_its_object_inside_the_fan(self):
        half_az, half_el = math.radians(29.0) / 2, math.radians(14.0) / 2
        for scene in self.scenes:
            for pose in scene["poses"]:
                target = scene["objects"][pose["target"]]
                rng, az, el = seen_from(pose, pose["aim"])
                self.assertAlmostEqual(rng, pose["range_m"], places=9)
                self.assertLessEqual(rng, 5.0)
                self.assertGreaterEqual(rng, 0.0)
                self.assertLessEqual(abs(az), half_az)
                self.assertLessEqual(abs(el), half_el)
                # in_view: exactly the objects whose aim point (the others': their surface point) is in the fan
                inside = [i for i, o in enumerate(scene["objects"])
                          if (lambda p: 0 <= p[0] <= 5 and abs(p[1]) <= half_az and abs(p[2]) <= half_el)(
                              seen_from(pose, pose["aim"] if i == pose["target"] else object_scenes.surface_point(o)))]
                self.assertEqual(pose["in_view"], inside)

    def test_every_pose_aims_at_the_surface_of_its_object(self):
        hows = set()
        for scene in self.scenes:
            meshes = [world_mesh(o) for o in scene["objects"]]
            for o, (vertices, _) in zip(scene["objects"], meshes):  # the surface point is one of its vertices
                self.assertIn(tuple(object_scenes.surface_point(o)), {tuple(v) for v in vertices}, o["name"])
            for pose in scene["poses"]:
                vertices, triangles = meshes[pose["target"]]
                aim = np.asarray(pose["aim"])
                where = (scene["name"], pose["frame"], scene["objects"][pose["target"]]["kind"])
                self.assertGreaterEqual(aim[2], -1e-12, where)  # above the seabed
                self.assertLess(distance_to_mesh(aim, triangles), 1e-9, where)
                hows.add(pose["aim_on"])
                location = np.asarray(pose["location"])
                for i, (_, others) in enumerate(meshes):  # no other object between the sonar and the aim point
                    if i != pose["target"]:
                        self.assertEqual(crossings(location, aim, others), 0, (where, scene["objects"][i]["kind"]))
                if pose["aim_on"] == "hit":
                    # the first of the object's surface on the sonar's line of sight: nothing of it nearer
                    short = aim - (aim - location) / np.linalg.norm(aim - location) * 1e-6
                    self.assertEqual(crossings(location, short, triangles), 0, where)
                    # and on the line from the sonar through the centre of the object's box
                    centre = np.asarray(object_scenes.box_centre(scene["objects"][pose["target"]]))
                    u, w = aim - location, centre - location
                    self.assertLess(np.linalg.norm(np.cross(u, w)) / np.linalg.norm(u), 1e-9, where)
                else:
                    self.assertEqual(pose["aim_on"], "vertex")
                    self.assertIn(tuple(aim), {tuple(v) for v in vertices}, where)
        self.assertEqual(hows, {"hit", "vertex"})  # the scenes have both

    def test_range_depression_and_clearance(self):
        for scene in self.scenes:
            for pose in scene["poses"]:
                self.assertTrue(0.3 * 5 <= pose["range_m"] <= 0.95 * 5)
                self.assertTrue(8.0 <= pose["depression_deg"] <= 60.0)
                x, y, z = pose["location"]
                self.assertGreaterEqual(z, 0.2)
                for o in scene["objects"]:
                    d = math.hypot(x - o["location"][0], y - o["location"][1])
                    self.assertTrue(d >= o["radius_m"] + 0.3 or z >= o["top_m"] + 0.3, (scene["name"], o["name"]))

    def test_objects_apart_and_from_the_catalogue(self):
        classes = json.loads((REPO / "renderer" / "classes" / "sonar_classes.json").read_text())["classes"]
        names = {c["name"] for c in classes}
        for scene in self.scenes:
            self.assertTrue(1 <= len(scene["objects"]) <= 4)
            for i, a in enumerate(scene["objects"]):
                self.assertIn(a["class"], names)
                self.assertTrue(0 < a["reflectivity"] <= 1)
                for b in scene["objects"][i + 1:]:
                    gap = math.dist(a["location"][:2], b["location"][:2]) - a["radius_m"] - b["radius_m"]
                    self.assertGreaterEqual(gap, 0.3 - 1e-9)


class OcclusionTest(unittest.TestCase):
    def test_no_pose_looks_through_another_object(self):
        # A bottle beside a concrete block, 0.3 m between their footprints as scenes have them: the lines of
        # sight to the bottle from behind the block pass through it.
        rng = random.Random(2)
        bottle, block = object_scenes._object(rng, "bottle", 0), object_scenes._object(rng, "concrete_block", 1)
        gap = bottle[0]["radius_m"] + block[0]["radius_m"] + 0.3
        objects, meshes = [], []
        for (entry, (triangles, vertices)), xy in ((bottle, (0.0, 0.0)), (block, (gap, 0.0))):
            entry["location"] = [xy[0], xy[1], 0.0]
            objects.append(entry)
            meshes.append((triangles + np.asarray(entry["location"]), vertices + np.asarray(entry["location"])))
        _, block_triangles = world_mesh(objects[1])

        def blocked(poses):
            return sum(crossings(np.asarray(p[0]), np.asarray(p[5]), block_triangles) > 0 for p in poses)
        poses = [object_scenes._pose(rng, SONAR, objects, meshes, 0) for _ in range(40)]
        self.assertNotIn(None, poses)
        self.assertEqual(blocked(poses), 0)
        with mock.patch.object(object_scenes, "_blocks", lambda *a: False):  # the check has something to do
            unchecked = [object_scenes._pose(rng, SONAR, objects, meshes, 0) for _ in range(40)]
        self.assertGreater(blocked(unchecked), 0)


class SplitTest(unittest.TestCase):
    def test_whole_scenes_in_shares(self):
        splits = mod.assign_splits(10, (0.7, 0.15, 0.15), 3)
        self.assertEqual(sorted(splits), list(range(10)))  # each scene in exactly one split
        counts = {s: sum(v == s for v in splits.values()) for s in mod.SPLITS}
        self.assertEqual(counts, {"train": 6, "val": 2, "test": 2})  # 1.5 rounds half up
        self.assertEqual(mod.assign_splits(10, (0.7, 0.15, 0.15), 3), splits)
        self.assertEqual(set(mod.assign_splits(3, (0.8, 0.1, 0.1), 1).values()), {"train", "val", "test"})
        self.assertEqual(set(mod.assign_splits(4, (1.0, 0.0, 0.0), 1).values()), {"train"})


def fake_dataset(out):
    """Two scenes (train, test) with hand-made labels and per-scene COCO files, and what they count to."""
    plan = {"seed": 1, "render": {"fan": False}, "scenes": []}
    frames = {"scene_00000": [["barrel", "tyre"], [], ["barrel"]], "scene_00001": [["tyre", "tyre"], ["rock"]]}
    for index, (name, per_frame) in enumerate(frames.items()):
        images = pathlib.Path(out) / "scenes" / name / "images"
        images.mkdir(parents=True)
        coco = {"images": [], "annotations": [], "categories": [{"id": 1, "name": "barrel", "supercategory": "object"}]}
        for f, classes in enumerate(per_frame, 1):
            instances = [{"id": k + 1, "class": c} for k, c in enumerate(classes)]
            (images / f"labels_{f:06d}.json").write_text(json.dumps({"frame": f, "instances": instances}))
            coco["images"].append({"id": f, "file_name": f"frame_{f:06d}.png", "width": 96, "height": 512})
            coco["annotations"] += [{"id": f * 65536 + k + 1, "image_id": f, "category_id": 1} for k in range(len(classes))]
        (images / "coco_polar.json").write_text(json.dumps(coco))
        plan["scenes"].append({"name": name, "index": index, "split": ("train", "test")[index],
                               "objects": [{"class": "barrel"}, {"class": "tyre"}][:2 - index],
                               "poses": [{"frame": f} for f in range(1, len(per_frame) + 1)]})
    return plan


class CountsTest(unittest.TestCase):
    def test_counts_and_split_coco(self):
        with tempfile.TemporaryDirectory() as tmp:
            plan = fake_dataset(tmp)
            counts = mod.count_labels(tmp, plan)
            self.assertEqual({k: v for k, v in counts["train"].items() if k != "classes"},
                             {"scenes": 1, "frames": 3, "objects": 2, "annotations": 3, "annotated_frames": 2})
            self.assertEqual(counts["train"]["classes"], {
                "barrel": {"objects": 1, "annotations": 2, "annotated_frames": 2},
                "tyre": {"objects": 1, "annotations": 1, "annotated_frames": 1}})
            self.assertEqual(counts["test"]["classes"], {
                "barrel": {"objects": 1, "annotations": 0, "annotated_frames": 0},
                "rock": {"objects": 0, "annotations": 1, "annotated_frames": 1},
                "tyre": {"objects": 0, "annotations": 2, "annotated_frames": 1}})
            self.assertEqual(counts["val"]["frames"], 0)
            train = json.loads(mod.write_split_coco(tmp, plan, "train", "polar").read_text())
            self.assertEqual([i["id"] for i in train["images"]], [1, 2, 3])
            self.assertEqual(train["images"][2]["file_name"], "scenes/scene_00000/images/frame_000003.png")
            self.assertEqual([(a["id"], a["image_id"]) for a in train["annotations"]], [(1, 1), (2, 1), (3, 3)])
            test = json.loads(mod.write_split_coco(tmp, plan, "test", "polar").read_text())
            self.assertEqual({i["scene"] for i in test["images"]}, {"scene_00001"})  # no scene in two splits


if __name__ == "__main__":
    unittest.main()
