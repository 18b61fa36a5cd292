"""image_stats.py on synthetic images of known statistics, and on the real pings (no Blender, no renderer)."""
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import unittest

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from pipelines import image_stats  # noqa: E402
from test_seabed_stats import ar1, write_frames  # noqa: E402

SCRIPT = REPO / "pipelines" / "image_stats.py"
REAL = REPO / "data" / "real_oculus"


class KnownStatisticsTest(unittest.TestCase):
    ROWS, COLUMNS, FRAMES = 200, 128, 3

    def test_correlated_field_by_rows(self):
        # Seabed rows 0-120: mean 120, std 30, lag-1 correlation 0.7 along range and 0.85 across beams, the
        # same in every frame (frozen) but for independent noise of std 10; water rows 150-200: mean 10, std 4.
        rng = np.random.default_rng(3)
        frozen = ar1(rng, (self.ROWS, self.COLUMNS), 0.7, 0.85)
        images = []
        for _ in range(self.FRAMES):
            image = 120.0 + 30.0 * frozen + 10.0 * rng.standard_normal(frozen.shape)
            image[150:] = 10.0 + 4.0 * rng.standard_normal((50, self.COLUMNS))
            images.append(image)
        with tempfile.TemporaryDirectory() as tmp:
            write_frames(pathlib.Path(tmp), images)
            s = image_stats.statistics([tmp], rows={"seabed": (0, 120), "water": (150, None)})
        seabed, water = s["seabed"], s["water"]
        total = 30.0 ** 2 + 10.0 ** 2  # frozen + per-frame variance
        self.assertAlmostEqual(seabed["mean"], 120.0, delta=3.0)
        self.assertAlmostEqual(seabed["std_over_mean"], math.sqrt(total) / 120.0, delta=0.02)
        self.assertAlmostEqual(seabed["rho_range"], 0.7 * 900 / total, delta=0.04)
        self.assertAlmostEqual(seabed["rho_beam"], 0.85 * 900 / total, delta=0.04)
        self.assertAlmostEqual(seabed["rho_frames"], 900 / total, delta=0.03)
        self.assertAlmostEqual(water["std_over_mean"], 0.4, delta=0.03)
        self.assertAlmostEqual(water["rho_range"], 0.0, delta=0.04)
        self.assertAlmostEqual(water["rho_frames"], 0.0, delta=0.04)
        self.assertAlmostEqual(s["contrast"], 12.0, delta=0.5)
        self.assertAlmostEqual(sum(seabed["histogram"]), 1.0, places=9)

    def test_regions_from_rays(self):
        # 3 beams, 4 rays each, 10 bins over 0-10 m: beam 0 hits at 4.5 and 7.5 m (rows 5 and 2), beam 1 at
        # 2.5 m (row 7) on another surface, beam 2 nothing.
        sonar = {"range_bins": 10, "range_min_m": 0.0, "range_max_m": 10.0, "beams": 3}
        rng = np.zeros((4, 3), np.float32)
        rng[0, 0], rng[1, 0], rng[2, 0], rng[0, 1] = 7.5, 4.5, 4.6, 2.5
        ids = np.zeros((4, 3), np.float32)
        ids[0, 1] = 5
        rays = {"range": rng, "hit": (rng > 0).astype(np.float32), "surface_id": ids}
        m = image_stats.regions_from_rays(rays, sonar)
        self.assertEqual(np.argwhere(m["seabed"]).tolist(), [[2, 0], [5, 0]])
        self.assertEqual(m["water"][:, 0].nonzero()[0].tolist(), [6, 7, 8, 9])
        self.assertEqual(m["shadow"][:, 0].nonzero()[0].tolist(), [0, 1, 3, 4])
        self.assertEqual(m["water"][:, 1].nonzero()[0].tolist(), [8, 9])
        self.assertTrue(m["water"][:, 2].all())

    def test_bad_rows_are_reported(self):
        r = subprocess.run([sys.executable, str(SCRIPT), str(REAL / "ping_0.npy"), "--seabed", "600:800"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 1)
        self.assertIn("--seabed 600:800", r.stderr)


class RealPingsTest(unittest.TestCase):
    def test_the_measured_statistics(self):
        # data/real_oculus/README.md: rows 250-450 (nearest first) = image rows 253-453 of 703.
        r = subprocess.run([sys.executable, str(SCRIPT), *(str(REAL / f"ping_{k}.npy") for k in range(3)),
                            "--nearest-first", "--seabed", "253:453", "--water", "523:683", "--json"],
                           capture_output=True, text=True, check=True)
        s = json.loads(r.stdout)
        first = image_stats.statistics([REAL / "ping_0.npy"], rows={"seabed": (253, 453), "water": (523, 683)},
                                       nearest_first=True)
        self.assertAlmostEqual(first["seabed"]["mean"], 113.6, delta=0.05)
        self.assertAlmostEqual(first["seabed"]["std_over_mean"], 0.523, delta=0.0005)
        self.assertAlmostEqual(first["water"]["std_over_mean"], 0.45, delta=0.005)
        self.assertAlmostEqual(first["seabed"]["rho_range"], 0.68, delta=0.005)
        self.assertAlmostEqual(first["seabed"]["rho_beam"], 0.85, delta=0.005)
        self.assertGreater(s["seabed"]["rho_frames"], 0.95)


if __name__ == "__main__":
    unittest.main()
