"""The bundled labelled example, examples/objects (needs $SONAR_RENDER, not Blender): a copy of it is finished
(make_object_dataset.py --finish: sonar-render --labels --fan, the splits' COCO files, the card), then its masks,
labels files and COCO files are checked against each other, each frame's aimed object has pixels, and the
card's counts are those recounted from the mask files."""
import json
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
sys.path.insert(0, str(REPO / "python"))

import sonarsim.labels  # noqa: E402
from sonarsim.labels import read_mask  # noqa: E402

EXAMPLE = REPO / "examples" / "objects"
SCRIPT = REPO / "pipelines" / "make_object_dataset.py"
SPLITS = ("train", "val", "test")
GEOMETRIES = {"polar": ("", "frame_"), "fan": ("fan_", "fan_")}  # mask prefix, image prefix


def box(mask):
    """[x, y, w, h] of a mask's set pixels, inclusive extents + 1 (COCO), by numpy here."""
    ys, xs = np.nonzero(mask)
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)]


def recount(out, plan):
    """The card's counts per split, recounted from the instance and class masks (an annotation: an instance id
    with polar pixels in a frame; its class: the class mask's value at its pixels) and the plan's objects."""
    names = sonarsim.labels.class_catalogue()
    counts = {}
    for split in SPLITS:
        scenes = [s for s in plan["scenes"] if s["split"] == split]
        per_class = {}
        totals = {"scenes": len(scenes), "frames": 0, "objects": 0, "annotations": 0, "annotated_frames": 0}

        def entry(name):
            return per_class.setdefault(name, {"objects": 0, "annotations": 0, "annotated_frames": 0})
        for scene in scenes:
            for obj in scene["objects"]:
                entry(obj["class"])["objects"] += 1
                totals["objects"] += 1
            images = pathlib.Path(out) / "scenes" / scene["name"] / "images"
            for pose in scene["poses"]:
                totals["frames"] += 1
                instances = read_mask(images / f"instances_{pose['frame']:06d}.png")
                classes = read_mask(images / f"classes_{pose['frame']:06d}.png")
                seen = set()
                for i in np.unique(instances[instances > 0]):
                    (category,) = np.unique(classes[instances == i])  # one class an instance
                    entry(names[int(category)])["annotations"] += 1
                    totals["annotations"] += 1
                    seen.add(names[int(category)])
                for name in seen:
                    per_class[name]["annotated_frames"] += 1
                totals["annotated_frames"] += bool(seen)
        counts[split] = dict(totals, classes=dict(sorted(per_class.items())))
    return counts


def check_dataset(test, out):
    """Masks, labels files, per-scene and per-split COCO files and the card of a finished dataset agree."""
    out = pathlib.Path(out)
    plan = json.loads((out / "plan.json").read_text())
    names = sonarsim.labels.class_catalogue()
    ids = {name: i for i, name in names.items()}
    fan = plan["render"]["fan"]
    geometries = ("polar", "fan") if fan else ("polar",)
    annotations_per_scene = {}
    for scene in plan["scenes"]:
        images = out / "scenes" / scene["name"] / "images"
        gltf = json.loads((out / "scenes" / scene["name"] / "export" / "scene.gltf").read_text())
        objects = {o["name"]: o for o in scene["objects"]}
        cocos = {g: sonarsim.labels.read_coco(images / f"coco_{g}.json") for g in geometries}
        for g, coco in cocos.items():
            test.assertEqual([c["id"] for c in coco["categories"]], sorted(names))
            test.assertEqual([i["id"] for i in coco["images"]], [p["frame"] for p in scene["poses"]])
        annotations_per_scene[scene["name"]] = {g: len(c["annotations"]) for g, c in cocos.items()}
        by_image = {g: {} for g in geometries}
        for g, coco in cocos.items():
            for a in coco["annotations"]:
                by_image[g].setdefault(a["image_id"], []).append(a)
        for pose in scene["poses"]:
            f = pose["frame"]
            where = f"{scene['name']} frame {f}"
            labels = sonarsim.labels.read_labels(images / f"labels_{f:06d}.json")
            test.assertEqual(labels["frame"], f)
            listed = {e["id"]: e for e in labels["instances"]}
            for e in listed.values():  # the instance is the plan's object, its glTF node, its class
                test.assertEqual(gltf["nodes"][e["node"]]["name"], e["name"], where)
                test.assertEqual(e["class"], objects[e["name"]]["class"], where)
                test.assertEqual(e["category_id"], ids[e["class"]], where)
            for g in geometries:
                prefix, image_prefix = GEOMETRIES[g]
                instances = read_mask(images / f"{prefix}instances_{f:06d}.png")
                classes = read_mask(images / f"{prefix}classes_{f:06d}.png")
                test.assertEqual(instances.shape, read_mask(images / f"{prefix}shadows_{f:06d}.png").shape)
                test.assertTrue(((instances > 0) == (classes > 0)).all(), where)
                present = {int(i) for i in np.unique(instances[instances > 0])}
                if g == "polar":
                    test.assertEqual(present, set(listed), where)  # the file lists exactly the masks' instances
                else:
                    test.assertLessEqual(present, set(listed), where)
                image = next(i for i in cocos[g]["images"] if i["id"] == f)
                test.assertEqual((image["file_name"], image["height"], image["width"]),
                                 (f"{image_prefix}{f:06d}.png", *instances.shape), where)
                annotations = {a["id"] - f * 65536: a for a in by_image[g].get(f, [])}
                test.assertEqual(set(annotations), present, where)
                for i, e in listed.items():
                    mask = instances == i
                    geometry = e[g]
                    test.assertEqual(geometry["pixels"], int(mask.sum()), where)
                    if not mask.any():
                        test.assertIsNone(geometry["bbox"], where)
                        continue
                    test.assertEqual(geometry["bbox"], box(mask), where)
                    test.assertEqual(set(np.unique(classes[mask]).tolist()), {e["category_id"]}, where)
                    a = annotations[i]
                    test.assertEqual((a["category_id"], a["area"], a["iscrowd"]),
                                     (e["category_id"], int(mask.sum()), 0), where)
                    test.assertEqual(a["bbox"], [float(v) for v in box(mask)], where)
                    decoded = sonarsim.labels.decode(a["segmentation"], str(images), "segmentation")
                    test.assertTrue(np.array_equal(decoded.astype(bool), mask), where)
            # The frame's aimed object has pixels in the polar image.
            target = scene["objects"][pose["target"]]["name"]
            test.assertIn(target, {e["name"] for e in listed.values()}, where)
    # The splits: whole scenes, every scene in one; their COCO files join the scenes'.
    card = json.loads((out / "dataset.json").read_text())
    members = [name for split in SPLITS for name in card["splits"][split]]
    test.assertEqual(sorted(members), sorted(s["name"] for s in plan["scenes"]))  # each scene in exactly one split
    for split in SPLITS:
        for g in geometries:
            coco = json.loads((out / "coco" / f"{split}_{g}.json").read_text())
            test.assertEqual({i["scene"] for i in coco["images"]} - set(card["splits"][split]), set())
            test.assertEqual(len(coco["images"]), sum(len(s["poses"]) for s in plan["scenes"] if s["split"] == split))
            test.assertEqual(len(coco["annotations"]), sum(annotations_per_scene[n][g] for n in card["splits"][split]))
            for image in coco["images"]:
                test.assertTrue((out / image["file_name"]).is_file(), image["file_name"])
    test.assertEqual(card["counts"], recount(out, plan))
    return plan, card


def finish(out):
    return subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), "--finish"], capture_output=True,
                          text=True)


@unittest.skipUnless(os.access(os.environ.get("SONAR_RENDER", ""), os.X_OK), "set SONAR_RENDER")
class ObjectExampleTest(unittest.TestCase):
    def test_the_example_renders_with_consistent_labels(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "objects"
            shutil.copytree(EXAMPLE, out)
            done = finish(out)
            self.assertEqual(done.returncode, 0, done.stderr)
            plan, card = check_dataset(self, out)
            self.assertTrue(plan["render"]["fan"])
            self.assertGreaterEqual(sum(c["frames"] for c in card["counts"].values()), 20)
            self.assertTrue(all(card["counts"][s]["scenes"] >= 1 for s in SPLITS))
            self.assertIn("then rendered and finished with", (out / "dataset_card.md").read_text())


if __name__ == "__main__":
    unittest.main()
