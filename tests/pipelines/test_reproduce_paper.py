"""reproduce_paper.py's Blender-free parts: per-pair CSV -> RMSE -> Tables I-III, the findings, the geometry."""
import math
import pathlib
import sys
import tempfile
import unittest

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines import reproduce_paper as rp  # noqa: E402
from pipelines.paper_datasets import SEABED_TEXTURES, TRAJECTORIES, range_window  # noqa: E402

HEADER = ("frame_i,frame_j,x_est_m,y_est_m,yaw_est_deg,x_true_m,y_true_m,yaw_true_deg,x_err_mm,y_err_mm,"
          "yaw_err_deg,rotation_confidence,translation_confidence,translation_psr\n")


def pairs_csv(rows):
    """rows: (x_true_m, y_true_m, yaw_true_deg, x_err_mm, y_err_mm, yaw_err_deg); estimates = truth + error."""
    text = HEADER
    for k, (xt, yt, at, xe, ye, ae) in enumerate(rows, 1):
        text += (f"{k},{k + 1},{xt + xe / 1000!r},{yt + ye / 1000!r},{at + ae!r},{xt!r},{yt!r},{at!r},"
                 f"{xe!r},{ye!r},{ae!r},0.5,0.5,10\n")
    return text


def summary(x, y, yaw):
    return {"pairs": 10, "rmse": {"x": x, "y": y, "yaw": yaw}, "bias": {"x": 0, "y": 0, "yaw": 0},
            "step": {"x": 1.0, "y": 2.0, "yaw": 0.0}}


class Files(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = pathlib.Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text):
        path = self.dir / name
        path.write_text(text)
        return path


class RmseFromPairs(Files):
    def test_rmse_bias_and_step_by_hand(self):
        # x errors 3, -4: RMSE sqrt((9 + 16) / 2) = 3.5355339, mean -0.5; y errors 1, 1, ...: RMSE 1, mean 1;
        # yaw errors 0.1, -0.1: RMSE 0.1, mean 0. True steps: x 10 and 20 mm, y +20 and -10 mm (back and forth:
        # mean |y| 15 mm), yaw 0.4 and 0.2 deg.
        path = self.write("pairs.csv", pairs_csv([(0.010, 0.020, 0.4, 3.0, 1.0, 0.1),
                                                  (0.020, -0.010, 0.2, -4.0, 1.0, -0.1)]))
        s = rp.summarise(rp.read_pairs(path))
        self.assertEqual(s["pairs"], 2)
        self.assertAlmostEqual(s["rmse"]["x"], 3.5355339059, places=9)
        self.assertAlmostEqual(s["rmse"]["y"], 1.0, places=12)
        self.assertAlmostEqual(s["rmse"]["yaw"], 0.1, places=12)
        self.assertAlmostEqual(s["bias"]["x"], -0.5, places=12)
        self.assertAlmostEqual(s["bias"]["yaw"], 0.0, places=12)
        self.assertAlmostEqual(s["step"]["x"], 15.0, places=9)   # mm
        self.assertAlmostEqual(s["step"]["y"], 15.0, places=9)
        self.assertAlmostEqual(s["step"]["yaw"], 0.3, places=12)  # deg

    def test_rmse_of_a_constant_and_of_a_sine(self):
        self.assertAlmostEqual(rp.rmse([-2.0] * 7), 2.0, places=12)
        # A sine sampled over whole periods: RMSE = amplitude / sqrt(2).
        self.assertAlmostEqual(rp.rmse([3 * math.sin(2 * math.pi * k / 16) for k in range(64)]), 3 / math.sqrt(2),
                               places=12)

    def test_agrees_with_the_tools_table_or_says_which_field(self):
        path = self.write("pairs.csv", pairs_csv([(0, 0, 0, 3.0, 1.0, 0.1), (0, 0, 0, -4.0, 1.0, -0.1)]))
        s = rp.summarise(rp.read_pairs(path))
        good = self.write("rmse.csv", "dataset,step,pairs,x_trans_mm,y_trans_mm,z_rot_deg\nd,1,2,3.53553391,1,0.1\n")
        rp.check_against_tool(s, good)
        bad = self.write("bad.csv", "dataset,step,pairs,x_trans_mm,y_trans_mm,z_rot_deg\nd,1,2,3.53553391,1.1,0.1\n")
        with self.assertRaisesRegex(rp.PipelineError, r"bad\.csv: field y_trans_mm: 1\.1 but pairs\.csv gives 1$"):
            rp.check_against_tool(s, bad)

    def test_bad_files_name_the_file_and_field(self):
        missing = self.write("a.csv", HEADER.replace(",y_err_mm", "") + "1,2,0,0,0,0,0,0,0,0,0,0,0\n")
        with self.assertRaisesRegex(rp.PipelineError, r"a\.csv: no column y_err_mm$"):
            rp.read_pairs(missing)
        text = pairs_csv([(0, 0, 0, 1.0, 1.0, 0.1), (0, 0, 0, 1.0, 1.0, 0.1)]).splitlines()
        text[2] = text[2].replace(",1.0,1.0,0.1,", ",1.0,abc,0.1,")
        word = self.write("b.csv", "\n".join(text) + "\n")
        with self.assertRaisesRegex(rp.PipelineError, r"b\.csv: line 3, column y_err_mm: 'abc' is not a number$"):
            rp.read_pairs(word)
        nan = self.write("c.csv", pairs_csv([(0, 0, 0, float("nan"), 1.0, 0.1)]))
        with self.assertRaisesRegex(rp.PipelineError, r"c\.csv: line 2, column x_err_mm: 'nan' is not finite$"):
            rp.read_pairs(nan)
        with self.assertRaisesRegex(rp.PipelineError, r"d\.csv: no pairs$"):
            rp.read_pairs(self.write("d.csv", HEADER))
        with self.assertRaisesRegex(rp.PipelineError, r"none\.csv: No such file"):
            rp.read_pairs(self.dir / "none.csv")


class Tables(Files):
    def test_table_from_a_known_pairs_csv(self):
        path = self.write("pairs.csv", pairs_csv([(0.0077, 0.0167, 0.0, 3.0, 1.0, 0.1),
                                                  (0.0077, 0.0167, 0.0, -4.0, 1.0, -0.1)]))
        table = rp.table_markdown("xy", {("gaussian", "xy"): rp.summarise(rp.read_pairs(path))}).splitlines()
        self.assertEqual(table[0], "### Table II: xy translation (trajectory 2)")
        # Our RMSE (3.54 mm, 1.00 mm, 0.100 deg) beside the paper's Gaussian row of Table II.
        self.assertIn("| Gaussian noise | 3.54 | 0.86 | 1.00 | 2.27 | 0.100 | 0.03 |", table)
        self.assertIn("| Photograph 2 (gravel) | — | 4.69 | — | 12.59 | — | 0.10 |", table)
        self.assertEqual(table[-1], "True motion per pair, mean of its absolute value: x 7.70 mm, y 16.70 mm, z-rot 0.0000 deg.")
        rows = [line for line in table if line.startswith("| ") and "Seabed" not in line]
        self.assertEqual([r.split(" | ")[0][2:] for r in rows],
                         ["Gaussian noise", "Perlin high correlation", "Perlin low correlation",
                          "Photograph 1 (mud)", "Photograph 2 (gravel)", "Photograph 3 (rock)"])

    def test_the_papers_numbers(self):
        # A few cells of Tables I-III as printed in the paper.
        self.assertEqual(rp.PAPER_RMSE["alternating"]["photo_gravel"], (4.83, 15.98, 0.05))
        self.assertEqual(rp.PAPER_RMSE["xy"]["perlin_low"], (1.28, 4.29, 0.06))
        self.assertEqual(rp.PAPER_RMSE["rotation"]["gaussian"], (2.88, 10.63, 0.31))
        self.assertEqual({len(t) for t in rp.PAPER_RMSE.values()}, {6})

    def test_results_csv_rows_in_table_order(self):
        s = {("gaussian", "rotation"): summary(1.5, 2.25, 0.125), ("perlin_low", "xy"): summary(1, 2, 0.5)}
        lines = rp.results_csv(s).splitlines()
        self.assertEqual(len(lines), 3)
        self.assertEqual(lines[1], "perlin_low,xy,10,1,2,0.5,0,0,0,1.28,4.29,0.06")
        self.assertEqual(lines[2], "gaussian,rotation,10,1.5,2.25,0.125,0,0,0,2.88,10.63,0.31")


class Findings(unittest.TestCase):
    def test_concordant_pairs(self):
        self.assertEqual(rp.concordant(list("abcd"), list("abcd")), (6, 6))
        self.assertEqual(rp.concordant(list("abcd"), list("dcba")), (0, 6))
        self.assertEqual(rp.concordant(list("abcd"), list("bacd")), (5, 6))  # only (a, b) swapped

    def paper_like(self):
        """Our numbers = the paper's: every finding reproduced."""
        return {(t, j): summary(*rp.PAPER_RMSE[j][t]) for t in SEABED_TEXTURES for j in TRAJECTORIES}

    def test_the_papers_own_numbers_reproduce_every_finding(self):
        rows = rp.findings(self.paper_like())
        self.assertTrue(rows)
        self.assertTrue(all(same for _f, _p, _o, same in rows), rows)
        counts = {f: (p, o) for f, p, o, _s in rows}
        self.assertEqual(counts["y-trans error above x-trans error (datasets)"], ("18 of 18", "18 of 18"))
        self.assertEqual(counts["Table I, y-trans: seabeds from best to worst"][0],
                         "Gaussian noise, Perlin low correlation, Perlin high correlation, Photograph 1, "
                         "Photograph 3, Photograph 2")

    def test_departures_are_counted(self):
        s = self.paper_like()
        s[("photo_rock", "xy")] = summary(5.0, 4.0, 0.09)      # x above y: 17 of 18
        s[("perlin_low", "alternating")] = summary(0.5, 1.0, 0.04)  # better than the Gaussian in Table I
        s[("gaussian", "rotation")] = summary(0.1, 10.63, 0.005)    # no longer worst in x, nor in z-rot
        rows = {f: (p, o, same) for f, p, o, same in rp.findings(s)}
        self.assertEqual(rows["y-trans error above x-trans error (datasets)"], ("18 of 18", "17 of 18", False))
        self.assertEqual(rows["Table I: the Gaussian seabed (independent pixels) registers best (y-trans)"],
                         ("yes", "no: Perlin low correlation", False))
        self.assertEqual(rows["Table III: z-rot error above that of Tables I and II (seabeds)"],
                         ("6 of 6", "5 of 6", False))
        self.assertFalse(rows["Table III, x-trans: the Gaussian seabed is the worst"][2])
        # Table II, x: photo_rock (4.24 -> 5.0 mm) passes photo_gravel (4.69): one pair of 15 out of order.
        self.assertEqual(rows["Table II, x-trans: seabeds from best to worst"][1],
                         "Gaussian noise, Perlin low correlation, Perlin high correlation, Photograph 1, "
                         "Photograph 2, Photograph 3 (14 of 15 pairs of seabeds in the paper's order)")
        self.assertIs(rows["Table II, x-trans: seabeds from best to worst"][2], False)
        md = rp.findings_markdown(rp.findings(s)).splitlines()
        self.assertEqual(md[0], "| finding of the paper | paper | ours | reproduced |")
        self.assertIn("| y-trans error above x-trans error (datasets) | 18 of 18 | 17 of 18 | no |", md)


class Geometry(unittest.TestCase):
    def test_the_seabed_and_the_range_window(self):
        # The fan's lower edge (15 + 7 deg down) meets a seabed 1 m below at 1 / sin(22 deg).
        self.assertAlmostEqual(rp.near_seabed_range(1.0, 15.0, 14.0), 2.669467, places=6)
        self.assertAlmostEqual(rp.near_seabed_range(2.0, 30.0, 0.0), 4.0, places=12)
        low, high = rp.RANGE_WINDOW_M
        self.assertLess(low, rp.near_seabed_range(1.0, 15.0, 14.0))
        self.assertEqual(high, 5.0)
        self.assertEqual(range_window("2.5:5"), (2.5, 5.0))
        for bad in ("5:2.5", "2.5", "a:b", "-1:2"):
            with self.assertRaises(Exception):
                range_window(bad)

    def test_body_yaw_against_rotation_matrices(self):
        # A sonar pitched down by p (about body y) turned by d about the world vertical: frame j's boresight
        # in frame i's axes, from the rotation matrices; its azimuth is the turn about body z.
        def rz(a):
            return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])

        def ry(a):
            return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])

        for d_deg, p_deg in ((120 / 299, 15.0), (10.0, 15.0), (5.0, 60.0), (3.0, 0.0)):
            d, p = np.radians(d_deg), np.radians(p_deg)
            ri = rz(0.3) @ ry(p)          # body -> world at frame i (Blender's XYZ Euler: pitch, then heading)
            rj = rz(0.3 + d) @ ry(p)
            x = ri.T @ rj @ np.array([1.0, 0, 0])
            self.assertAlmostEqual(rp.body_yaw_deg(d_deg, p_deg), np.degrees(np.arctan2(x[1], x[0])), places=10)
        self.assertAlmostEqual(rp.body_yaw_deg(3.0, 0.0), 3.0, places=12)
        self.assertAlmostEqual(rp.body_yaw_deg(3.0, 90.0), 0.0, places=12)
        # Trajectory 3: 0.4013 deg of heading a frame is 0.3877 deg about body z (about d cos p).
        self.assertAlmostEqual(rp.body_yaw_deg(120 / 299, 15.0), 120 / 299 * math.cos(math.radians(15)), places=5)


if __name__ == "__main__":
    unittest.main()
