"""make_object_dataset.py end to end (needs Blender and $SONAR_RENDER): plan, Blender export, sonar-render --labels
--fan, splits and card, twice with the same seed in the same folder: the same files, byte for byte; no scene in
two splits; the card's counts those recounted from the mask files (test_object_example.check_dataset)."""
import hashlib
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from test_object_example import SCRIPT, SPLITS, check_dataset  # noqa: E402

ARGS = ["--scenes", "3", "--frames", "3", "--max-objects", "3", "--seed", "11", "--seabeds", "gaussian",
        "perlin_high", "photo_gravel", "--texture-resolution", "64", "--fan"]


def hashes(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(pathlib.Path(folder).rglob("*")) if p.is_file()}


def run(out, *extra):
    command = [sys.executable, str(SCRIPT), "--out", str(out), *ARGS, *extra]
    if os.environ.get("SONAR_BLENDER"):
        command += ["--blender", os.environ["SONAR_BLENDER"]]
    return subprocess.run(command, capture_output=True, text=True)


@unittest.skipUnless(os.access(os.environ.get("SONAR_RENDER", ""), os.X_OK), "set SONAR_RENDER")
class ObjectDatasetRunTest(unittest.TestCase):
    def test_same_seed_same_bytes_whole_scenes_and_counts(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "objects"
            first = run(out)
            self.assertEqual(first.returncode, 0, first.stderr)
            plan, card = check_dataset(self, out)
            before = hashes(out)
            # Frames, masks, labels, COCO (scenes' and splits'), card, plan, exports.
            for name in ("plan.json", "dataset.json", "dataset_card.md", "coco/train_fan.json",
                         "scenes/scene_00000/export/scene.gltf", "scenes/scene_00000/images/fan_instances_000001.png",
                         "scenes/scene_00000/images/coco_polar.json", "scenes/scene_00000/images/labels_000003.json"):
                self.assertIn(name, before)
            out.rename(out.with_name("first"))  # the same path again: the manifests name their inputs' paths
            second = run(out)
            self.assertEqual(second.returncode, 0, second.stderr)
            after = hashes(out)
            self.assertEqual(sorted(after), sorted(before))
            self.assertEqual([k for k in before if before[k] != after[k]], [])
            # No scene in two splits: the card's lists are disjoint, cover the plan, and each split's COCO
            # images are of its own scenes only.
            splits = [set(card["splits"][s]) for s in SPLITS]
            self.assertEqual(sum(len(s) for s in splits), len(set().union(*splits)))
            self.assertEqual(set().union(*splits), {s["name"] for s in plan["scenes"]})
            self.assertEqual({s["name"]: s["split"] for s in plan["scenes"]},
                             {n: split for split in SPLITS for n in card["splits"][split]})


if __name__ == "__main__":
    unittest.main()
