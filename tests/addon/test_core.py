"""The add-on's Blender-free modules (core/), with plain Python."""
import json
import math
import os
import pathlib
import sys
import tempfile
import unittest
import zipfile
from unittest import mock

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from blender_addon.core import (SonarError, export_folder, fan, poses, renderer_cli,  # noqa: E402
                                sonar_description, textures_choice, trajectory)


def rot_matrix_xyz(rx, ry, rz):
    """R = Rz Ry Rx, written out, as an independent check of quat_from_euler_xyz."""
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    return [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx]]


class PosesTest(unittest.TestCase):
    def test_euler_quaternion_matches_rotation_matrix(self):
        for angles in [(0.3, -0.7, 1.9), (0.0, math.pi / 2, 0.0), (-2.5, 0.1, -0.4)]:
            q = poses.quat_from_euler_xyz(*angles)
            m = rot_matrix_xyz(*angles)
            for axis in range(3):
                e = [0.0, 0.0, 0.0]
                e[axis] = 1.0
                rotated = poses.quat_rotate(q, e)
                for row in range(3):
                    self.assertAlmostEqual(rotated[row], m[row][axis], places=12)

    def test_quat_angle(self):
        a = poses.quat_from_euler_xyz(0, 0, 0.25)
        b = poses.quat_from_euler_xyz(0, 0, 0.75)
        self.assertAlmostEqual(poses.quat_angle(a, b), 0.5, places=12)
        self.assertAlmostEqual(poses.quat_angle(a, tuple(-c for c in a)), 0.0, places=12)

    def test_csv_round_trip_exact(self):
        rows = [poses.Pose(7, 0.1 + 0.2, (1 / 3, -2.0e-9, 1e6 / 7), poses.canonical((-0.5, 0.5, 0.5, 0.5)))]
        with tempfile.TemporaryDirectory() as tmp:
            path = pathlib.Path(tmp) / "p.csv"
            poses.write_pose_csv(path, rows)
            self.assertEqual(path.read_text().splitlines()[0], "frame,time_s,x,y,z,qw,qx,qy,qz")
            self.assertEqual(poses.read_pose_csv(path), rows)
        self.assertGreaterEqual(rows[0].orientation[0], 0.0)

    def test_non_finite_pose_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            with self.assertRaisesRegex(SonarError, "frame 3"):
                poses.write_pose_csv(pathlib.Path(tmp) / "p.csv",
                                     [poses.Pose(3, 0.0, (math.nan, 0, 0), (1.0, 0.0, 0.0, 0.0))])


class TrajectoryTest(unittest.TestCase):
    def test_linear_scan_equally_spaced(self):
        w = trajectory.linear_scan((0, 0, 1), (2, 4, 1), (0, 0, 0), (0, 0, 1.2), frames=5, first_frame=10)
        self.assertEqual([p.frame for p in w], [10, 14])
        loc, rot = trajectory.interpolate(w, 11)
        self.assertEqual(loc, (0.5, 1.0, 1.0))
        self.assertAlmostEqual(rot[2], 0.3)

    def test_paper_trajectory_1(self):
        w = trajectory.chain_segments((0, 0, 1), (0, 0, 0), trajectory.PAPER_TRAJECTORIES["alternating"])
        self.assertEqual(w[-1].frame - w[0].frame + 1, 950)
        self.assertEqual([p.frame for p in w], [1, 250, 350, 600, 700, 950])
        end = w[-1].location
        self.assertAlmostEqual(end[0], 2.3)
        self.assertAlmostEqual(end[1], 5.0)

    def test_paper_trajectories_2_and_3(self):
        xy = trajectory.chain_segments((0, 0, 1), (0, 0, 0), trajectory.PAPER_TRAJECTORIES["xy"])
        self.assertEqual((xy[-1].frame, xy[-1].location[:2]), (300, (2.3, 5.0)))
        rot = trajectory.chain_segments((0, 0, 1), (0, 0, 0), trajectory.PAPER_TRAJECTORIES["rotation"])
        self.assertEqual(rot[-1].frame, 300)
        self.assertAlmostEqual(math.degrees(rot[-1].rotation[2]), 120.0)

    def test_bad_frame_counts(self):
        with self.assertRaises(SonarError):
            trajectory.linear_scan((0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 0, 0), frames=1)
        with self.assertRaises(SonarError):
            trajectory.chain_segments((0, 0, 0), (0, 0, 0), [trajectory.Segment((1, 0, 0), (0, 0, 0), 0)])


class SonarDescriptionTest(unittest.TestCase):
    def test_every_preset_parses(self):
        presets = sonar_description.list_presets()
        self.assertIn("didson300", [p for p, _ in presets])
        for preset, _ in presets:
            sonar_description.load_preset(preset)

    def test_didson300_is_the_paper_sonar(self):
        d = sonar_description.load_preset("didson300")
        self.assertEqual((d["azimuth_aperture_deg"], d["elevation_aperture_deg"], d["beams"], d["range_bins"]),
                         (29.0, 14.0, 96, 512))

    def test_defaults_fill_missing_fields(self):
        d = sonar_description.parse({"beams": 10, "noise": {"gaussian_std": 3}}, "x.json")
        self.assertEqual(d["beams"], 10)
        self.assertEqual(d["noise"]["gaussian_std"], 3.0)
        self.assertEqual(d["noise"]["rayleigh_mode"], 70.0)
        self.assertEqual(set(d), {f.path[0] for f in sonar_description.FIELDS})

    def test_errors_name_the_field(self):
        cases = [({"beams": 0}, "field beams"), ({"bemas": 3}, "field bemas: unknown"),
                 ({"noise": {"model": "loud"}}, "field noise.model"), ({"range_min_m": 3, "range_max_m": 2},
                                                                     "field range_max_m"),
                 ({"azimuth_aperture_deg": 360}, "field azimuth_aperture_deg"), ({"beams": 2.5}, "integer"),
                 ({"noise": {"rayleigh_offset": 80}}, "field noise.rayleigh_mode"),
                 ({"intensity": {"gamma": 0.05}}, "field intensity.gamma: must be >= 0.1 and <= 1"),
                 ({"noise": {"receiver_noise": -1}}, "field noise.receiver_noise: must be >= 0"),
                 ({"noise": {"beam_width_deg": "wide"}}, "field noise.beam_width_deg"),
                 ({"noise": {"looks": 0.5}}, "field noise.looks: must be >= 1 and <= 64"),
                 ({"propagation": {"absorption_db_per_m": 0.1, "frequency_khz": 300}},
                  "field propagation.frequency_khz: give either"),
                 ({"tvg": {"spreading_db_per_decade": 90}}, "field tvg.spreading_db_per_decade: must be >= 0 and <= 80")]
        for data, message in cases:
            with self.subTest(data=data):
                with self.assertRaisesRegex(SonarError, f"^x.json: .*{message}"):
                    sonar_description.parse(data, "x.json")

    def test_speckle_fields(self):
        d = sonar_description.parse({"intensity": {"gamma": 0.5}, "noise": {"model": "speckle", "receiver_noise": 2,
                                                                           "range_resolution_m": 0.008}}, "x.json")
        self.assertEqual((d["intensity"]["gamma"], d["noise"]["model"], d["noise"]["receiver_noise"],
                          d["noise"]["range_resolution_m"], d["noise"]["beam_width_deg"]), (0.5, "speckle", 2.0, 0.008, 0.0))

    def test_dumps_reads_back(self):
        d = sonar_description.load_preset("didson300")
        self.assertEqual(sonar_description.parse(json.loads(sonar_description.dumps(d)), "again"), d)


class SchemaAgreementTest(unittest.TestCase):
    """The add-on's table of fields is sonarsim's, from the sonar description's schema (which the renderer's parser
    is tested against too), but for what Blender needs: the same fields, defaults and limits, and the per-frame
    limits."""
    schema = json.loads((REPO / "python" / "sonarsim" / "sonar_description.schema.json").read_text())

    def test_fields_defaults_and_limits(self):
        schema_fields = {f.path: f for f in sonar_description.sonarsim.description.FIELDS}
        fields = {f.path: f for f in sonar_description.FIELDS}
        self.assertEqual(set(fields), set(schema_fields))
        for path, f in fields.items():
            if path == ("name",):  # the add-on names a new sonar "Sonar"
                self.assertEqual(f.default, "Sonar")
            elif path == ("seed",):  # Blender's integer properties stop at 2^31 - 1: stricter is fine
                self.assertEqual(f.maximum, 2 ** 31 - 1)
                self.assertLessEqual(f.maximum, schema_fields[path].maximum)
                with self.assertRaisesRegex(SonarError, "field seed"):
                    sonar_description.parse({"seed": 2 ** 31}, "s.json")
            else:
                self.assertEqual(f, schema_fields[path], path)
            self.assertTrue(f.label, path)
        self.assertEqual(sonar_description.MAX_RAYS_PER_FRAME, self.schema["x-max-rays-per-frame"])
        self.assertEqual(sonar_description.MAX_PIXELS_PER_FRAME, self.schema["x-max-pixels-per-frame"])

    def test_per_frame_limits(self):
        limit = self.schema["x-max-rays-per-frame"]
        sonar_description.parse({"beams": limit // 2 ** 20, "rays_per_beam": 2 ** 20}, "s.json")
        with self.assertRaisesRegex(SonarError, "s.json: field rays_per_beam: beams . azimuth_samples"):
            sonar_description.parse({"beams": limit // 2 ** 20 + 1, "rays_per_beam": 2 ** 20}, "s.json")
        with self.assertRaisesRegex(SonarError, "s.json: field range_bins: beams . range_bins"):
            sonar_description.parse({"beams": 65536, "range_bins": 4097, "rays_per_beam": 1}, "s.json")


class FanTest(unittest.TestCase):
    def test_fan_spans_the_field_of_view(self):
        verts, edges = fan.fan_wireframe(30.0, 10.0, 1.0, 4.0, segments=8)
        ranges = [math.dist(v, (0, 0, 0)) for v in verts]
        self.assertAlmostEqual(max(ranges), 4.0, places=9)
        self.assertAlmostEqual(min(ranges), 1.0, places=9)
        azimuths = [math.degrees(math.atan2(v[1], v[0])) for v in verts]
        self.assertAlmostEqual(max(azimuths), 15.0, places=9)   # port (+y) side
        self.assertAlmostEqual(min(azimuths), -15.0, places=9)
        self.assertTrue(all(v[0] > 0 for v in verts))            # ahead, along +x
        self.assertTrue(all(0 <= a < len(verts) and 0 <= b < len(verts) for a, b in edges))


class ExportFolderTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = pathlib.Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_success_renames_into_place(self):
        target = self.root / "out"
        with export_folder.staged_folder(target) as staging:
            (staging / "a.txt").write_text("a")
            self.assertFalse(target.exists())
        self.assertEqual(os.listdir(self.root), ["out"])
        self.assertEqual((target / "a.txt").read_text(), "a")

    def test_failure_leaves_nothing(self):
        with self.assertRaises(RuntimeError):
            with export_folder.staged_folder(self.root / "out") as staging:
                (staging / "a.txt").write_text("half")
                raise RuntimeError("exporter died")
        self.assertEqual(os.listdir(self.root), [])

    def test_refuses_to_overwrite_unless_asked(self):
        target = self.root / "out"
        target.mkdir()
        (target / "old.txt").write_text("old")
        with self.assertRaisesRegex(SonarError, "already exists"):
            with export_folder.staged_folder(target):
                self.fail("must not start")
        with export_folder.staged_folder(target, overwrite=True) as staging:
            (staging / "new.txt").write_text("new")
        self.assertEqual(sorted(os.listdir(self.root)), ["out"])
        self.assertEqual(os.listdir(target), ["new.txt"])

    def test_unwritable_place(self):
        blocker = self.root / "file"
        blocker.write_text("not a folder")
        with self.assertRaisesRegex(SonarError, "cannot write"):
            with export_folder.staged_folder(blocker / "out"):
                self.fail("must not start")
        with self.assertRaisesRegex(SonarError, "not a folder"):
            with export_folder.staged_folder(blocker, overwrite=True):
                self.fail("must not start")


class RendererCliTest(unittest.TestCase):
    def fake_renderer(self, folder, script):
        path = pathlib.Path(folder) / "sonar-render"
        path.write_text("#!/bin/sh\n" + script)
        path.chmod(0o755)
        return str(path)

    def test_arguments_and_failure_message(self):
        with tempfile.TemporaryDirectory() as tmp:
            ok = self.fake_renderer(tmp, 'echo "$@"\n')
            self.assertEqual(renderer_cli.find_sonar_render(ok), ok)
            self.assertEqual(renderer_cli.render(ok, "in", "out", frames=(3, 4), extra_args=["--quiet"]).split(),
                             ["--input", "in", "--out", "out", "--quiet", "--frames", "3:4"])
            bad = self.fake_renderer(tmp, 'echo "progress" >&2; echo "scene.gltf: accessor 3: too short" >&2; exit 2\n')
            with self.assertRaisesRegex(SonarError, "^sonar-render failed: scene.gltf: accessor 3: too short$"):
                renderer_cli.render(bad, "in", "out")
        self.assertNotEqual(renderer_cli.find_sonar_render("/nonexistent/sonar-render"), "/nonexistent/sonar-render")

    def test_installed_renderer_comes_first(self):
        with tempfile.TemporaryDirectory() as tmp:
            (pathlib.Path(tmp) / "a").mkdir()
            installed = self.fake_renderer(pathlib.Path(tmp) / "a", "")
            preferred = self.fake_renderer(tmp, "")
            self.assertEqual(renderer_cli.find_sonar_render(preferred, installed=installed), installed)
            # An installed path that is gone: the preference, then $SONAR_RENDER.
            self.assertEqual(renderer_cli.find_sonar_render(preferred, installed="/nonexistent/x"), preferred)
            with mock.patch.dict(os.environ, {"SONAR_RENDER": preferred}):
                self.assertEqual(renderer_cli.find_sonar_render("", installed=""), preferred)
        # Run from the repository there is no installed.json.
        self.assertEqual(renderer_cli.installed_sonar_render(), "")


class SeabedScaleTest(unittest.TestCase):
    """The add-on's texture scale: the sonar's resolution cell where its boresight meets the seabed."""

    def test_boresight_meets_the_seabed(self):
        pitch = math.radians(20.0)
        boresight = (math.cos(pitch), 0.0, -math.sin(pitch))
        self.assertAlmostEqual(textures_choice.boresight_seabed_range((3.0, -1.0, 1.0), boresight), 1 / math.sin(pitch))
        # The direction's length does not matter.
        self.assertAlmostEqual(textures_choice.boresight_seabed_range((0, 0, 2.0), (0.0, 0.0, -5.0)), 2.0)
        for position, direction in (((0, 0, 1.0), (1.0, 0.0, 0.0)), ((0, 0, 1.0), (1.0, 0.0, 0.1)),
                                    ((0, 0, -1.0), (1.0, 0.0, -1.0))):
            with self.assertRaisesRegex(SonarError, "does not meet the seabed"):
                textures_choice.boresight_seabed_range(position, direction)

    def test_texel_sizes_follow_the_rule(self):
        didson = sonar_description.load_preset("didson300")
        scale = textures_choice.SeabedScale.at_pose(didson, (0.0, 0.0, 1.5), (1.0, 0.0, -1.0))  # 45 deg down
        r = 1.5 * math.sqrt(2.0)
        beam = r * math.radians(29.0) / 96
        self.assertAlmostEqual(scale.range_m, r)
        self.assertEqual(scale.metres_per_texel("gaussian"), 5.0 / 512)   # the 9.8 mm bin
        self.assertAlmostEqual(scale.metres_per_texel("photo_mud"), 2 * beam)  # two beam widths per pixel
        self.assertAlmostEqual(scale.spec("perlin_high").correlation_length_m, 10 * beam)
        spec = textures_choice.texture_spec("perlin_low", 0.3, 0.1, scale=scale)
        self.assertEqual((spec.mean, spec.std), (0.3, 0.1))
        self.assertAlmostEqual(spec.correlation_length_m, 2 * beam)
        self.assertEqual(textures_choice.default_metres_per_texel("gaussian"), 0.01)
        with self.assertRaisesRegex(SonarError, "beams"):
            textures_choice.SeabedScale({**didson, "beams": "x"}, 3.0)


class ZipTest(unittest.TestCase):
    def test_same_sources_same_zip(self):
        import subprocess
        with tempfile.TemporaryDirectory() as tmp:
            digests = []
            for name in ("a.zip", "b.zip"):
                subprocess.run([sys.executable, str(REPO / "blender_addon" / "build_zip.py"), "--out",
                                str(pathlib.Path(tmp) / name)], check=True, capture_output=True)
                digests.append((pathlib.Path(tmp) / name).read_bytes())
                with zipfile.ZipFile(pathlib.Path(tmp) / name) as z:
                    self.assertNotIn("sonar_sim/installed.json", z.namelist())
                # Readable by everyone, like any installed file (not mkstemp's 0600).
                self.assertEqual((pathlib.Path(tmp) / name).stat().st_mode & 0o777, 0o644)
        self.assertEqual(digests[0], digests[1])

    def test_zip_records_the_installed_renderer(self):
        import subprocess
        with tempfile.TemporaryDirectory() as tmp:
            out = pathlib.Path(tmp) / "a.zip"
            subprocess.run([sys.executable, str(REPO / "blender_addon" / "build_zip.py"), "--out", str(out),
                            "--renderer", "/opt/x/bin/sonar-render"], check=True, capture_output=True)
            with zipfile.ZipFile(out) as z:
                self.assertEqual(json.loads(z.read("sonar_sim/installed.json")), {"sonar_render": "/opt/x/bin/sonar-render"})


if __name__ == "__main__":
    unittest.main()
