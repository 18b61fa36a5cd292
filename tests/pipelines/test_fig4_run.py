"""The paper's Fig. 4 end to end (needs Blender and $SONAR_RENDER): pipelines/fig4.py in its reduced mode
(--quick: a small overview; the sonar images are the real ones), then checks from the scene's geometry that
each of A, B and C sees its object where it stands, with its acoustic shadow behind it.

Expected values come from the exported glTF (each object's mesh bounds placed by its node) and the poses
of fig4.py's scene (altitude, pitch, standoff), not from the renderer: an object's echo must lie within
the ranges and bearings of its bounding box seen from the pose, and cover most of its bearings; its shadow
must lie in the same bearings, farther than the object's first echo in each beam, no farther than where the
rays over the box's top corners meet the seabed, and at least as far as the ray over the object's highest
point would meet it from the nearest point of the box's footprint.
"""
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines import fig4  # noqa: E402  (Blender-free at import: the scene's constants)
import sonarsim  # noqa: E402  (the checkout's, put first on the path by the pipelines package)

BLENDER = shutil.which(os.environ.get("SONAR_BLENDER", "blender"))


# --- the scene's geometry, from the glTF the add-on exported ----------------------------------------------
def _node_matrix(node):
    if "matrix" in node:
        return np.array(node["matrix"], np.float64).reshape(4, 4).T  # glTF matrices are column-major
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = rotation * np.array(node.get("scale", (1.0, 1.0, 1.0)))[None, :]
    m[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return m


Y_UP_TO_Z_UP = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], np.float64)  # (x, -z, y)


def scene_boxes(gltf_path):
    """{node name: (node indices of it and its descendants, [(4x4 world matrix, (min, max) local bounds)])}
    for every named node with a mesh in its subtree; the world frame is Z-up."""
    gltf = json.loads(pathlib.Path(gltf_path).read_text())
    nodes = gltf["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", ())}

    def world(i):
        m = _node_matrix(nodes[i])
        while i in parent:
            i = parent[i]
            m = _node_matrix(nodes[i]) @ m
        return Y_UP_TO_Z_UP @ m

    def subtree(i):
        out = [i]
        for c in nodes[i].get("children", ()):
            out += subtree(c)
        return out

    boxes = {}
    for i, node in enumerate(nodes):
        parts = []
        for j in subtree(i):
            if "mesh" in nodes[j]:
                for primitive in gltf["meshes"][nodes[j]["mesh"]]["primitives"]:
                    accessor = gltf["accessors"][primitive["attributes"]["POSITION"]]
                    parts.append((world(j), (np.array(accessor["min"]), np.array(accessor["max"]))))
        if parts and "name" in node:
            boxes[node["name"]] = (subtree(i), parts)
    return boxes


def corners(parts):
    """(8 k, 3) world corners of the parts' local bounding boxes."""
    out = []
    for m, (lo, hi) in parts:
        for c in np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T:
            out.append((m @ np.append(c, 1.0))[:3])
    return np.array(out)


def nearest_distance(parts, point):
    """Distance from a point to the nearest of the parts' (oriented) bounding boxes."""
    best = math.inf
    for m, (lo, hi) in parts:
        local = np.linalg.solve(m, np.append(point, 1.0))[:3]
        nearest = (m @ np.append(np.clip(local, lo, hi), 1.0))[:3]
        best = min(best, float(np.linalg.norm(nearest - point)))
    return best


def pose_rotation():
    """Body to world of fig4's sonar: XYZ Euler (0, pitch, 0), a turn about +y (pitched down)."""
    p = math.radians(fig4.SONAR_PITCH_DEG)
    return np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])


def to_body(points, target):
    location, _rotation = fig4.sonar_pose(target)
    return (np.asarray(points) - np.array(location)) @ pose_rotation()  # R^T (p - o), row vectors


class PolarGrid:
    """Range and bearing of the polar image's pixels (README, Conventions: row 0 the farthest bin, column 0
    the port-most beam), from sonar.json's fields."""

    def __init__(self, sonar):
        self.rows, self.cols = sonar["range_bins"], sonar["beams"]
        self.r0, self.r1 = sonar["range_min_m"], sonar["range_max_m"]
        self.bin = (self.r1 - self.r0) / self.rows
        self.aperture = math.radians(sonar["azimuth_aperture_deg"])
        self.beam = self.aperture / self.cols

    def ranges(self, rows):
        return self.r0 + (self.rows - np.asarray(rows) - 0.5) * self.bin

    def bearings(self, cols):
        return self.aperture / 2 - (np.asarray(cols) + 0.5) * self.beam


@unittest.skipUnless(BLENDER and os.access(os.environ.get("SONAR_RENDER", ""), os.X_OK),
                     "needs Blender and $SONAR_RENDER")
class Fig4Run(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = pathlib.Path(tempfile.mkdtemp(prefix="fig4_test_"))
        cls.out, cls.work = cls.tmp / "docs", cls.tmp / "work"
        cls.stdout = fig4.run_in_blender(cls.out, cls.work, BLENDER, renderer=os.environ["SONAR_RENDER"], quick=True)
        cls.images = cls.work / "images"
        cls.dataset = sonarsim.Dataset(cls.images, ground_truth=True)
        cls.grid = PolarGrid(json.loads((cls.images / "sonar.json").read_text()))
        cls.boxes = scene_boxes(cls.work / "export" / "scene.gltf")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def frame(self, target):
        return self.dataset[[s.frame for s in self.dataset].index(fig4.FRAME_OF[target.letter])]

    def object_ids(self, name):
        nodes, _parts = self.boxes[name]
        ids = [n + 1 for n in nodes]  # object_id = 1 + the glTF node index (README, What a run writes)
        self.assertEqual(self.dataset.surface_ids()[ids[0]], name)
        return ids

    def expected(self, target):
        """The object's bounding box seen from the pose: range interval, bearing interval, and the shadow's
        far end between its two bounds (m)."""
        _nodes, parts = self.boxes[target.name]
        location, _ = fig4.sonar_pose(target)
        box = corners(parts)
        body = to_body(box, target)
        bearings = np.arctan2(body[:, 1], body[:, 0])
        r_near = nearest_distance(parts, np.array(location))
        r_far = float(np.linalg.norm(box - np.array(location), axis=1).max())
        h, top = location[2], float(box[:, 2].max())
        self.assertLess(top, h, f"{target.name}: the sonar flies above it")
        # Where the rays over the box's corners meet the seabed z = 0: no shadow beyond the farthest.
        ground = np.array(location) + (box - np.array(location)) * (h / (h - box[:, 2]))[:, None]
        shadow_max = min(float(np.linalg.norm(ground - np.array(location), axis=1).max()), self.grid.r1)
        # The ray over the highest point, from the box footprint's nearest horizontal distance d: it meets
        # the seabed at d h / (h - top) ahead, or later.
        d = float(np.hypot(*(box[:, :2] - np.array(location[:2])).T).min())
        shadow_min = min(math.hypot(d * h / (h - top), h), self.grid.r1)
        return (r_near, r_far), (float(bearings.min()), float(bearings.max())), (shadow_min, shadow_max)

    def check_echo_and_shadow(self, target, echo, shadow, what, stray=0.0):
        g = self.grid
        (r_near, r_far), (b_lo, b_hi), (shadow_min, shadow_max) = self.expected(target)
        rows, cols = np.nonzero(echo)
        self.assertGreater(rows.size, 30, f"{what}: {target.name} seen from {target.letter}")
        ranges, bearings = g.ranges(rows), g.bearings(cols)
        # The echo within the box's ranges and bearings (a bin and a beam of quantisation) ...
        self.assertGreaterEqual(ranges.min(), r_near - g.bin, what)
        self.assertLessEqual(ranges.max(), r_far + g.bin, what)
        self.assertGreaterEqual(bearings.min(), b_lo - g.beam, what)
        self.assertLessEqual(bearings.max(), b_hi + g.beam, what)
        # ... and covering most of its bearings (inside the aperture) and a good part of its ranges.
        seen = min(b_hi, g.aperture / 2) - max(b_lo, -g.aperture / 2)
        self.assertGreater(bearings.max() - bearings.min() + g.beam, 0.6 * seen, what)
        self.assertGreater(ranges.max() - ranges.min() + g.bin, 0.3 * (min(r_far, g.r1) - r_near), what)
        # The shadow: in the object's bearings, behind its first echo in each beam, as far as the geometry says.
        srows, scols = np.nonzero(shadow)
        self.assertGreater(srows.size, 100, f"{what}: the shadow of {target.name}")
        sranges, sbearings = g.ranges(srows), g.bearings(scols)
        first_echo = np.full(g.cols, np.inf)
        np.minimum.at(first_echo, cols, ranges)
        behind = ((sbearings >= b_lo - g.beam) & (sbearings <= b_hi + g.beam) & (sranges > first_echo[scols])
                  & (sranges <= shadow_max + g.bin))
        # The ground truth's shadow is every pixel without echo behind a hit: a seabed bin whose texels are all
        # of reflectivity 0 (the Perlin texture's darkest blots) counts too, wherever it lies; a few of those.
        self.assertGreaterEqual(behind.mean(), 1.0 - stray, f"{what}: {np.count_nonzero(~behind)} shadow pixels "
                                f"of {srows.size} outside {target.name}'s shadow")
        self.assertGreaterEqual(sranges[behind].max(), shadow_min - g.bin, what)

    def test_each_position_sees_its_object_with_its_shadow_behind_it(self):
        for target in fig4.TARGETS:
            with self.subTest(position=target.letter, object=target.name):
                truth = self.frame(target).truth
                echo = np.isin(truth["object_id"], self.object_ids(target.name))
                others = [i for t in fig4.TARGETS if t is not target for i in self.object_ids(t.name)]
                self.assertFalse(np.isin(truth["object_id"], others).any(), "only its own object in view")
                self.check_echo_and_shadow(target, echo, truth["shadow"], "ground truth", stray=0.005)

    def test_labels_when_the_renderer_writes_them(self):
        frames = sorted(self.images.glob("labels_*.json"))
        if not frames:
            self.skipTest("sonar-render has no --labels")
        from PIL import Image
        for target in fig4.TARGETS:
            with self.subTest(position=target.letter, object=target.name):
                frame = fig4.FRAME_OF[target.letter]
                labels = json.loads((self.images / f"labels_{frame:06d}.json").read_text())
                mine = [i for i in labels["instances"] if i["name"] == target.name]
                self.assertEqual([i["class"] for i in mine], [target.kind])
                self.assertEqual(len(labels["instances"]), 1, "only its own object in view")
                with Image.open(self.images / f"instances_{frame:06d}.png") as image:
                    instances = np.asarray(image)
                with Image.open(self.images / f"shadows_{frame:06d}.png") as image:
                    shadows = np.asarray(image)
                self.check_echo_and_shadow(target, instances == mine[0]["id"], shadows == mine[0]["id"], "labels")

    def test_the_figure_and_its_images(self):
        from PIL import Image
        for t in fig4.TARGETS:
            frame = fig4.FRAME_OF[t.letter]
            for name, source in ((f"{t.letter}_polar.png", f"frame_{frame:06d}.png"),
                                 (f"{t.letter}_fan.png", f"fan_{frame:06d}.png")):
                with Image.open(self.out / name) as mine, Image.open(self.images / source) as rendered:
                    np.testing.assert_array_equal(np.asarray(mine), np.asarray(rendered), name)
        with Image.open(self.out / "overview.png") as overview, Image.open(self.out / "fig4.png") as figure:
            self.assertEqual(overview.size, (384, 180))  # --quick
            # The overview, scaled to the panels' width, above the fans of the window (R_min cos(A/2) to R_max
            # ahead, at the fan's height / R_max pixels a metre).
            g = self.grid
            window_rows = (g.r1 - g.r0 * math.cos(g.aperture / 2)) * g.rows / g.r1
            self.assertGreater(figure.height, overview.height * figure.width / overview.width + window_rows)

    def test_nothing_is_replaced_without_overwrite(self):
        before = {p.name: p.read_bytes() for p in self.out.iterdir()}
        command = [BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                   str(REPO / "pipelines" / "fig4.py"), "--", "--out", str(self.out), "--work", str(self.work),
                   "--quick", "--renderer", os.environ["SONAR_RENDER"]]
        done = subprocess.run(command, capture_output=True, text=True)
        self.assertEqual(done.returncode, 1)
        errors = [line for line in done.stderr.splitlines() if line.startswith("fig4:")]
        self.assertEqual(len(errors), 1, done.stderr)
        self.assertRegex(errors[0], r"^fig4: .*: exists \(--overwrite to replace it\)$")
        self.assertEqual({p.name: p.read_bytes() for p in self.out.iterdir()}, before)


if __name__ == "__main__":
    unittest.main()
