"""sonarsim's geometry from the README's conventions, and its readers on good and malformed files."""
import json
import math
import pathlib
import sys
import tempfile
import types
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
import sonarsim  # noqa: E402
from sonarsim import torch_adapter  # noqa: E402

SONAR = {"name": "t", "azimuth_aperture_deg": 30.0, "elevation_aperture_deg": 12.0, "beams": 60,
         "rays_per_beam": 4, "azimuth_samples": 1, "range_bins": 100, "range_min_m": 1.0, "range_max_m": 6.0,
         "elevation_scheme": "paper", "seed": 3}


class Geometry(unittest.TestCase):
    g = sonarsim.SonarGeometry(SONAR)

    def test_bins_of_eq2(self):
        g = self.g  # dR = 0.05 m; bin m holds (1 + 0.05 (m - 1), 1 + 0.05 m] and sits on row 100 - m
        self.assertEqual(g.bin_row(1.0), -1)          # Rmin itself is outside
        self.assertEqual(g.bin_row(1.0 + 1e-9), 99)   # the nearest bin is the bottom row
        self.assertEqual(g.bin_row(1.07), 98)
        self.assertEqual(g.bin_row(6.0), 0)           # Rmax is in the farthest bin, the top row
        self.assertEqual(g.bin_row(6.0 + 1e-9), -1)
        np.testing.assert_allclose(g.range_of_row([99, 0]), [1.025, 5.975])
        np.testing.assert_allclose(g.row_of_range(g.range_of_row(np.arange(100.0))), np.arange(100.0))

    def test_beams_port_to_starboard(self):
        g = self.g  # 0.5 deg beams
        np.testing.assert_allclose(np.degrees(g.azimuth_of_col([0, 59])), [14.75, -14.75])
        self.assertEqual(g.beam_col(math.radians(15)), 0)
        self.assertEqual(g.beam_col(math.radians(14.6)), 0)
        self.assertEqual(g.beam_col(math.radians(14.4)), 1)
        self.assertEqual(g.beam_col(math.radians(-15)), 59)
        self.assertEqual(g.beam_col(math.radians(15.1)), -1)
        np.testing.assert_allclose(g.col_of_azimuth(g.azimuth_of_col(np.arange(60.0))), np.arange(60.0), atol=1e-9)

    def test_body_frame(self):
        g = self.g
        # Port (positive azimuth) is +y, up (positive elevation) is +z.
        np.testing.assert_allclose(g.polar_to_body(2.0, math.radians(30), math.radians(-60)),
                                   [2 * 0.5 * math.cos(math.radians(30)), 2 * 0.5 * 0.5, -2 * math.sin(math.radians(60))],
                                   atol=1e-12)
        row, col, phi = np.meshgrid(np.linspace(0, 99, 7), np.linspace(0, 59, 5), [-0.1, 0.0, 0.1])
        r, theta, el = g.body_to_polar(g.pixel_to_body(row, col, phi))
        np.testing.assert_allclose(g.range_of_row(row), r)
        np.testing.assert_allclose(g.azimuth_of_col(col), theta)
        np.testing.assert_allclose(phi, el, atol=1e-12)
        np.testing.assert_allclose(np.stack(g.body_to_pixel(g.pixel_to_body(row, col, phi))), np.stack([row, col]),
                                   atol=1e-9)

    def test_ray_elevations_per_scheme(self):
        E = math.radians(12.0)
        paper = sonarsim.SonarGeometry(SONAR).ray_elevations()[:, 0]
        np.testing.assert_allclose(paper, E / 2 - (np.arange(4) + 0.5) * E / 4)  # midpoints, top first
        foot = sonarsim.SonarGeometry(dict(SONAR, elevation_scheme="footprint")).ray_elevations()[:, 0]
        np.testing.assert_allclose(foot, [E / 2, E / 6, -E / 6, -E / 2])          # the aperture's edges included
        strat = sonarsim.SonarGeometry(dict(SONAR, elevation_scheme="stratified")).ray_elevations()
        edges = E / 2 - np.arange(5) * E / 4
        self.assertTrue(np.all((strat <= edges[:-1, None]) & (strat >= edges[1:, None])))  # one ray per stratum
        self.assertGreater(np.std(strat[0]), 0.05 * E / 4)                                  # jittered per column

    def test_pose(self):
        # A sonar pitched down by t: +t about body y takes the boresight to (cos t, 0, -sin t).
        t = math.radians(30)
        pose = sonarsim.Pose(0, 0.0, (1.0, 2.0, 3.0), (math.cos(t / 2), 0.0, math.sin(t / 2), 0.0))
        np.testing.assert_allclose(pose.body_to_world([1.0, 0.0, 0.0]), [1 + math.cos(t), 2.0, 3 - math.sin(t)])
        # A quarter turn to port (about z) takes the boresight to world +y.
        turn = sonarsim.Pose(0, 0.0, (0.0, 0.0, 0.0), (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)))
        np.testing.assert_allclose(turn.body_to_world([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
        p = np.random.default_rng(1).normal(size=(10, 3))
        np.testing.assert_allclose(pose.world_to_body(pose.body_to_world(p)), p)

    def test_fan(self):
        fan = self.g.fan(200)  # 30 deg: half width 200 sin 15 deg = 51.8 -> 52, width 105
        self.assertEqual(fan.shape, (200, 105))
        self.assertAlmostEqual(fan.pixels_per_metre, 200 / 6.0)
        forward, port = fan.pixel_to_plane(52, 199)  # the centre column's bottom pixel
        self.assertAlmostEqual(forward, 0.5 / fan.pixels_per_metre)
        self.assertAlmostEqual(port, 0.0)
        np.testing.assert_allclose(fan.plane_to_pixel(*fan.pixel_to_plane(3.0, 7.0)), (3.0, 7.0))
        r, theta = fan.pixel_to_polar(0, 199)  # the bottom left corner is to port
        self.assertGreater(theta, 0)
        np.testing.assert_allclose(fan.polar_to_pixel(*fan.pixel_to_polar(10.0, 20.0)), (10.0, 20.0))
        constant = fan.from_polar(np.full((100, 60), 77, np.uint8))
        np.testing.assert_array_equal(constant[fan.mask()], 77)
        np.testing.assert_array_equal(constant[~fan.mask()], 0)
        ramp = fan.from_polar(np.repeat(np.arange(100.0)[:, None], 60, axis=1))  # the row number itself
        y, x = np.nonzero(fan.mask())
        row, _ = self.g.polar_to_pixel(*fan.pixel_to_polar(x, y))
        inner = (row > 0) & (row < 99)
        np.testing.assert_allclose(ramp[y, x][inner], row[inner], atol=1e-4)  # bilinear in range


class Readers(unittest.TestCase):
    def setUp(self):
        self.dir = pathlib.Path(self.enterContext(tempfile.TemporaryDirectory()))

    def write(self, name, text):
        (self.dir / name).write_text(text, encoding="utf-8")
        return self.dir / name

    def expect_error(self, read, name, text, message):
        """read(file) of `text` raises a DatasetError that starts with the file's path and `message`."""
        path = self.write(name, text)
        with self.assertRaises(sonarsim.DatasetError) as e:
            read(path)
        self.assertTrue(str(e.exception).startswith(f"{path}: {message}"), str(e.exception))

    def test_pose_csv_as_the_renderer_reads_it(self):
        path = self.write("p.csv", '\ufeffqx, frame ,time_s,x,y,z,qw,qy,qz,note\r\n'
                                   '0,3,0.5,1,2,3,2,0,0,"a, ""quoted"" note"\r\n'
                                   '0,4,0.6,1,2,3,1.0000000000000004,0,0,\r\n')
        poses = sonarsim.read_pose_csv(path)
        self.assertEqual([p.frame for p in poses], [3, 4])
        self.assertEqual(poses[0].orientation, (1.0, 0.0, 0.0, 0.0))  # normalised
        # Unit to rounding (norm 1 + 2 eps): kept bit for bit, as the renderer keeps it.
        self.assertEqual(poses[1].orientation, (1.0000000000000004, 0.0, 0.0, 0.0))
        self.assertEqual(poses[0].position, (1.0, 2.0, 3.0))

    def test_pose_csv_errors_name_file_line_and_column(self):
        header = "frame,time_s,x,y,z,qw,qx,qy,qz\n"
        for body, message in (("0,0,0,0,0,1,abc,0,0\n", "line 2, column qx: 'abc' is not a number"),
                              ("0,0,0,0,0,0,0,0,0\n", "line 2, column qw: the quaternion has norm 0, too close to zero"),
                              ("1,0,0,0,0,1,0,0,0\n1,0,0,0,0,1,0,0,0\n", "line 3, column frame: frame 1 does not follow"),
                              ("1.5,0,0,0,0,1,0,0,0\n", "line 2, column frame: '1.5' is not an integer"),
                              ("0,0,0,0,nan,1,0,0,0\n", "line 2, column z: 'nan' is not finite"),
                              ("", "no poses")):
            self.expect_error(sonarsim.read_pose_csv, "poses.csv", header + body, message)
        self.expect_error(sonarsim.read_pose_csv, "poses.csv", "frame,time_s,x,y,z,qw,qx,qy\n", "header: no column qz")

    def test_sonar_json_errors_name_the_field(self):
        for change, message in (({"beams": 0}, "field beams: must be >= 1 and <= 65536, got 0"),
                                ({"beams": 2.5}, "field beams: must be an integer, got 2.5"),
                                ({"range_min_m": 7.0}, "field range_max_m: must be > range_min_m (7)"),
                                ({"elevation_scheme": "magic"}, "field elevation_scheme: must be one of paper"),
                                ({"bemas": 3}, "field bemas: unknown field"),
                                ({"beams": 2, "beam_bearings_deg": [-1.0, 1.0]}, "field beam_bearings_deg: unequally spaced")):
            self.expect_error(sonarsim.read_sonar_json, "sonar.json", json.dumps(dict(SONAR, **change)), message)
        self.expect_error(sonarsim.read_sonar_json, "sonar.json", '{"beams": ', "line 1: not JSON")

    def test_sonar_json_limits_are_the_schemas(self):
        """Every numeric field refused just past its bound in the schema the renderer is tested against,
        accepted at it, and the per-frame ray and pixel limits."""
        schema = sonarsim.description.SCHEMA
        checked = 0
        for field in sonarsim.description.FIELDS:
            step = 1 if field.kind == "int" else 1e-3
            bounds = (("minimum", -step, 0, field.minimum), ("maximum", step, 0, field.maximum)) if not field.exclusive \
                else (("exclusiveMinimum", 0, step, field.minimum), ("exclusiveMaximum", 0, -step, field.maximum))
            for key, outside, inside, bound in bounds:
                if bound is None:
                    continue
                base = dict(SONAR, beams=1, rays_per_beam=1, range_min_m=0.0)

                def at(value):
                    data = json.loads(json.dumps(base))
                    node = data
                    for part in field.path[:-1]:
                        node = node.setdefault(part, {})
                    node[field.path[-1]] = value
                    return json.dumps(data)
                self.expect_error(sonarsim.read_sonar_json, "sonar.json", at(bound + outside),
                                  f"field {field.dotted}: must be")
                if field.key != "range_max_m" or bound + inside > 0:
                    self.write("sonar.json", at(bound + inside))
                    sonarsim.read_sonar_json(self.dir / "sonar.json")
                checked += 1
        self.assertGreaterEqual(checked, 12)
        rays = schema["x-max-rays-per-frame"]
        self.write("sonar.json", json.dumps(dict(SONAR, beams=rays // 2 ** 20, rays_per_beam=2 ** 20, range_bins=1)))
        sonarsim.read_sonar_json(self.dir / "sonar.json")
        self.expect_error(sonarsim.read_sonar_json, "sonar.json",
                          json.dumps(dict(SONAR, beams=rays // 2 ** 20 + 1, rays_per_beam=2 ** 20, range_bins=1)),
                          "field rays_per_beam: beams * azimuth_samples * rays_per_beam")
        pixels = schema["x-max-pixels-per-frame"]
        self.expect_error(sonarsim.read_sonar_json, "sonar.json",
                          json.dumps(dict(SONAR, beams=pixels // 4096, rays_per_beam=1, range_bins=4097)),
                          "field range_bins: beams * range_bins")

    def test_dataset_errors(self):
        with self.assertRaisesRegex(sonarsim.DatasetError, "not a folder"):
            sonarsim.Dataset(self.dir / "nothing")
        self.write("sonar.json", json.dumps(SONAR))
        with self.assertRaisesRegex(sonarsim.DatasetError, "no manifest.json"):
            sonarsim.Dataset(self.dir)
        self.write("manifest.json", json.dumps({"frames": [{"frame": 5, "files": ["frame_000005.png"]}]}))
        self.write("poses_gt.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n4,0,0,0,0,1,0,0,0\n")
        with self.assertRaisesRegex(sonarsim.DatasetError, "poses_gt.csv: no pose for frame 5"):
            sonarsim.Dataset(self.dir)
        self.write("poses_gt.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n5,0,0,0,0,1,0,0,0\n")
        with self.assertRaisesRegex(sonarsim.DatasetError, r"render with --ground-truth"):
            sonarsim.Dataset(self.dir, ground_truth=True)
        self.write("manifest.json", json.dumps({"frames": [{"frame": 5, "files": ["layers_000005.exr"]}],
                                                "layers": {"image": {"ground_truth": "elevation"}}}))
        with self.assertRaisesRegex(sonarsim.DatasetError, r"manifest.json: field layers.image.ground_truth"):
            sonarsim.Dataset(self.dir, ground_truth=True)
        self.write("manifest.json", json.dumps({"frames": [{"frame": "5"}]}))
        with self.assertRaisesRegex(sonarsim.DatasetError, r"manifest.json: field frames\[0\]"):
            sonarsim.Dataset(self.dir)


class TorchAdapter(unittest.TestCase):
    def sample(self):
        pose = sonarsim.Pose(7, 0.7, (1.0, 2.0, 3.0), (1.0, 0.0, 0.0, 0.0))
        layers = {"rays": {"range": np.ones((2, 3), np.float32), "surface_id": np.array([[1, 2]], np.uint32)}}
        return sonarsim.Frame(7, 0.7, pose, np.zeros((4, 5), np.uint8), None, layers)

    def test_items_are_tensors(self):
        """With a stand-in for torch (PyTorch is not a dependency): what the adapter hands it."""
        fake = types.SimpleNamespace(from_numpy=lambda a: ("tensor", a),
                                     utils=types.SimpleNamespace(data=types.SimpleNamespace(Dataset=object)))
        item = torch_adapter.item(self.sample(), fake)
        self.assertEqual(item["frame"], 7)
        self.assertEqual(item["polar"][1].shape, (4, 5))
        np.testing.assert_array_equal(item["position"][1], [1.0, 2.0, 3.0])
        self.assertNotIn("fan", item)
        self.assertEqual(item["layers"]["rays"]["surface_id"][1].dtype, np.int64)  # torch has no uint32
        self.assertNotIn("truth", item)
        with_truth = self.sample()
        with_truth.truth = {"object_id": np.array([[3, 0]], np.uint32), "shadow": np.array([[False, True]])}
        item = torch_adapter.item(with_truth, fake)
        self.assertEqual(item["truth"]["object_id"][1].dtype, np.int64)
        np.testing.assert_array_equal(item["truth"]["shadow"][1], [[False, True]])
        sys.modules["torch"] = fake
        try:
            ds = torch_adapter.TorchDataset([self.sample()] * 3, transform=lambda d: d["frame"])
            self.assertEqual(len(ds), 3)
            self.assertEqual(ds[2], 7)
        finally:
            del sys.modules["torch"]

    def test_without_torch_says_what_to_install(self):
        saved = sys.modules.get("torch")
        sys.modules["torch"] = None  # import torch raises ImportError
        try:
            with self.assertRaisesRegex(ImportError, "python3-torch"):
                torch_adapter.TorchDataset([])
        finally:
            if saved is None:
                del sys.modules["torch"]
            else:
                sys.modules["torch"] = saved


if __name__ == "__main__":
    unittest.main()
