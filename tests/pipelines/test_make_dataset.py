"""One command builds, exports and renders a Fig. 5 dataset (needs Blender and $SONAR_RENDER)."""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines.paper_datasets import noise_seed  # noqa: E402
from sonarsim import read_pose_csv  # noqa: E402

SCRIPT = REPO / "pipelines" / "make_dataset.py"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


@unittest.skipUnless(os.access(os.environ.get("SONAR_RENDER", ""), os.X_OK), "set SONAR_RENDER")
class MakeDatasetTest(unittest.TestCase):
    def test_dataset_then_refusal_to_overwrite(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "fig5"
            done = run("--texture", "photo_rock", "--trajectory", "rotation", "--limit", "2", "--out", str(out))
            self.assertEqual(done.returncode, 0, done.stderr)
            images = out / "images"
            self.assertIn(str(images), done.stdout)
            self.assertEqual(sorted(p.name for p in images.glob("frame_*.png")),
                             ["frame_000001.png", "frame_000002.png"])
            exported = read_pose_csv(out / "export" / "poses.csv")
            self.assertEqual(len(exported), 300)
            truth = {p.frame: p for p in read_pose_csv(images / "poses_gt.csv")}
            self.assertEqual([truth[1], truth[2]], exported[:2])
            before = (images / "frame_000001.png").read_bytes()
            again = run("--texture", "photo_rock", "--trajectory", "rotation", "--limit", "2", "--out", str(out))
            self.assertEqual(again.returncode, 1)
            self.assertIn("already exists", again.stderr)
            self.assertEqual((images / "frame_000001.png").read_bytes(), before)
            # Stored PNGs: the same pixels in a larger file (every byte, plus a filter byte per row).
            stored = run("--texture", "photo_rock", "--trajectory", "rotation", "--limit", "2", "--out", str(out),
                         "--overwrite", "--png-compression", "none", "--embree-isa", "sse2")
            self.assertEqual(stored.returncode, 0, stored.stderr)
            manifest = json.loads((images / "manifest_frames_1-3.json").read_text())
            self.assertEqual(manifest["embree"]["max_isa"], "sse2")
            after = (images / "frame_000001.png").read_bytes()
            self.assertGreaterEqual(len(after), 97 * 512)
            self.assertGreater(len(after), len(before))
            import numpy as np
            from PIL import Image  # noqa: E402 (only this check needs it)
            import io
            # Kernels of another instruction set move hits by their last bits (README, --embree-isa): the same
            # image but for a rare pixel one grey level apart.
            a = np.asarray(Image.open(io.BytesIO(after)), dtype=int)
            b = np.asarray(Image.open(io.BytesIO(before)), dtype=int)
            self.assertEqual(a.shape, b.shape)
            self.assertLessEqual(np.abs(a - b).max(), 1)
            self.assertLess(np.count_nonzero(a != b), 0.001 * a.size)

    def test_each_dataset_its_own_noise_seed(self):
        import numpy as np
        from PIL import Image

        def frame(out):
            return np.asarray(Image.open(out / "images" / "frame_000001.png"))

        with tempfile.TemporaryDirectory() as tmp:
            tmp = pathlib.Path(tmp)
            for name, extra, seed in (("own", (), noise_seed("gaussian", "xy", 1)), ("again", (), None),
                                      ("override", ("--noise-seed", "77"), 77)):
                done = run("--texture", "gaussian", "--trajectory", "xy", "--limit", "1", "--out", str(tmp / name),
                           *extra)
                self.assertEqual(done.returncode, 0, done.stderr)
                for written in ("export", "images"):  # what Blender exported, and what the renderer records
                    recorded = json.loads((tmp / name / written / "sonar.json").read_text())["seed"]
                    self.assertEqual(recorded, seed or noise_seed("gaussian", "xy", 1), written)
            self.assertTrue(np.array_equal(frame(tmp / "own"), frame(tmp / "again")))
            # Rows 0-39 lie beyond the seabed (farther than 4.6 m): Gaussian noise alone, other draws.
            same = frame(tmp / "own")[:40] == frame(tmp / "override")[:40]
            self.assertLess(same.mean(), 0.1)


if __name__ == "__main__":
    unittest.main()
