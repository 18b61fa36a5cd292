"""sonarsim against sonar-render itself: a seabed and a box rendered with each elevation scheme, and the
package's geometry checked on what the renderer wrote (EXR ray layers, polar and fan images, manifests).

    SONAR_RENDER=build/renderer/sonar-render /usr/bin/python3 -m unittest -v test_renderer_agreement
"""
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
import sonarsim  # noqa: E402
import scenes  # noqa: E402

RENDERER = os.environ.get("SONAR_RENDER")


def render(inputs, out, scheme, *extra):
    command = [RENDERER, "--scene", str(inputs / "scene.gltf"), "--poses", str(inputs / "poses.csv"),
               "--sonar", str(inputs / f"sonar_{scheme}.json"), "--out", str(out), "--no-noise", "-q", *extra]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)}: {done.stderr.strip()}")
    return out


@unittest.skipUnless(RENDERER, "set SONAR_RENDER to the sonar-render executable")
class RendererAgreement(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="sonarsim_")
        root = pathlib.Path(cls.tmp.name)
        inputs = root / "inputs"
        inputs.mkdir()
        scenes.write_scene(inputs)
        scenes.write_poses(inputs)
        cls.runs = {}
        for scheme in sonarsim.sonar.SCHEMES:
            scenes.write_sonar(inputs, scheme)
            cls.runs[scheme] = sonarsim.Dataset(render(inputs, root / scheme, scheme, "--exr", "--fan"),
                                                fan=True, layers=True)
        cls.truths = {scheme: sonarsim.Dataset(render(inputs, root / f"truth_{scheme}", scheme, "--ground-truth"),
                                               ground_truth=True)
                      for scheme in ("paper", "footprint")}
        # One folder written by two runs of a split trajectory.
        split = root / "split"
        render(inputs, split, "paper", "--frames", ":11")
        render(inputs, split, "paper", "--frames", "11:")
        cls.split = sonarsim.Dataset(split)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_reads_the_folder(self):
        ds = self.runs["footprint"]
        self.assertEqual(ds.frames, [10, 11, 12])
        self.assertEqual(len(ds), 3)
        for (frame, time, position, q), f in zip(scenes.poses(), ds):
            self.assertEqual(f.frame, frame)
            self.assertAlmostEqual(f.time_s, time)
            np.testing.assert_allclose(f.pose.position, position)
            np.testing.assert_allclose(f.pose.orientation, q, atol=1e-15)
            self.assertEqual(f.polar.shape, (120, 32))
            self.assertEqual(f.polar.dtype, np.uint8)
            self.assertEqual(set(f.layers), {"rays", "image"})
            rays = f.layers["rays"]
            self.assertTrue({"range", "hit", "reflectivity", "incidence", "normal", "surface_id"} <= set(rays))
            self.assertEqual(rays["range"].shape, (48, 64))
            self.assertEqual(rays["normal"].shape, (48, 64, 3))
            self.assertEqual(rays["surface_id"].dtype, np.uint32)
            self.assertEqual(set(f.layers["image"]), {"intensity", "final"})
            # No noise: the final image is the intensity clamped to [0, 255], and the PNG rounds it half up.
            image = f.layers["image"]
            np.testing.assert_array_equal(image["final"], np.clip(image["intensity"], 0, 255))
            np.testing.assert_array_equal(f.polar, np.floor(image["final"] + np.float32(0.5)))
        self.assertEqual(ds.sonar["beams"], 32)
        self.assertEqual(ds.manifest["program"], "sonar-render")

    def test_surface_ids_name_the_nodes(self):
        ds = self.runs["footprint"]
        self.assertEqual(ds.surface_ids(), {2: "seabed", 3: "box"})  # 1 + node index; node 0 is the root
        seen = set()
        for f in ds:
            rays = f.layers["rays"]
            points = f.pose.body_to_world(ds.geometry.rays_to_body(rays["range"]))
            ids = rays["surface_id"]
            np.testing.assert_array_equal(ids == 0, rays["hit"] == 0)
            seabed, box = ids == 2, ids == 3
            self.assertTrue(np.all(scenes.on_seabed(points[seabed], 2e-5)))
            self.assertTrue(np.all(scenes.on_box(points[box], 2e-5)))
            self.assertFalse(np.any(scenes.on_box(points[seabed], -2e-5)), "no seabed hit inside the box's faces")
            seen |= set(np.unique(ids).tolist())
        self.assertEqual(seen, {2, 3})

    def test_ray_geometry_puts_every_hit_on_the_scene(self):
        """Each scheme's ray elevations and azimuths, the body frame and the pose: the hit at each ray's
        range along the package's direction lies on the seabed or the box."""
        for scheme, ds in self.runs.items():
            for f in ds:
                rays = f.layers["rays"]
                hit = rays["hit"] == 1
                self.assertGreater(hit.sum(), 1000, scheme)
                points = f.pose.body_to_world(ds.geometry.rays_to_body(rays["range"]))[hit]
                tolerance = 2e-5 * ds.geometry.range_max
                self.assertTrue(np.all(scenes.on_seabed(points, tolerance) | scenes.on_box(points, tolerance)), scheme)
                self.assertGreater(np.sum(points[:, 2] > 1e-2), 50, f"{scheme}: the box is seen")

    def test_image_shows_each_echo_where_the_geometry_puts_it(self):
        """Paper scheme: the intensity image is eq. 3 summed at the package's (bin row, beam) of each ray."""
        ds = self.runs["paper"]
        g = ds.geometry
        for f in ds:
            rays = f.layers["rays"]
            theta = np.broadcast_to(g.ray_azimuths()[None, :], rays["range"].shape)
            rows = np.where(rays["hit"] == 1, g.bin_row(rays["range"]), -1)
            cols = g.beam_col(theta)
            np.testing.assert_array_equal(cols[0], np.arange(64) // 2)  # port to starboard, 2 samples a beam
            expected = np.zeros((g.rows, g.cols))
            keep = rows >= 0
            np.add.at(expected, (rows[keep], cols[keep]),
                      255.0 * rays["reflectivity"][keep].astype(np.float64) * rays["incidence"][keep])
            intensity = f.layers["image"]["intensity"]
            np.testing.assert_allclose(intensity, expected, rtol=1e-6, atol=1e-4)
            self.assertGreater(np.count_nonzero(expected), 200)
            # And back: a lit pixel's range and azimuth, at the elevation of a ray that lit it, is that
            # ray's hit to within half a bin and half a beam.
            r, c = rows[keep], cols[keep]
            phi = g.ray_elevations()[keep]
            centre = g.pixel_to_body(r, c, phi)
            hit_points = g.rays_to_body(rays["range"])[keep]
            R, th, ph = g.body_to_polar(hit_points)
            R0, th0, ph0 = g.body_to_polar(centre)
            self.assertLessEqual(np.max(np.abs(R - R0)), g.bin_size / 2 + 1e-6)
            self.assertLessEqual(np.max(np.abs(th - th0)), g.beam_width / 2 + 1e-9)
            np.testing.assert_allclose(ph, ph0, atol=1e-6)

    def test_box_lands_where_the_world_projection_says(self):
        """The box's top-face centre, projected to the polar image through the pose: the image is lit at
        a box echo within a pixel of it, whenever the sonar sees that point."""
        ds = self.runs["paper"]
        g = ds.geometry
        lo, hi = np.array(scenes.BOX_LO), np.array(scenes.BOX_HI)
        front = np.array([lo[0], (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2])  # centre of the face towards the sonar
        for f in ds:
            row, col = g.world_to_pixel(front, f.pose)
            _, _, phi = g.body_to_polar(f.pose.world_to_body(front))
            self.assertLess(abs(phi), g.elevation_aperture / 2, "the face centre is inside the fan")
            i, j = int(round(float(row))), int(round(float(col)))
            window = f.layers["image"]["intensity"][max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
            self.assertGreater(window.max(), 255 * scenes.BOX_REFLECTIVITY * 0.5, f.frame)

    def test_fan_is_the_renderers(self):
        for scheme, ds in self.runs.items():
            fan = ds.fan_geometry()
            for f in ds:
                self.assertEqual(f.fan.shape, fan.shape)
                mine = fan.from_polar(f.polar)
                differ = mine != f.fan
                self.assertLessEqual(np.max(np.abs(mine.astype(int) - f.fan)), 1, scheme)
                self.assertLess(differ.mean(), 1e-3, scheme)
                np.testing.assert_array_equal(f.fan[~fan.mask()], 0)

    def test_fan_pixels_map_to_polar_pixels(self):
        """Fan pixel -> (range, azimuth) -> polar pixel: the fan's value is that polar pixel's, where the
        polar image is locally constant."""
        ds = self.runs["paper"]
        g, fan = ds.geometry, ds.fan_geometry()
        f = ds[1]
        y, x = np.nonzero(fan.mask())
        r, theta = fan.pixel_to_polar(x, y)
        row, col = g.polar_to_pixel(r, theta)
        i, j = np.rint(row).astype(int), np.rint(col).astype(int)
        i, j = np.clip(i, 0, g.rows - 1), np.clip(j, 0, g.cols - 1)
        p = f.polar.astype(int)
        pad = np.pad(p, 1, mode="edge")
        flat = np.all([pad[i + 1 + a, j + 1 + b] == p[i, j] for a in (-1, 0, 1) for b in (-1, 0, 1)], axis=0)
        self.assertGreater(flat.sum(), 1000)
        np.testing.assert_array_equal(f.fan[y[flat], x[flat]], p[i[flat], j[flat]])
        # And the fan's own coordinates: the apex at the bottom centre, Rmax at the top edge.
        self.assertEqual(fan.width % 2, 1)
        np.testing.assert_allclose(fan.plane_to_pixel(0.0, 0.0), ((fan.width - 1) / 2, fan.height - 0.5))
        np.testing.assert_allclose(fan.pixel_to_polar((fan.width - 1) / 2, -0.5), (g.range_max, 0.0))

    def test_ground_truth_agrees_with_the_scene_and_the_image(self):
        """--ground-truth: each lit pixel's echo-weighted point lies in its pixel (range bin and beam), on
        the seabed where the seabed alone lights it, at the pixel's mean elevation; ids name the objects
        and the shadow is dark."""
        for scheme, ds in self.truths.items():
            g = ds.geometry
            self.assertEqual(ds.truth_channels(), ds.manifest["layers"]["image"]["ground_truth"])
            rows, cols = np.mgrid[0:g.rows, 0:g.cols]
            shadows = 0
            for f in ds:
                t, image = f.truth, f.layers
                self.assertIsNone(image)  # layers not asked for
                self.assertEqual(t["point_world"].shape, (g.rows, g.cols, 3))
                self.assertEqual(t["object_id"].dtype, np.uint32)
                intensity = ds.layers(f.frame)["image"]["intensity"]
                lit = t["object_id"] > 0
                np.testing.assert_array_equal(lit, intensity > 0, scheme)
                self.assertEqual(set(np.unique(t["object_id"]).tolist()) - {0}, {2, 3}, scheme)
                self.assertTrue(np.all((t["object_share"][lit] >= 0.5 - 1e-6) & (t["object_share"][lit] <= 1)))
                np.testing.assert_array_equal(t["object_share"][~lit], 0)
                np.testing.assert_allclose(f.pose.body_to_world(t["point_sonar"][lit]), t["point_world"][lit],
                                           atol=1e-4)
                R, theta, phi = g.body_to_polar(t["point_sonar"][lit])
                # The mean of points of one pixel: within the bin (a mean range is no farther than the bin's
                # far edge, and the mean point a little nearer than the mean range), within the beam.
                centre = g.range_of_row(rows[lit])
                spread = t["elevation_spread"][lit]
                self.assertTrue(np.all(np.abs(R - centre) <= g.bin_size / 2 + 1e-4
                                       + R * (spread ** 2 + (g.beam_width / 2) ** 2) / 2), scheme)
                beam = g.azimuth_of_col(cols[lit])
                self.assertLessEqual(np.max(np.abs(theta - beam)), g.beam_width / 2 + 1e-6, scheme)
                # The elevation of the mean point is the mean elevation to within the pixel's spread.
                self.assertTrue(np.all(np.abs(phi - t["elevation"][lit]) <= t["elevation_spread"][lit] + 2e-3),
                                scheme)
                seabed = lit & (t["object_id"] == 2) & (t["object_share"] == 1)
                self.assertGreater(seabed.sum(), 100, scheme)
                self.assertTrue(np.all(scenes.on_seabed(t["point_world"][seabed], 1e-4)), scheme)
                self.assertFalse(np.any(t["shadow"] & lit), scheme)
                shadows += t["shadow"].sum()
            self.assertGreater(shadows, 10, f"{scheme}: the box casts a shadow")

    def test_split_runs_make_one_dataset(self):
        self.assertEqual(self.split.frames, [10, 11, 12])
        self.assertEqual(set(self.split.manifests), {"manifest_frames_-11.json", "manifest_frames_11-.json"})
        for a, b in zip(self.split, self.runs["paper"]):
            np.testing.assert_array_equal(a.polar, b.polar)


if __name__ == "__main__":
    unittest.main()
