"""sonarsim's labels: COCO RLE against strings counted by hand from the specification, the class catalogue,
a labelled run's masks, boxes and COCO files (made here, labelled_run.py), the torch detection view and the
contact sheet; with SONAR_RENDER set, a scene rendered with --labels read back (RendererLabels).

    /usr/bin/python3 -m unittest -v test_labels            # from tests/python
    SONAR_RENDER=build/renderer/sonar-render /usr/bin/python3 -m unittest -v test_labels
"""
import contextlib
import io
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import types
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
import sonarsim  # noqa: E402
from sonarsim import labels, torch_adapter, vis  # noqa: E402
import labelled_run  # noqa: E402
import scenes  # noqa: E402

RENDERER = os.environ.get("SONAR_RENDER")
REPO = pathlib.Path(__file__).resolve().parents[2]


def column(counts):
    """A (sum, 1) mask of alternating runs, 0s first: a single column, so column-major order is plain."""
    values = np.arange(len(counts)) % 2
    return np.repeat(values, counts).astype(np.uint8)[:, None]


class RLE(unittest.TestCase):
    # COCO's string (maskApi.c rleToString): count i (from i = 3 on, its difference from count i - 2) in 5-bit
    # groups, least significant first, each written as chr(48 + group), with 0x20 set on every group but the last;
    # the last group's 0x10 is the sign (so a group of 16..31 that ends a positive number needs one more, '0').
    HAND = [
        ([4], "4"),             # 4 < 16: one group, '0' + 4
        ([0, 4], "04"),         # a set first pixel: the first run of 0s is empty
        ([16], "`0"),           # 16 = 0b10000: the sign bit would be set, so 16 | 0x20 = 48 -> '`', then 0 -> '0'
        ([40], "X1"),           # 40 = 1 * 32 + 8: 8 | 0x20 = 40 -> 'X', then 1 -> '1' (a run > 32)
        ([1030], "VP1"),        # 1030 = 1 * 1024 + 0 * 32 + 6: 'V' (6 | 32), 'P' (0 | 32), '1' (a run > 1024)
        ([1030, 1], "VP11"),
        ([3, 1, 2, 1, 9], "31207"),   # 3, 1, 2, then 1 - 1 = 0 -> '0' and 9 - 2 = 7 -> '7' (the deltas)
        ([5, 40, 3, 100], "5X13l1"),  # 100 - 40 = 60 = 1 * 32 + 28: 28 has 0x10, so 28 | 32 = 60 -> 'l', then '1'
        # 1100 = 34 * 32 + 12 -> '\\' (12 | 32), 34 = 1 * 32 + 2 -> 'R' (2 | 32), '1'; then 2; then
        # 30 - 1100 = -1070 = -34 * 32 + 18 -> 'b' (18 | 32), -34 = -2 * 32 + 30 -> 'n' (30 | 32),
        # -2 = -1 * 32 + 30 -> 'N' (30, the sign bit set and -1 left: the end)
        ([0, 1100, 2, 30], "0\\R12bnN"),
    ]

    def test_strings_counted_by_hand(self):
        for counts, text in self.HAND:
            with self.subTest(counts=counts):
                self.assertEqual(labels.counts_to_string(counts), text)
                self.assertEqual(labels.string_to_counts(text), counts)
                mask = column(counts)
                self.assertEqual(labels.encode(mask), {"size": [sum(counts), 1], "counts": text})
                np.testing.assert_array_equal(labels.decode({"size": [sum(counts), 1], "counts": text}), mask)

    def test_column_major(self):
        mask = np.array([[0, 1, 0],
                         [0, 1, 1],
                         [1, 0, 0]], np.uint8)
        # Down the columns: 0 0 1 | 1 1 0 | 0 1 0 -> runs 2 0s, 3 1s, 2 0s, 1 1, 1 0 -> counts [2, 3, 2, 1, 1];
        # string: '2', '3', '2', then 1 - 3 = -2 -> 30 (sign set, -1 left) -> 'N', 1 - 2 = -1 -> 31 -> 'O'.
        self.assertEqual(labels.counts_of(mask), [2, 3, 2, 1, 1])
        self.assertEqual(labels.encode(mask), {"size": [3, 3], "counts": "232NO"})
        np.testing.assert_array_equal(labels.decode({"size": [3, 3], "counts": "232NO"}), mask)
        np.testing.assert_array_equal(labels.decode({"size": [3, 3], "counts": [2, 3, 2, 1, 1]}), mask)  # uncompressed
        self.assertEqual(labels.encode(np.zeros((0, 5))), {"size": [0, 5], "counts": "0"})   # maskApi.c: one count, 0

    def test_round_trip_on_random_masks(self):
        rng = np.random.default_rng(25)
        for _ in range(300):
            h, w = rng.integers(1, 80, size=2)
            kind = rng.integers(3)
            if kind == 0:
                mask = rng.random((h, w)) < rng.random()                    # salt and pepper
            elif kind == 1:
                y, x = np.mgrid[0:h, 0:w]                                     # a disc
                mask = (y - rng.uniform(0, h)) ** 2 + (x - rng.uniform(0, w)) ** 2 < rng.uniform(1, 40) ** 2
            else:
                mask = np.zeros((h, w), bool)                                 # long runs: a tall mask's columns
                mask[rng.integers(h):, rng.integers(w):] = True
            rle = labels.encode(mask)
            np.testing.assert_array_equal(labels.decode(rle), mask)
            self.assertEqual(labels.area(rle), int(mask.sum()))
            self.assertEqual(sum(labels.string_to_counts(rle["counts"])), h * w)
        big = np.zeros((2000, 3), bool)
        big[1500:, 1] = True      # runs of 3500 and 500 then 1000: several groups and a negative delta
        self.assertEqual(labels.counts_of(big), [3500, 500, 2000])
        np.testing.assert_array_equal(labels.decode(labels.encode(big)), big)

    def test_bbox_of(self):
        mask = np.zeros((7, 9), bool)
        mask[2, 3] = mask[5, 6] = True
        self.assertEqual(labels.bbox_of(mask), [3, 2, 4, 4])   # x = first column, y = first row, extents + 1
        self.assertEqual(labels.bbox_of(np.zeros((3, 3))), [0, 0, 0, 0])

    def test_bad_rle(self):
        for rle, message in (({"size": [2, 2], "counts": "4~"}, "segmentation.counts: character 1 ('~')"),
                             ({"size": [2, 2], "counts": "X"}, "segmentation.counts: ends inside a count"),
                             ({"size": [2, 2], "counts": "5"}, "segmentation.counts: the runs cover 5 pixels"),
                             ({"size": [2, 2], "counts": "010N"}, "segmentation.counts: count 3 is negative (-1)"),
                             ({"size": [2], "counts": "4"}, "segmentation.size: must be [height, width]"),
                             ({"size": [2, 2], "counts": [4, -1, 1]}, "segmentation.counts: must be"),
                             ({"counts": "4"}, "segmentation.size"), ("4", "segmentation: an RLE object")):
            with self.subTest(rle=rle), self.assertRaises(sonarsim.DatasetError) as e:
                labels.decode(rle, "coco.json")
            self.assertTrue(str(e.exception).startswith(f"coco.json: field {message}"), str(e.exception))

    def test_pycocotools_agrees(self):
        try:
            from pycocotools import mask as coco_mask
        except ImportError:
            self.skipTest("pycocotools is not installed (not in Debian 12)")
        rng = np.random.default_rng(3)
        for _ in range(50):
            mask = rng.random(tuple(rng.integers(1, 60, size=2))) < 0.3
            theirs = coco_mask.encode(np.asfortranarray(mask.astype(np.uint8)))
            self.assertEqual(labels.encode(mask)["counts"], theirs["counts"].decode("ascii"))
            np.testing.assert_array_equal(coco_mask.decode(dict(theirs)), labels.decode(labels.encode(mask)))


class Catalogue(unittest.TestCase):
    SPEC = {1: "barrel", 2: "cannon", 3: "boat", 4: "wreck", 5: "tyre", 6: "bottle", 7: "chain", 8: "pipe",
            9: "anchor", 10: "rock", 11: "concrete_block", 12: "mine_cylinder", 13: "mine_sphere", 14: "box"}

    def setUp(self):
        self.dir = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory()))

    def test_the_projects_catalogue(self):
        if not (REPO / "renderer" / "classes" / "sonar_classes.json").is_file():
            self.skipTest("renderer/classes/sonar_classes.json is not there yet")
        self.assertEqual(labels.class_catalogue(), self.SPEC)
        self.assertEqual(labels.class_catalogue(REPO / "renderer" / "classes" / "sonar_classes.json"), self.SPEC)

    def test_a_file_of_ones_own(self):
        path = self.dir / "classes.json"
        path.write_text(json.dumps({"classes": [{"id": 7, "name": "crab_pot"}, {"id": 65535, "name": "z9"}]}))
        self.assertEqual(labels.class_catalogue(path), {7: "crab_pot", 65535: "z9"})

    def test_bad_catalogues(self):
        path = self.dir / "classes.json"
        for classes, message in (([{"id": 0, "name": "a"}], "classes[0].id: must be an integer from 1 to 65535"),
                                 ([{"id": 65536, "name": "a"}], "classes[0].id: must be an integer from 1"),
                                 ([{"id": True, "name": "a"}], "classes[0].id"),
                                 ([{"id": 1, "name": "Barrel"}], "classes[0].name: must match"),
                                 ([{"id": 1, "name": "a"}, {"id": 1, "name": "b"}], "classes[1].id: 1 is given twice"),
                                 ([{"id": 1, "name": "a"}, {"id": 2, "name": "a"}], "classes[1].name: 'a' is given"),
                                 ({"id": 1}, "classes: a list of classes")):
            path.write_text(json.dumps({"classes": classes}))
            with self.subTest(classes=classes), self.assertRaises(sonarsim.DatasetError) as e:
                labels.class_catalogue(path)
            self.assertTrue(str(e.exception).startswith(f"{path}: field {message}"), str(e.exception))


class FanOfMasks(unittest.TestCase):
    def test_nearest_polar_pixel(self):
        """Each fan pixel of a mask whose values name their polar pixel (64 row + column) takes one whose centre
        is within half a bin and half a beam of the fan pixel's (range, azimuth); outside the fan, 0."""
        g = sonarsim.SonarGeometry(labelled_run.SONAR)
        fan = g.fan(300)
        rows, cols = np.mgrid[0:100, 0:60]
        named = (64 * rows + cols + 1).astype(np.uint16)
        out = fan.nearest(named)
        self.assertEqual((out.shape, out.dtype), (fan.shape, np.uint16))
        inside = fan.mask()
        np.testing.assert_array_equal(out[~inside], 0)
        y, x = np.nonzero(inside)
        row, col = np.divmod(out[y, x].astype(np.int64) - 1, 64)
        r, theta = fan.pixel_to_polar(x, y)
        u, v = np.clip(g.row_of_range(r), 0, 99), np.clip(g.col_of_azimuth(theta), 0, 59)
        self.assertLessEqual(np.max(np.abs(row - u)), 0.5 + 1e-5)
        self.assertLessEqual(np.max(np.abs(col - v)), 0.5 + 1e-5)
        with self.assertRaisesRegex(ValueError, "polar mask is"):
            fan.nearest(np.zeros((3, 3), np.uint16))


class WithRun(unittest.TestCase):
    """A run made by labelled_run.py in cls.folder, and what was drawn in it, cls.drawn."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="sonarsim_labels_")
        cls.folder = pathlib.Path(cls.tmp.name) / "run"
        cls.drawn = labelled_run.write_run(cls.folder)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()


class LabelledRun(WithRun):
    """What sonarsim reads of the run equals what was drawn."""

    def copy(self):
        """A copy of the run to spoil."""
        out = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory())) / "run"
        shutil.copytree(self.folder, out)
        return out

    def test_masks_and_boxes(self):
        ds = sonarsim.Dataset(self.folder, fan=True, labels=True)
        self.assertEqual(ds.frames, list(labelled_run.FRAMES))
        self.assertEqual(ds.categories, {1: "barrel", 2: "cannon", 3: "boat", 6: "bottle", 10: "rock"})
        fan_shape = ds.geometry.fan(labelled_run.FAN_HEIGHT).shape
        for f in ds.frames:
            for fan, shape in ((False, (100, 60)), (True, fan_shape)):
                prefix = "fan_" if fan else ""
                instances, classes, shadows = ds.instances(f, fan), ds.classes(f, fan), ds.shadows(f, fan)
                for got, kind in ((instances, "instances"), (classes, "classes"), (shadows, "shadows")):
                    self.assertEqual(got.dtype, np.uint16)
                    self.assertEqual(got.shape, shape)
                    np.testing.assert_array_equal(got, self.drawn[f][prefix + kind])
                boxes = ds.boxes(f, fan)
                self.assertEqual(sorted(b["id"] for b in boxes), sorted(set(np.unique(instances)) - {0}))
                for b in boxes:
                    mask = instances == b["id"]
                    self.assertEqual(b["pixels"], int(mask.sum()))             # area = count
                    self.assertEqual(b["bbox"], labels.bbox_of(mask))           # box = the mask's extents
                    np.testing.assert_array_equal(classes[mask], b["category_id"])
                    self.assertEqual(ds.categories[b["category_id"]], b["class"])
        self.assertNotIn(3, [b["id"] for b in ds.boxes(12)])       # the rock is out of frame 12
        self.assertIn(5, [b["id"] for b in ds.boxes(12)])          # the bottle's one pixel: not in the fan
        self.assertNotIn(5, [b["id"] for b in ds.boxes(12, fan=True)])
        self.assertIsNone(ds.labels(12)["instances"][-1]["fan"]["bbox"])
        self.assertEqual([b["bbox"] for b in ds.boxes(10) if b["id"] == 1], [[10, 30, 8, 8]])  # the drawn rectangle
        sample = ds[0]
        self.assertEqual(set(sample.labels), {"instances", "classes", "shadows", "boxes", "fan_instances",
                                              "fan_classes", "fan_shadows", "fan_boxes"})
        self.assertIsNone(sonarsim.Dataset(self.folder)[0].labels)

    def test_coco_equals_the_masks(self):
        ds = sonarsim.Dataset(self.folder, labels=True)
        for fan in (False, True):
            coco = ds.coco(fan)
            self.assertEqual([i["id"] for i in coco["images"]], ds.frames)
            self.assertEqual(coco["images"][0]["file_name"], "fan_000010.png" if fan else "frame_000010.png")
            by_image = {}
            for k, ann in enumerate(coco["annotations"]):
                mask = labels.decode(ann["segmentation"], ds.folder, f"annotations[{k}].segmentation")
                frame, instance = divmod(ann["id"], 65536)
                self.assertEqual(frame, ann["image_id"])
                np.testing.assert_array_equal(mask, ds.instances(frame, fan) == instance)
                self.assertEqual(ann["area"], int(mask.sum()))
                self.assertEqual(ann["bbox"], [float(v) for v in labels.bbox_of(mask)])
                by_image.setdefault(frame, []).append(instance)
            for f in ds.frames:
                self.assertEqual(by_image[f], [b["id"] for b in ds.boxes(f, fan)])

    def test_files_come_from_the_manifest(self):
        ds = sonarsim.Dataset(self.folder)
        self.assertEqual(ds.path(11, "fan_shadows"), self.folder / "fan_shadows_000011.png")
        self.assertEqual(ds.files(10)[0], "frame_000010.png")
        folder = self.copy()
        manifest = json.loads((folder / "manifest.json").read_text())
        del manifest["frames"][1]["files"][1]                                  # frame 11's fan
        (folder / "manifest.json").write_text(json.dumps(manifest))
        ds = sonarsim.Dataset(folder)
        self.assertFalse(ds.has("fan"))
        with self.assertRaisesRegex(sonarsim.DatasetError,
                                    r"manifest.json: field frames\[1\].files: frame 11 lists no fan_"):
            ds.fan(11)
        with self.assertRaisesRegex(sonarsim.DatasetError, "render with --fan"):
            sonarsim.Dataset(folder, fan=True)

    def test_a_run_without_labels(self):
        folder = self.copy()
        manifest = json.loads((folder / "manifest.json").read_text())
        for entry in manifest["frames"]:
            entry["files"] = entry["files"][:2]
        (folder / "manifest.json").write_text(json.dumps(manifest))
        with self.assertRaises(sonarsim.DatasetError) as e:
            sonarsim.Dataset(folder, labels=True)
        self.assertEqual(str(e.exception), f"{folder}: no labels (render with --labels)")
        with self.assertRaisesRegex(ImportError if not has_torch() else sonarsim.DatasetError,
                                    "python3-torch" if not has_torch() else "no labels"):
            sonarsim.Dataset(folder).detection()

    def test_bad_files(self):
        folder = self.copy()
        ds = sonarsim.Dataset(folder, labels=True)
        labelled_run.save_png(folder / "instances_000010.png", np.zeros((100, 60), np.uint8))
        with self.assertRaisesRegex(sonarsim.DatasetError,
                                    "instances_000010.png: expected a 16-bit grey PNG, got 8-bit"):
            ds.instances(10)
        labelled_run.save_png(folder / "classes_000010.png", np.zeros((99, 60), np.uint16))
        with self.assertRaisesRegex(sonarsim.DatasetError, "classes_000010.png: is 99 x 60 pixels, expected 100 x 60"):
            ds.classes(10)
        path = folder / "labels_000011.json"
        good = json.loads(path.read_text())
        for change, message in ((lambda d: d["instances"][0].update(id=0), r"field instances\[0\].id: must be from 1"),
                                (lambda d: d["instances"][1]["polar"].update(bbox=[1, 2, 3]),
                                 r"field instances\[1\].polar.bbox: must be \[x, y, w, h\]"),
                                (lambda d: d["instances"][1].update({"class": 3}),
                                 r"field instances\[1\].class: must be a string"),
                                (lambda d: d["instances"][0]["polar"].update(pixels=10 ** 6),
                                 r"field instances\[0\].polar.bbox: a 8 x 8 box cannot hold 1000000 pixels"),
                                (lambda d: d.update(frame=12), "field frame: is 12, the manifest lists it as frame 11"),
                                (lambda d: d.pop("instances"), "field instances: a list")):
            data = json.loads(json.dumps(good))
            change(data)
            path.write_text(json.dumps(data))
            with self.subTest(message=message), self.assertRaisesRegex(sonarsim.DatasetError, f"^{path}: {message}"):
                ds.boxes(11)
        coco_path = folder / "coco_polar.json"
        good = json.loads(coco_path.read_text())
        for change, message in ((lambda d: d["annotations"][2].update(image_id=99),
                                 r"annotations\[2\].image_id: no image 99"),
                                (lambda d: d["annotations"][0]["segmentation"].update(size=[60, 100]),
                                 r"annotations\[0\].segmentation.size: is \[60, 100\], image 10 is \[100, 60\]"),
                                (lambda d: d["annotations"][1].update(category_id=4),
                                 r"annotations\[1\].category_id: no category 4"),
                                (lambda d: d["annotations"].append(d["annotations"][0]),
                                 r"annotations\[11\].id: annotation 655361"),
                                (lambda d: d.pop("images"), "images: a list is needed")):
            data = json.loads(json.dumps(good))
            change(data)
            coco_path.write_text(json.dumps(data))
            with self.subTest(message=message), \
                    self.assertRaisesRegex(sonarsim.DatasetError, f"^{coco_path}: field {message}"):
                ds.coco()
        coco_path.unlink()
        (folder / "coco_polar_frames_10-12.json").write_text("{}")
        with self.assertRaisesRegex(sonarsim.DatasetError, "coco_polar.json: missing: the folder holds shards"):
            ds.coco()


def has_torch():
    try:
        import torch  # noqa: F401
    except ImportError:
        return False
    return True


class Detection(WithRun):
    def check_target(self, ds, frame, fan, image, target, as_array):
        boxes = ds.boxes(frame, fan)
        instances = ds.instances(frame, fan)
        h, w = instances.shape
        n = len(boxes)
        self.assertEqual(as_array(image).shape, (1, h, w))
        self.assertEqual(as_array(image).dtype, np.float32)
        picture = ds.fan(frame) if fan else ds.polar(frame)
        np.testing.assert_allclose(as_array(image)[0] * 255, picture, atol=1e-3)
        self.assertEqual(target["image_id"], frame)
        got = {k: as_array(v) for k, v in target.items() if k != "image_id"}
        self.assertEqual((got["boxes"].shape, got["boxes"].dtype), ((n, 4), np.float32))
        self.assertEqual((got["labels"].shape, got["labels"].dtype), ((n,), np.int64))
        self.assertEqual((got["masks"].shape, got["masks"].dtype), ((n, h, w), np.uint8))
        for k, b in enumerate(boxes):
            mask = got["masks"][k].astype(bool)
            np.testing.assert_array_equal(mask, instances == b["id"])
            rows, cols = np.nonzero(mask)
            # torchvision's corners: x0, y0 the first column and row, x1 = x + w, y1 = y + h (one past the last)
            np.testing.assert_array_equal(got["boxes"][k], [cols.min(), rows.min(), cols.max() + 1, rows.max() + 1])
            self.assertEqual(got["labels"][k], b["category_id"])
            self.assertEqual(got["area"][k], mask.sum())
        np.testing.assert_array_equal(got["iscrowd"], np.zeros(n))

    def test_targets_with_a_stand_in(self):
        """What the adapter hands torch.from_numpy (PyTorch is not a dependency)."""
        fake = types.SimpleNamespace(from_numpy=lambda a: ("tensor", a),
                                     utils=types.SimpleNamespace(data=types.SimpleNamespace(Dataset=object)))
        ds = sonarsim.Dataset(self.folder, fan=True, labels=True)
        for f in ds.frames:
            for fan in (False, True):
                image, target = torch_adapter.detection_item(f, ds.fan(f) if fan else ds.polar(f), ds.boxes(f, fan),
                                                             ds.instances(f, fan), fake)
                self.check_target(ds, f, fan, image, target, lambda t: t[1])
        image, target = torch_adapter.detection_item(5, np.zeros((4, 3), np.uint8), [], np.zeros((4, 3), np.uint16),
                                                     fake)
        self.assertEqual(target["boxes"][1].shape, (0, 4))      # no object: empty, of the right shapes
        self.assertEqual(target["masks"][1].shape, (0, 4, 3))
        saved = sys.modules.get("torch")
        sys.modules["torch"] = fake
        try:
            view = ds.detection(fan=True, transform=lambda image, target: target["image_id"])
            self.assertEqual([view[i] for i in range(len(view))], list(labelled_run.FRAMES))
        finally:
            if saved is None:
                del sys.modules["torch"]
            else:
                sys.modules["torch"] = saved

    @unittest.skipUnless(has_torch(), "PyTorch is not installed (Debian: python3-torch)")
    def test_targets_with_torch(self):
        import torch

        ds = sonarsim.Dataset(self.folder, fan=True, labels=True)
        for fan in (False, True):
            view = ds.detection(fan)
            self.assertIsInstance(view, torch.utils.data.Dataset)
            for k, f in enumerate(ds.frames):
                image, target = view[k]
                self.assertEqual(target["boxes"].dtype, torch.float32)
                self.assertEqual(target["labels"].dtype, torch.int64)
                self.assertEqual(target["masks"].dtype, torch.uint8)
                self.check_target(ds, f, fan, image, target, lambda t: t.numpy())
            loader = torch.utils.data.DataLoader(view, batch_size=2, collate_fn=lambda batch: tuple(zip(*batch)))
            images, targets = next(iter(loader))
            self.assertEqual([t["image_id"] for t in targets], ds.frames[:2])


class ContactSheet(WithRun):
    def run_vis(self, out, *args):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = vis.main([str(self.folder), "--out", str(out), *map(str, args)])
        return code, err.getvalue()

    def size(self, path):
        from PIL import Image

        with Image.open(path) as image:
            return image.size, image.mode

    def test_sheet_sizes(self):
        out = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory()))
        # Polar 100 x 60: beams widened 1 (100 <= 2 * 60), scale round(320 / 100) = 3 -> tiles 180 x 300, with the
        # 18-pixel caption 318 high; 3 frames in 2 columns (round(sqrt(3 * 318 / 180)) = 2), 2 rows.
        self.assertEqual(self.run_vis(out / "polar.png", "--shadows"), (0, ""))
        self.assertEqual(self.size(out / "polar.png"), ((4 + 2 * (180 + 4), 22 + 4 + 2 * (318 + 4)), "RGB"))
        # Fan 200 x 105 (labelled_run.FAN_HEIGHT): scale round(320 / 200) = 2 -> 210 x 418; 3 columns asked for.
        self.assertEqual(self.run_vis(out / "fan.png", "--fan", "--columns", 3), (0, ""))
        self.assertEqual(self.size(out / "fan.png"), ((4 + 3 * (210 + 4), 22 + 4 + 1 * (418 + 4)), "RGB"))
        # Frames 11 <= f < 13, scale 1: tiles 60 x 118, one column.
        self.assertEqual(self.run_vis(out / "two.png", "--frames", "11:13", "--scale", 1, "--columns", 1), (0, ""))
        self.assertEqual(self.size(out / "two.png"), ((4 + 60 + 4, 22 + 4 + 2 * (118 + 4)), "RGB"))
        self.assertEqual(sorted(p.name for p in out.iterdir()), ["fan.png", "polar.png", "two.png"])  # no leftovers

    def test_tile_pixels(self):
        """An instance's pixels take its colour at 45 %, the others keep the image's grey; the box lies just outside."""
        image = np.full((40, 30), 100, np.uint8)
        instances = np.zeros((40, 30), np.uint16)
        instances[20:22, 2:6] = 7
        boxes = [{"id": 7, "class": "tyre", "bbox": [2, 20, 4, 2]}]
        picture = np.asarray(vis.tile(image, instances, boxes, scale=(1, 1), caption="x"))
        self.assertEqual(picture.shape, (vis.CAPTION + 40, 30, 3))
        picture = picture[vis.CAPTION:]
        expected = np.rint(0.55 * 100 + 0.45 * np.array(vis.colour(7)))
        np.testing.assert_array_equal(picture[20:22, 2:6].reshape(-1, 3), np.tile(expected, (8, 1)))
        np.testing.assert_array_equal(picture[19, 1:7], np.tile(vis.colour(7), (6, 1)))     # the box's top line
        np.testing.assert_array_equal(picture[22, 1:7], np.tile(vis.colour(7), (6, 1)))     # and its bottom line
        np.testing.assert_array_equal(picture[23:, :], np.full((17, 30, 3), 100))           # untouched

    def test_refusals(self):
        out = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory()))
        (out / "sheet.png").write_bytes(b"mine")
        code, err = self.run_vis(out / "sheet.png")
        self.assertEqual((code, err),
                         (1, f"sonarsim.vis: {out / 'sheet.png'}: exists (give --overwrite to replace it)\n"))
        self.assertEqual((out / "sheet.png").read_bytes(), b"mine")
        self.assertEqual(self.run_vis(out / "sheet.png", "--overwrite"), (0, ""))
        self.assertEqual(self.size(out / "sheet.png")[1], "RGB")
        code, err = self.run_vis(out / "other.png", "--frames", "20:30")
        self.assertEqual((code, err.strip()),
                         (1, f"sonarsim.vis: --frames 20:30: no frame of {self.folder} is in that range"))
        code, err = self.run_vis(out / "other.png", "--frames", "a:b")
        self.assertEqual(code, 1)
        self.assertIn("--frames: 'a:b' is not A:B", err)
        code, err = self.run_vis(out / "nowhere" / "other.png")
        self.assertEqual(code, 1)
        self.assertIn("no folder", err)
        bare = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory())) / "run"
        shutil.copytree(self.folder, bare)
        manifest = json.loads((bare / "manifest.json").read_text())
        for entry in manifest["frames"]:
            entry["files"] = entry["files"][:1]
        (bare / "manifest.json").write_text(json.dumps(manifest))
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            self.assertEqual(vis.main([str(bare), "--out", str(out / "other.png")]), 1)
        self.assertEqual(err.getvalue(), f"sonarsim.vis: {bare}: no labels (render with --labels)\n")
        self.assertEqual(sorted(p.name for p in out.iterdir()), ["sheet.png"])

    def test_command_line(self):
        out = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory())) / "sheet.png"
        done = subprocess.run([sys.executable, "-m", "sonarsim.vis", str(self.folder), "--out", str(out), "--fan"],
                              cwd=REPO / "python", capture_output=True, text=True)
        self.assertEqual((done.returncode, done.stderr), (0, ""))
        self.assertTrue(out.is_file())

    def test_frame_choice(self):
        self.assertEqual(vis.choose_frames(list(range(10)), "3:6"), [3, 4, 5])
        self.assertEqual(vis.choose_frames(list(range(10)), ":2"), [0, 1])
        self.assertEqual(vis.choose_frames(list(range(-3, 3)), "-2:"), [-2, -1, 0, 1, 2])
        self.assertEqual(vis.choose_frames(list(range(100)), None, limit=5), [0, 25, 50, 74, 99])
        with self.assertRaisesRegex(ValueError, "not A:B"):
            vis.choose_frames([1], "5")


def renderer_has_labels():
    if not RENDERER:
        return False
    done = subprocess.run([RENDERER, "--help"], capture_output=True, text=True)
    return "--labels" in done.stdout + done.stderr


@unittest.skipUnless(renderer_has_labels(), "set SONAR_RENDER to a sonar-render with --labels")
class RendererLabels(unittest.TestCase):
    """The seabed and box of scenes.py, the box of class barrel, rendered with --labels --fan --ground-truth:
    what sonarsim reads of the masks, the labels files and the COCO files agrees, and with the ground truth."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="sonarsim_render_labels_")
        root = pathlib.Path(cls.tmp.name)
        inputs = root / "inputs"
        inputs.mkdir()
        scenes.write_scene(inputs, box_class="barrel")
        scenes.write_poses(inputs)
        scenes.write_sonar(inputs, "paper")
        cls.folder = root / "run"
        command = [RENDERER, "--scene", str(inputs / "scene.gltf"), "--poses", str(inputs / "poses.csv"),
                   "--sonar", str(inputs / "sonar_paper.json"), "--out", str(cls.folder), "--no-noise", "-q",
                   "--labels", "--fan", "--ground-truth"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(command)}: {done.stderr.strip()}")
        cls.ds = sonarsim.Dataset(cls.folder, fan=True, labels=True, ground_truth=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_manifest(self):
        ds = self.ds
        self.assertEqual(ds.frames, [10, 11, 12])
        self.assertEqual(ds.categories, labels.class_catalogue())     # the project's catalogue, by default
        self.assertEqual(ds.manifest["labels"]["instances"],
                         [{"id": 1, "node": 2, "name": "box", "class": "barrel", "category_id": 1}])
        for f in ds.frames:
            for kind in ("labels", "instances", "classes", "shadows", "fan_instances", "fan_classes", "fan_shadows"):
                self.assertTrue(ds.path(f, kind).is_file(), kind)

    def test_masks_boxes_and_the_pixel_rule(self):
        ds = self.ds
        seen = 0
        for f in ds.frames:
            instances, classes, shadows = ds.instances(f), ds.classes(f), ds.shadows(f)
            self.assertLessEqual(set(np.unique(instances)), {0, 1})
            self.assertLessEqual(set(np.unique(shadows)), {0, 1})
            np.testing.assert_array_equal(classes, np.where(instances == 1, 1, 0))       # barrel is category 1
            truth = ds.truth(f)
            # The box's pixels: an echo of which the box (node 2: object id 3) gives at least half.
            rule = (truth["object_id"] == 3) & (truth["object_share"] >= 0.5)
            np.testing.assert_array_equal(instances == 1, rule)
            self.assertFalse(np.any((shadows == 1) & (instances == 1)))   # a shadow pixel has no echo
            self.assertTrue(np.all(truth["shadow"][shadows == 1]))        # and is the ground truth's shadow
            for fan in (False, True):
                mask = ds.instances(f, fan)
                boxes = ds.boxes(f, fan)
                self.assertEqual([b["id"] for b in boxes], [1] if np.any(mask == 1) else [])
                for b in boxes:
                    self.assertEqual(b["pixels"], int((mask == 1).sum()))
                    self.assertEqual(b["bbox"], labels.bbox_of(mask == 1))
                    self.assertEqual((b["class"], b["category_id"], b["node"]), ("barrel", 1, 2))
            seen += int(np.any(instances == 1))
        self.assertEqual(seen, 3)   # the box is in every frame (test_renderer_agreement sees it too)

    def test_fan_masks_take_the_nearest_polar_pixel(self):
        ds = self.ds
        for f in ds.frames:
            for kind in labels.MASKS:
                polar, fan = getattr(ds, kind)(f), getattr(ds, kind)(f, fan=True)
                np.testing.assert_array_equal(fan, labelled_run.fan_of(ds.geometry, polar, ds.fan_shape()[0]))

    def test_coco_equals_the_masks(self):
        ds = self.ds
        for fan in (False, True):
            coco = ds.coco(fan)
            shape = ds.fan_shape() if fan else (120, 32)
            self.assertEqual([(i["id"], i["file_name"], i["height"], i["width"]) for i in coco["images"]],
                             [(f, f"{'fan' if fan else 'frame'}_{f:06d}.png", *shape) for f in ds.frames])
            self.assertEqual({c["id"]: c["name"] for c in coco["categories"]}, labels.class_catalogue())
            self.assertEqual({c["supercategory"] for c in coco["categories"]}, {"object"})
            annotations = {a["image_id"]: a for a in coco["annotations"]}
            self.assertEqual(len(annotations), len(coco["annotations"]))    # one object: one annotation an image
            for f in ds.frames:
                mask = ds.instances(f, fan) == 1
                if not mask.any():
                    self.assertNotIn(f, annotations)
                    continue
                a = annotations[f]
                self.assertEqual((a["id"], a["category_id"], a["iscrowd"]), (f * 65536 + 1, 1, 0))
                np.testing.assert_array_equal(labels.decode(a["segmentation"]), mask)   # our reader of the RLE
                self.assertEqual(a["area"], int(mask.sum()))
                self.assertEqual(a["bbox"], [float(v) for v in labels.bbox_of(mask)])

    def test_detection_and_sheet(self):
        ds = self.ds
        fake = types.SimpleNamespace(from_numpy=lambda a: a)
        for fan in (False, True):
            f = ds.frames[0]
            image, target = torch_adapter.detection_item(f, ds.fan(f) if fan else ds.polar(f), ds.boxes(f, fan),
                                                         ds.instances(f, fan), fake)
            x, y, w, h = ds.boxes(f, fan)[0]["bbox"]
            np.testing.assert_array_equal(target["boxes"], [[x, y, x + w, y + h]])
            np.testing.assert_array_equal(target["masks"][0], ds.instances(f, fan) == 1)
        out = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory()))
        for args in ((), ("--fan", "--shadows")):
            with contextlib.redirect_stdout(io.StringIO()):
                self.assertEqual(vis.main([str(self.folder), "--out", str(out / f"sheet{len(args)}.png"), *args]), 0)
