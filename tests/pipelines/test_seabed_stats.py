"""seabed_stats.py on synthetic images of known statistics (no Blender, no renderer)."""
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

from pipelines import seabed_gallery, seabed_stats  # noqa: E402

SCRIPT = REPO / "pipelines" / "seabed_stats.py"
QUANTISATION = 1.0 / 12.0   # variance that rounding to 8 bits adds (white, for a std well above one level)


def ar1(rng, shape, rho_rows, rho_cols):
    """Stationary Gaussian field of unit variance with covariance rho_rows^|dr| * rho_cols^|dc|."""
    x = rng.standard_normal(shape)
    for axis, rho in ((-2, rho_rows), (-1, rho_cols)):
        x = np.moveaxis(x, axis, 0).copy()
        for k in range(1, x.shape[0]):
            x[k] = rho * x[k - 1] + math.sqrt(1.0 - rho * rho) * x[k]
        x = np.moveaxis(x, 0, axis)
    return x


def expected_after_row_centring(rho_cols, sigma2, columns):
    """(E[std^2], E[rho_beam]) of a row of `columns` values of covariance sigma2 rho^|dc| (plus the 8-bit
    rounding) once the row's mean is taken out: C S C with C = I - 11'/N, ratio of the expectations."""
    lags = np.abs(np.subtract.outer(np.arange(columns), np.arange(columns)))
    cov = sigma2 * rho_cols ** lags + QUANTISATION * np.eye(columns)
    centring = np.eye(columns) - 1.0 / columns
    c = centring @ cov @ centring
    return np.trace(c) / columns, np.trace(c, offset=1) / np.trace(c)


def write_frames(folder, images):
    from PIL import Image
    for n, image in enumerate(images, 1):
        Image.fromarray(np.clip(np.round(image), 0, 255).astype(np.uint8), "L").save(folder / f"frame_{n:06d}.png")


class KnownStatisticsTest(unittest.TestCase):
    ROWS, COLUMNS, FRAMES = 300, 96, 4

    def measure(self, images, rows=None, frames=None):
        with tempfile.TemporaryDirectory() as tmp:
            write_frames(pathlib.Path(tmp), images)
            return seabed_stats.dataset_statistics(tmp, rows=rows or (0, None), frames=frames)

    def test_white_noise(self):
        mean, std = 100.0, 15.0
        rng = np.random.default_rng(1)
        images = mean + std * rng.standard_normal((self.FRAMES, self.ROWS, self.COLUMNS))
        s = self.measure(images)
        n = images.size
        self.assertEqual((s["frames"], s["rows"], s["pixels"]), (self.FRAMES, [0, self.ROWS], n))
        self.assertAlmostEqual(s["mean"], mean, delta=5 * std / math.sqrt(n))
        var, rho_beam = expected_after_row_centring(0.0, std ** 2, self.COLUMNS)
        self.assertAlmostEqual(rho_beam, -1.0 / self.COLUMNS, places=12)   # white noise less its row mean
        self.assertAlmostEqual(s["std"], math.sqrt(var), delta=5 * std / math.sqrt(2 * n))
        self.assertAlmostEqual(s["rho_range"], 0.0, delta=5 / math.sqrt(n))
        self.assertAlmostEqual(s["rho_beam"], rho_beam, delta=5 / math.sqrt(n))
        self.assertEqual(s["saturated"], 0.0)

    def test_ar1_along_range_and_across_beams(self):
        mean, std = 120.0, 20.0
        rng = np.random.default_rng(2)
        for rho_r, rho_c in ((0.8, 0.0), (0.0, 0.6), (0.5, 0.9)):
            with self.subTest(rho_range=rho_r, rho_beam=rho_c):
                images = mean + std * ar1(rng, (self.FRAMES, self.ROWS, self.COLUMNS), rho_r, rho_c)
                s = self.measure(images)
                var, rho_beam = expected_after_row_centring(rho_c, std ** 2, self.COLUMNS)
                # Along range, the row mean (taken across the columns) leaves the lag-1 ratio as it is, but the
                # 8-bit rounding dilutes it.
                rho_range = rho_r * std ** 2 / (std ** 2 + QUANTISATION)
                # Standard errors of lag-1 estimates, the neighbours along the other axis counted as
                # (1 + rho) / (1 - rho) times fewer independent samples.
                n = images.size
                for measured, expected, other in ((s["rho_range"], rho_range, rho_c), (s["rho_beam"], rho_beam, rho_r)):
                    rho = abs(expected)
                    error = math.sqrt((1 - rho ** 2) / n * (1 + other) / (1 - other) * (1 + rho) / (1 - rho))
                    self.assertAlmostEqual(measured, expected, delta=5 * error)
                self.assertAlmostEqual(s["std"] ** 2 / var, 1.0, delta=0.05)
                self.assertAlmostEqual(s["mean"], mean, delta=1.0)

    def test_rows_frames_and_saturation(self):
        images = np.zeros((3, 50, 10))
        images[:, 10:20] = 255.0
        images[:, 20:30] = 200.0
        images[2] = 30.0          # frame 3 left out below
        s = self.measure(images, rows=(10, 30), frames=(1, 3))
        self.assertEqual((s["frames"], s["rows"], s["pixels"]), (2, [10, 30], 2 * 20 * 10))
        self.assertAlmostEqual(s["mean"], (255 + 200) / 2)
        self.assertEqual(s["saturated"], 0.5)
        self.assertEqual(s["std"], 0.0)   # rows are constant: nothing left about the row means
        self.assertTrue(math.isnan(s["rho_range"]))


class BandFromRaysTest(unittest.TestCase):
    SONAR = {"range_bins": 100, "range_min_m": 0.0, "range_max_m": 10.0, "beams": 3, "azimuth_samples": 1,
             "azimuth_aperture_deg": 30.0, "elevation_aperture_deg": 14.0, "rays_per_beam": 6, "seed": 1}

    def rays(self):
        # 6 elevation rays (rows) x 3 beams: the top ray hits an object (surface 9) at 1.0 m in the first beam
        # and nothing in the others; below, the seabed (surface 7) from 6.95 m to 3.05 m, the middle beam's
        # from 6.45 m to 3.55 m.
        ranges = np.zeros((6, 3))
        ranges[1:] = np.array([np.linspace(6.95, 3.05, 5), np.linspace(6.45, 3.55, 5), np.linspace(6.95, 3.05, 5)]).T
        ranges[0, 0] = 1.0
        surface = np.where(ranges > 0, 7.0, 0.0)
        surface[0, 0] = 9.0
        return {"hit": (ranges > 0).astype(float), "range": ranges, "surface_id": surface}

    def test_rows_every_beam_spans(self):
        # bin m = ceil(R / 0.1), row = 100 - m: 6.45 m -> bin 65, row 35; 3.55 m -> bin 36, row 64.
        self.assertEqual(seabed_stats.band_from_rays(self.rays(), self.SONAR, margin=0), (35, 65))
        self.assertEqual(seabed_stats.band_from_rays(self.rays(), self.SONAR, margin=2), (37, 63))

    def test_misses_and_azimuth_samples(self):
        rays = self.rays()
        rays["hit"][:, 1] = 0.0   # the middle beam sees nothing
        with self.assertRaisesRegex(ValueError, "do not see the seabed"):
            seabed_stats.band_from_rays(rays, self.SONAR)
        # Two azimuth samples per beam: beam b owns ray columns 2b and 2b + 1.
        wide = {k: np.repeat(v, 2, axis=1) for k, v in self.rays().items()}
        self.assertEqual(seabed_stats.band_from_rays(wide, {**self.SONAR, "azimuth_samples": 2}, margin=0), (35, 65))

    def test_band_from_an_exr_file(self):
        import OpenImageIO as oiio
        rays = self.rays()
        with tempfile.TemporaryDirectory() as tmp:
            folder = pathlib.Path(tmp)
            # Two parts as the renderer writes them (one display window for both, as OpenEXR needs).
            specs = []
            for name, channels, height in (("rays", ("hit", "range", "surface_id"), 6), ("image", ("final",), 100)):
                spec = oiio.ImageSpec(3, height, len(channels), oiio.FLOAT)
                spec.channelnames = channels
                spec.attribute("name", name)
                spec.full_width, spec.full_height = 3, 100
                specs.append(spec)
            out = oiio.ImageOutput.create(str(folder / "layers_000001.exr"))
            self.assertTrue(out.open(str(folder / "layers_000001.exr"), tuple(specs)), out.geterror())
            out.write_image(np.stack([rays["hit"], rays["range"], rays["surface_id"]], -1).astype(np.float32))
            out.open(str(folder / "layers_000001.exr"), specs[1], "AppendSubimage")
            out.write_image(np.zeros((100, 3, 1), np.float32))
            out.close()
            (folder / "sonar.json").write_text(json.dumps(self.SONAR))
            image = np.full((100, 3), 50.0)
            image[40:60] = 180.0
            write_frames(folder, [image])
            s = seabed_stats.dataset_statistics(folder, margin=5)
            self.assertEqual(s["rows"], [40, 60])
            self.assertEqual(s["mean"], 180.0)
            done = subprocess.run([sys.executable, str(SCRIPT), str(folder), "--margin", "5", "--json"],
                                  capture_output=True, text=True)
            self.assertEqual(done.returncode, 0, done.stderr)
            self.assertEqual(json.loads(done.stdout)["rows"], [40, 60])
            (folder / "layers_000001.exr").unlink()
            done = subprocess.run([sys.executable, str(SCRIPT), str(folder)], capture_output=True, text=True)
            self.assertEqual(done.returncode, 1)
            self.assertIn("render with --exr", done.stderr)


class IdenticalPixelsTest(unittest.TestCase):
    def test_fractions(self):
        a = np.zeros((10, 4))
        b = a.copy()
        b[:5] = 1.0          # the top half differs
        c = a.copy()
        c[:, 0] = 2.0        # a quarter of every row differs
        f = seabed_gallery.identical_fractions([a, b, c], rows=(5, 10))
        self.assertEqual(f[(0, 1)], (0.5, 1.0))
        self.assertEqual(f[(0, 2)], (0.75, 0.75))
        self.assertEqual(f[(1, 2)], (0.375, 0.75))  # the top half differs everywhere, the bottom in column 0
        # Pixels at 255 in both are left out: a and a clamped copy share nothing else.
        clamped = np.full((10, 4), 255.0)
        clamped[0, 0] = 7.0
        self.assertEqual(seabed_gallery.identical_unclamped([clamped, clamped.copy()]), 1 / 40)
        self.assertEqual(seabed_gallery.identical_unclamped([a, b, c]), 0.75)


if __name__ == "__main__":
    unittest.main()
