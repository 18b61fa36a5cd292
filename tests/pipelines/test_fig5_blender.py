"""The Fig. 5 recipe builds the paper's scenario (run inside Blender)."""
import math
import unittest

import bpy
import numpy as np

import blender_addon.api as api  # run_in_blender.py puts the repository on the path
from pipelines import fig5, paper_datasets


def setUpModule():
    api.register()


def tearDownModule():
    api.unregister()


class Fig5SceneTest(unittest.TestCase):
    def build(self, texture="gaussian", trajectory="xy"):
        fig5.empty_scene(bpy)
        for image in list(bpy.data.images):
            bpy.data.images.remove(image)
        return fig5.build_scene(bpy.context, api, texture, trajectory)

    def test_cuboids_form_a_t_inside_four_pairs_of_bars(self):
        self.build()
        cuboids = [o for o in bpy.data.objects if o.name.startswith("Cuboid")]
        bars = [o for o in bpy.data.objects if o.name.startswith("Bar")]
        self.assertEqual(len(cuboids), 4)
        for c in cuboids:
            np.testing.assert_allclose(c.dimensions, (0.5, 0.5, 0.025), atol=1e-6)
            self.assertAlmostEqual(c.location.z, 0.0)  # resting on the seabed
        centres = sorted((round(c.location.x, 6), round(c.location.y, 6)) for c in cuboids)
        # A "T": three in a row across y, the fourth centred against the middle one, all touching.
        self.assertEqual(centres, [(-0.25, 0.0), (0.25, -0.5), (0.25, 0.0), (0.25, 0.5)])
        self.assertEqual(len(bars), 8)
        extent = max(max(abs(c.location.x), abs(c.location.y)) + 0.25 for c in cuboids)
        for b in bars:
            # Each bar lies outside the T on one side of the square enclosure.
            self.assertGreater(max(abs(b.location.x), abs(b.location.y)), extent)
        sides = {(round(b.location.x, 3) > 0, round(b.location.x, 3) < 0, round(b.location.y, 3) > 0,
                  round(b.location.y, 3) < 0) for b in bars}
        self.assertEqual(len(sides), 4)  # a pair on each of the four sides

    def test_sonar_is_the_didson_300(self):
        sonar = self.build()
        d = api.description(sonar)
        self.assertEqual((d["name"], d["beams"], d["range_bins"]), ("DIDSON 300", 96, 512))
        self.assertEqual((d["azimuth_aperture_deg"], d["elevation_aperture_deg"]), (29.0, 14.0))

    def test_the_three_trajectories(self):
        scene = bpy.context.scene
        for trajectory, frames, move, turn in (("alternating", 950, (2.3, 5.0), 0.0), ("xy", 300, (2.3, 5.0), 0.0),
                                               ("rotation", 300, (0.0, 0.0), 120.0)):
            with self.subTest(trajectory=trajectory):
                sonar = self.build("perlin_low", trajectory)
                self.assertEqual(scene.frame_end - scene.frame_start + 1, frames)
                scene.frame_set(scene.frame_start)
                start, yaw0 = sonar.matrix_world.translation.copy(), sonar.matrix_world.to_euler("XYZ").z
                scene.frame_set(scene.frame_end)
                end, yaw1 = sonar.matrix_world.translation, sonar.matrix_world.to_euler("XYZ").z
                self.assertAlmostEqual(end.x - start.x, move[0], places=5)
                self.assertAlmostEqual(end.y - start.y, move[1], places=5)
                self.assertAlmostEqual(math.degrees(yaw1 - yaw0), turn, places=3)

    def test_seabed_at_the_sonar_scale_and_the_dataset_noise_seed(self):
        r = 1.0 / math.sin(math.radians(fig5.SONAR_PITCH_DEG))   # the boresight meets the seabed 2.92 m ahead
        beam = r * math.radians(29.0) / 96
        for texture, texel in (("perlin_low", 5.0 / 512), ("photo_rock", 2 * beam)):
            with self.subTest(texture=texture):
                sonar = self.build(texture, "rotation")
                self.assertAlmostEqual(bpy.data.objects["Seabed"]["sonar_metres_per_texel"], texel, places=7)
                self.assertEqual(sonar.sonar.seed, paper_datasets.noise_seed(texture, "rotation", 1))
        fig5.empty_scene(bpy)
        self.assertEqual(fig5.build_scene(bpy.context, api, "gaussian", "xy", noise_seed=12).sonar.seed, 12)

    def test_every_seabed_texture(self):
        for texture in fig5.SEABED_TEXTURES:
            with self.subTest(texture=texture):
                self.build(texture)
                seabed = bpy.data.objects["Seabed"]
                image = seabed.active_material.node_tree.nodes["Sonar reflectivity"].image
                self.assertGreater(image.size[0], 0)


if __name__ == "__main__":
    unittest.main()
