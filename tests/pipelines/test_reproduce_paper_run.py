"""A tiny reproduction end to end: one dataset, 3 frames (needs Blender, $SONAR_RENDER and $SONAR_REGISTER)."""
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCRIPT = REPO / "pipelines" / "reproduce_paper.py"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)


@unittest.skipUnless(all(os.access(os.environ.get(v, ""), os.X_OK) for v in ("SONAR_RENDER", "SONAR_REGISTER")),
                     "set SONAR_RENDER and SONAR_REGISTER")
class ReproducePaperRun(unittest.TestCase):
    def test_one_dataset_three_frames(self):
        with tempfile.TemporaryDirectory() as tmp:
            work, docs = pathlib.Path(tmp) / "work", pathlib.Path(tmp) / "docs"
            where = ["--textures", "gaussian", "--trajectories", "xy", "--limit", "3", "--work", str(work),
                     "--docs", str(docs)]
            done = run(*where)
            self.assertEqual(done.returncode, 0, done.stderr)
            dataset = work / "gaussian_xy"
            self.assertEqual(sorted(p.name for p in (dataset / "images").glob("frame_*.png")),
                             ["frame_000001.png", "frame_000002.png", "frame_000003.png"])
            with open(dataset / "images" / "sonar.json") as f:
                sonar = f.read()
            self.assertIn('"range_min_m": 2.5', sonar)
            with open(docs / "results.csv", newline="") as f:
                rows = list(csv.DictReader(f))
            self.assertEqual([(r["seabed"], r["trajectory"], r["pairs"]) for r in rows], [("gaussian", "xy", "2")])
            page = (docs / "README.md").read_text()
            row = next(line for line in page.splitlines() if line.startswith("| Gaussian noise |") and "2.27" in line)
            self.assertNotIn("—", row)
            self.assertAlmostEqual(float(row.split(" | ")[1]), float(rows[0]["x_rmse_mm"]), delta=0.006)
            for figure in ("fig7_errors_gaussian_xy.png", "fig9_mosaic_gaussian_xy.png"):
                self.assertEqual((docs / figure).read_bytes()[:8], b"\x89PNG\r\n\x1a\n")
                self.assertIn(f"]({figure})", page)
            self.assertIn("Total:", (docs / "timing.md").read_text())

            again = run(*where)
            self.assertEqual(again.returncode, 1)
            self.assertRegex(again.stderr, r"^reproduce_paper: .*README\.md: exists \(--overwrite to replace it\)\n$")
            # The pages again from the same registrations: the same bytes; timing.md is left alone.
            timing = (docs / "timing.md").read_bytes()
            pages = run(*where, "--reuse", "--overwrite")
            self.assertEqual(pages.returncode, 0, pages.stderr)
            self.assertEqual((docs / "README.md").read_text(), page)
            self.assertEqual((docs / "timing.md").read_bytes(), timing)


if __name__ == "__main__":
    unittest.main()
