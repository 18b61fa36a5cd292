"""The add-on inside Blender: registration, presets, trajectories, export, error reports."""
import json
import math
import os
import pathlib
import unittest
import zipfile

import bpy
import numpy as np

import blender_support as support

support.enable_addon()

import blender_addon.api as api  # noqa: E402
from blender_addon.core import poses as pose_maths  # noqa: E402
from blender_addon.blender.trajectory import fcurves  # noqa: E402
from blender_addon.core import sonar_description, trajectory  # noqa: E402

POSITION_TOL = 1e-6   # metres
ANGLE_TOL = 1e-6      # radians


def add_sonar(preset="didson300", **kwargs):
    return api.add_sonar(bpy.context.collection, preset, **kwargs)


def add_ground():
    return api.add_box(bpy.context.collection, "Ground", (4.0, 4.0, 0.1), (0.0, 0.0, -2.0))


def assert_poses_match(test, exported, expected):
    """expected: {frame: (position, quaternion)}"""
    test.assertEqual([p.frame for p in exported], sorted(expected))
    for p in exported:
        position, orientation = expected[p.frame]
        test.assertLess(math.dist(p.position, position), POSITION_TOL, f"frame {p.frame}")
        test.assertLess(pose_maths.quat_angle(p.orientation, orientation), ANGLE_TOL, f"frame {p.frame}")


def leftovers(parent, name):
    return [n for n in os.listdir(parent) if n.startswith(f".{name}.")]


class RegistrationTest(unittest.TestCase):
    def test_unregister_and_register_again_cleanly(self):
        self.assertTrue(hasattr(bpy.types.Object, "sonar"))
        self.assertTrue(hasattr(bpy.types, "SONAR_PT_sonar"))
        support.disable_addon()
        try:
            self.assertFalse(hasattr(bpy.types.Object, "sonar"))
            self.assertFalse(hasattr(bpy.types.Scene, "sonar_export"))
            for name in ("SONAR_PT_sonar", "SONAR_OT_export", "SONAR_PG_sonar", "SONAR_PT_material"):
                self.assertFalse(hasattr(bpy.types, name), name)
            self.assertNotIn("export", dir(bpy.ops.sonar))
            self.assertNotIn(support.ADDON, bpy.context.preferences.addons)
        finally:
            support.enable_addon()
        self.assertTrue(hasattr(bpy.types, "SONAR_OT_export"))
        self.assertIn("export", dir(bpy.ops.sonar))
        self.assertIn(support.ADDON, bpy.context.preferences.addons)


class MockLayout:
    """Stands in for a UILayout: checks that every property and operator a panel draws exists."""

    def __init__(self, test):
        self.test = test

    def prop(self, data, name, **_):
        self.test.assertIn(name, data.bl_rna.properties.keys(), f"{data} has no property {name}")

    def operator(self, idname, **_):
        module, name = idname.split(".")
        self.test.assertIn(name, dir(getattr(bpy.ops, module)), idname)
        return type("Props", (), {})()

    def operator_menu_enum(self, idname, prop, **_):
        self.operator(idname)

    def template_list(self, _ui_list, _id, data, collection, active_data, active, **_):
        self.prop(data, collection)
        self.prop(active_data, active)

    def template_ID(self, data, name, **_):
        self.prop(data, name)

    def __getattr__(self, _name):  # row(), box(), column(), label(), operator_context = ...
        return lambda *args, **kwargs: self


class PanelTest(unittest.TestCase):
    def test_panels_draw_existing_properties_and_operators(self):
        from blender_addon.blender import panels
        support.empty_scene()
        sonar = add_sonar()
        bpy.context.view_layer.objects.active = sonar
        material = api.acoustic_material("m", 0.5)
        scene = bpy.context.scene
        scene.sonar_trajectory.segments.add()
        for texture, scaled in (("perlin", True), ("photo_file", True), ("gaussian", False)):
            scene.sonar_seabed.texture = texture
            scene.sonar_seabed.scale_to_sonar = scaled
            for panel in panels.classes:
                if issubclass(panel, bpy.types.Panel):
                    context = type("Context", (), {"active_object": sonar, "scene": scene, "material": material})()
                    holder = type("Holder", (), {"layout": MockLayout(self)})()
                    panel.draw(holder, context)
        for use_texture in (False, True):
            material.sonar_acoustic.use_texture = use_texture
            panels.SONAR_PT_material.draw(type("H", (), {"layout": MockLayout(self)})(),
                                          type("C", (), {"material": material})())


class SonarObjectTest(unittest.TestCase):
    def setUp(self):
        support.empty_scene()

    def test_every_preset_gives_its_parameters(self):
        for preset, _ in sonar_description.list_presets():
            with self.subTest(preset=preset):
                bpy.ops.sonar.add_sonar(preset=preset)
                obj = bpy.context.active_object
                self.assertTrue(obj.sonar.is_sonar)
                got = sonar_description.flatten(api.description(obj))
                want = sonar_description.flatten(sonar_description.load_preset(preset))
                self.assertEqual(set(got), set(want))
                for key, value in want.items():
                    if isinstance(value, float):
                        self.assertAlmostEqual(got[key], value, delta=1e-6 * max(1.0, abs(value)), msg=key)
                    else:
                        self.assertEqual(got[key], value, key)

    def test_fan_follows_the_parameters(self):
        obj = add_sonar()
        def extent():
            co = np.array([v.co[:] for v in obj.data.vertices])
            return np.linalg.norm(co, axis=1).max(), np.degrees(np.arctan2(co[:, 1], co[:, 0])).max(), co
        r, half_az, co = extent()
        self.assertAlmostEqual(r, 5.0, places=5)
        self.assertAlmostEqual(half_az, 14.5, places=4)
        self.assertTrue((co[:, 0] >= -1e-9).all())   # local +X is the boresight
        obj.sonar.range_max_m = 3.0
        obj.sonar.azimuth_aperture_deg = 60.0
        r, half_az, _ = extent()
        self.assertAlmostEqual(r, 3.0, places=5)
        self.assertAlmostEqual(half_az, 30.0, places=4)
        self.assertEqual(len(obj.data.polygons), 0)

    def test_material_reflectivity_is_base_colour_red(self):
        material = api.acoustic_material("m", 0.37)
        bsdf = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
        self.assertAlmostEqual(bsdf.inputs["Base Color"].default_value[0], 0.37, places=6)
        material.sonar_acoustic.reflectivity = 0.8
        self.assertAlmostEqual(bsdf.inputs["Base Color"].default_value[0], 0.8, places=6)


class TrajectoryTest(unittest.TestCase):
    def setUp(self):
        self.scene = support.empty_scene()
        add_ground()

    def export_poses(self, tmp):
        folder = api.export_dataset(bpy.context, tmp / "export")
        return pose_maths.read_pose_csv(folder / "poses.csv")

    def test_linear_motion_scan_is_the_analytic_interpolation(self):
        sonar = add_sonar()
        start, end = (0.5, -1.25, 1.0), (1.75, 2.125, 0.625)
        rot0, rot1 = (0.0, 0.2, -0.3), (0.1, 0.5, 0.9)
        waypoints = api.motion_scan(bpy.context, sonar, start, end, rot0, rot1, frames=40, first_frame=3)
        self.assertEqual((self.scene.frame_start, self.scene.frame_end), (3, 42))
        with support.temporary_folder() as tmp:
            exported = self.export_poses(tmp)
        expected = {}
        for f in range(3, 43):
            t = (f - 3) / 39
            position = tuple(a + (b - a) * t for a, b in zip(start, end))
            angles = tuple(a + (b - a) * t for a, b in zip(rot0, rot1))
            expected[f] = (position, pose_maths.quat_from_euler_xyz(*angles))
        assert_poses_match(self, exported, expected)
        for p in exported:
            self.assertAlmostEqual(p.time_s, (p.frame - 3) / 24.0, places=12)
        self.assertEqual(len(waypoints), 2)

    def test_paper_trajectory_1_keyframes(self):
        sonar = add_sonar()
        bpy.context.view_layer.objects.active = sonar
        bpy.ops.sonar.paper_trajectory(trajectory="alternating")
        self.assertEqual(self.scene.frame_end - self.scene.frame_start + 1, 950)
        self.scene.frame_set(600)  # end of the third leg: +5 y, +1.2 x, -5 y
        self.assertLess(math.dist(sonar.matrix_world.translation, (1.2, 0.0, 0.0)), POSITION_TOL)

    def test_hand_keyed_bezier_exports_the_evaluated_pose(self):
        sonar = add_sonar()
        sonar.rotation_mode = "XYZ"
        keys = {1: ((0, 0, 1), (0, 0.1, 0)), 9: ((1.5, 0.5, 1.2), (0.2, 0.3, 0.7)), 20: ((2.0, -1.0, 0.8),
                                                                                           (0, 0.1, -0.4))}
        for frame, (loc, rot) in keys.items():
            sonar.location, sonar.rotation_euler = loc, rot
            sonar.keyframe_insert("location", frame=frame)
            sonar.keyframe_insert("rotation_euler", frame=frame)
        curves = {(c.data_path, c.array_index): c for c in fcurves(sonar)}
        self.assertTrue(all(k.interpolation == "BEZIER" for c in curves.values() for k in c.keyframe_points))
        self.scene.frame_start, self.scene.frame_end = 1, 20
        with support.temporary_folder() as tmp:
            exported = self.export_poses(tmp)
        expected = {}
        for f in range(1, 21):
            loc = tuple(curves["location", i].evaluate(f) for i in range(3))
            rot = tuple(curves["rotation_euler", i].evaluate(f) for i in range(3))
            expected[f] = (loc, pose_maths.quat_from_euler_xyz(*rot))
        assert_poses_match(self, exported, expected)
        # Bezier, not linear: frame 5 is off the straight line between the keys.
        mid = tuple((a + b) / 2 for a, b in zip(keys[1][0], keys[9][0]))
        self.assertGreater(math.dist(expected[5][0], mid), 1e-3)

    def test_parented_sonar_exports_its_world_pose(self):
        rig = bpy.data.objects.new("Rig", None)
        bpy.context.collection.objects.link(rig)
        rig.rotation_mode = "XYZ"
        for frame, (loc, yaw) in {1: ((0, 0, 1), 0.0), 11: ((1, 2, 1), 1.0)}.items():
            rig.location, rig.rotation_euler = loc, (0, 0, yaw)
            rig.keyframe_insert("location", frame=frame)
            rig.keyframe_insert("rotation_euler", frame=frame)
        sonar = add_sonar(location=(0.5, 0.0, -0.2), rotation=(0.0, 0.3, 0.0))
        sonar.parent = rig
        self.scene.frame_start, self.scene.frame_end = 1, 11
        curves = {(c.data_path, c.array_index): c for c in fcurves(rig)}
        with support.temporary_folder() as tmp:
            exported = self.export_poses(tmp)
        local_q = pose_maths.quat_from_euler_xyz(0.0, 0.3, 0.0)
        expected = {}
        for f in range(1, 12):
            rig_loc = [curves["location", i].evaluate(f) for i in range(3)]
            rig_q = pose_maths.quat_from_euler_xyz(*(curves["rotation_euler", i].evaluate(f) for i in range(3)))
            offset = pose_maths.quat_rotate(rig_q, (0.5, 0.0, -0.2))
            expected[f] = (tuple(a + b for a, b in zip(rig_loc, offset)), pose_maths.quat_multiply(rig_q, local_q))
        assert_poses_match(self, exported, expected)

    def test_track_to_constraint_points_the_boresight(self):
        target = bpy.data.objects.new("Target", None)
        bpy.context.collection.objects.link(target)
        target.location = (3.0, 1.0, -1.0)
        sonar = add_sonar()
        for frame, loc in {1: (0, 0, 1), 5: (0, -2, 1)}.items():
            sonar.location = loc
            sonar.keyframe_insert("location", frame=frame)
        track = sonar.constraints.new("TRACK_TO")
        track.target, track.track_axis, track.up_axis = target, "TRACK_X", "UP_Z"
        self.scene.frame_start, self.scene.frame_end = 1, 5
        with support.temporary_folder() as tmp:
            exported = self.export_poses(tmp)
        for p in exported:
            boresight = pose_maths.quat_rotate(p.orientation, (1.0, 0.0, 0.0))
            to_target = np.subtract(target.location[:], p.position)
            cos = np.dot(boresight, to_target / np.linalg.norm(to_target))
            self.assertGreater(cos, math.cos(ANGLE_TOL * 10), f"frame {p.frame}")


class ExportTest(unittest.TestCase):
    def setUp(self):
        support.empty_scene()

    def test_only_what_the_sonar_can_hear(self):
        collection = bpy.context.collection
        sonar = add_sonar()
        add_ground()
        api.add_box(collection, "Visible", (0.5, 0.5, 0.5), (2, 0, 0))
        hidden = api.add_box(collection, "Hidden", (0.5, 0.5, 0.5), (2, 1, 0))
        hidden.hide_set(True)
        housing = api.add_box(collection, "Housing", (0.1, 0.1, 0.1), (0, 0, 0))
        housing.parent = sonar
        camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "POINT"))
        collection.objects.link(camera)
        collection.objects.link(light)
        with support.temporary_folder() as tmp:
            folder = api.export_dataset(bpy.context, tmp / "export")
            gltf = json.loads((folder / "scene.gltf").read_text())
            names = sorted(n["name"] for n in gltf["nodes"])
            self.assertEqual(names, ["Ground", "Visible"])
            self.assertNotIn("cameras", gltf)
            self.assertEqual(sorted(os.listdir(folder)), ["poses.csv", "scene.bin", "scene.gltf", "sonar.json"])
            self.assertEqual(sonar_description.load_file(folder / "sonar.json"), api.description(sonar))
            # Y-up: the ground's centre (0, 0, -2) in Blender is (0, -2, 0) in glTF.
            ground = next(n for n in gltf["nodes"] if n["name"] == "Ground")
            np.testing.assert_allclose(ground["translation"], [0.0, -2.0, 0.0], atol=1e-7)
        self.assertTrue(hidden.hide_get())
        self.assertFalse(housing.select_get())

    def test_generated_texture_is_exported_as_the_srgb_codes_of_the_reflectivity(self):
        from PIL import Image
        import textures
        seabed = api.add_seabed(bpy.context.collection, size=(2.0, 1.0), texture="perlin", resolution=48,
                                metres_per_texel=0.01, seed=4, mean=0.3, std=0.1, correlation_length_m=0.05,
                                octaves=2, persistence=0.5)
        add_sonar()
        spec = textures.TextureSpec("perlin", 0.3, 0.1, 0.05, 2, 0.5)
        codes = textures.encode_srgb8(textures.generate(spec, 48, 48, 0.01, 4))
        with support.temporary_folder() as tmp:
            folder = api.export_dataset(bpy.context, tmp / "export")
            gltf = json.loads((folder / "scene.gltf").read_text())
            pbr = gltf["materials"][0]["pbrMetallicRoughness"]
            self.assertIn("baseColorTexture", pbr)
            self.assertEqual(pbr.get("baseColorFactor", [1.0])[0], 1.0)
            png = np.asarray(Image.open(folder / gltf["images"][0]["uri"]))
        np.testing.assert_array_equal(png[:, :, 0], codes)
        self.assertEqual(seabed.dimensions[0], 2.0)

    def test_value_reflectivity_is_the_base_colour_factor(self):
        api.add_box(bpy.context.collection, "Box", (1, 1, 1), (0, 0, 0), reflectivity=0.625)
        add_sonar()
        with support.temporary_folder() as tmp:
            gltf = json.loads((api.export_dataset(bpy.context, tmp / "e") / "scene.gltf").read_text())
        self.assertAlmostEqual(gltf["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"][0], 0.625, places=6)


class SeabedScaleTest(unittest.TestCase):
    """Seabed textures scaled to the sonar's resolution cell where its boresight meets the seabed."""

    def setUp(self):
        support.empty_scene()

    def sonar_1m_up_pitched_20_deg(self):
        sonar = add_sonar(location=(0.5, -0.5, 1.0), rotation=(0.0, math.radians(20.0), 0.3))
        bpy.context.view_layer.update()
        r = 1.0 / math.sin(math.radians(20.0))
        return sonar, r * math.radians(29.0) / 96   # the beam step at the boresight's range

    @staticmethod
    def codes(seabed):
        image = seabed.active_material.node_tree.nodes["Sonar reflectivity"].image
        width, height = image.size
        rgba = np.empty(width * height * 4, np.float32)
        image.pixels.foreach_get(rgba)
        return np.round(rgba.reshape(height, width, 4)[::-1, :, 0] * 255).astype(np.uint8)

    def uv_tile(self, seabed, size):
        u = max(d.uv[0] for d in seabed.data.uv_layers[0].data)
        return size / u   # metres of seabed per texture repeat

    def test_generated_seabed(self):
        import textures
        sonar, beam = self.sonar_1m_up_pitched_20_deg()
        seabed = api.add_seabed(bpy.context.collection, size=(2.0, 2.0), texture="perlin_high", resolution=64,
                                seed=3, sonar=sonar)
        texel = 5.0 / 512   # the range bin, finer than the beam step
        self.assertEqual(seabed["sonar_metres_per_texel"], texel)
        self.assertAlmostEqual(self.uv_tile(seabed, 2.0), 64 * texel, places=6)
        spec = textures.PRESETS["perlin_high"].with_(correlation_length_m=10 * beam)
        np.testing.assert_array_equal(self.codes(seabed), textures.encode_srgb8(textures.generate(spec, 64, 64, texel, 3)))

    def test_photo_seabed(self):
        import textures
        sonar, beam = self.sonar_1m_up_pitched_20_deg()
        seabed = api.add_seabed(bpy.context.collection, size=(2.0, 2.0), texture="photo_gravel", sonar=sonar)
        self.assertAlmostEqual(seabed["sonar_metres_per_texel"], 2 * beam, places=7)  # a float32 pose
        np.testing.assert_array_equal(self.codes(seabed),
                                      textures.encode_srgb8(textures.photos.photo_reflectivity("gravel")))
        self.assertAlmostEqual(self.uv_tile(seabed, 2.0), 76 * 2 * beam, places=5)

    def test_operator_scales_to_the_scene_sonar(self):
        scene = bpy.context.scene
        scene.sonar_seabed.texture, scene.sonar_seabed.resolution = "gaussian", 32
        scene.sonar_seabed.scale_to_sonar = True
        with self.assertRaisesRegex(RuntimeError, "no sonar in the scene"):
            bpy.ops.sonar.add_seabed()
        self.sonar_1m_up_pitched_20_deg()
        self.assertEqual(bpy.ops.sonar.add_seabed(), {"FINISHED"})
        self.assertEqual(bpy.data.objects["Seabed"]["sonar_metres_per_texel"], 5.0 / 512)
        scene.sonar_seabed.scale_to_sonar, scene.sonar_seabed.metres_per_texel = False, 0.02
        self.assertEqual(bpy.ops.sonar.add_seabed(), {"FINISHED"})
        self.assertAlmostEqual(bpy.data.objects["Seabed.001"]["sonar_metres_per_texel"], 0.02, places=6)

    def test_sonar_looking_up_is_an_error(self):
        sonar = add_sonar(location=(0.0, 0.0, 1.0), rotation=(0.0, math.radians(-10.0), 0.0))
        bpy.context.view_layer.update()
        with self.assertRaisesRegex(api.SonarError, "does not meet the seabed"):
            api.add_seabed(bpy.context.collection, texture="gaussian", resolution=8, sonar=sonar)


class ErrorReportTest(unittest.TestCase):
    """Each error reaches the artist as a report (RuntimeError for a script) and leaves no partial export."""

    def setUp(self):
        support.empty_scene()

    def assert_report(self, pattern, call):
        with self.assertRaisesRegex(RuntimeError, pattern):
            call()

    def test_folder_relative_to_an_unsaved_blend(self):
        add_sonar()
        add_ground()
        self.assert_report("save the file first", lambda: bpy.ops.sonar.export(directory="//export"))
        self.assertFalse(os.path.exists("export"))

    def test_no_sonar(self):
        add_ground()
        with support.temporary_folder() as tmp:
            self.assert_report("no sonar in the scene", lambda: bpy.ops.sonar.export(directory=str(tmp / "e")))
            self.assertEqual(os.listdir(tmp), [])

    def test_nothing_to_hear(self):
        add_sonar()
        with support.temporary_folder() as tmp:
            self.assert_report("nothing for the sonar to hear", lambda: bpy.ops.sonar.export(directory=str(tmp / "e")))
            self.assertEqual(os.listdir(tmp), [])

    def test_folder_that_cannot_be_written(self):
        add_sonar()
        add_ground()
        with support.temporary_folder() as tmp:
            (tmp / "file").write_text("x")
            self.assert_report("cannot write", lambda: bpy.ops.sonar.export(directory=str(tmp / "file" / "e")))
            self.assertEqual(os.listdir(tmp), ["file"])

    def test_existing_export_is_kept_unless_overwrite(self):
        add_sonar()
        add_ground()
        with support.temporary_folder() as tmp:
            bpy.ops.sonar.export(directory=str(tmp / "e"))
            before = {p.name: p.read_bytes() for p in (tmp / "e").iterdir()}
            self.assert_report("already exists", lambda: bpy.ops.sonar.export(directory=str(tmp / "e")))
            self.assertEqual({p.name: p.read_bytes() for p in (tmp / "e").iterdir()}, before)
            self.assertEqual(bpy.ops.sonar.export(directory=str(tmp / "e"), overwrite=True), {"FINISHED"})
            self.assertEqual(os.listdir(tmp), ["e"])

    def test_impossible_sonar_description(self):
        sonar = add_sonar()
        add_ground()
        sonar.sonar.range_min_m = 6.0   # above range_max_m = 5
        with support.temporary_folder() as tmp:
            self.assert_report("range_max_m", lambda: bpy.ops.sonar.export(directory=str(tmp / "e")))
            self.assertEqual(os.listdir(tmp), [])

    def test_exporter_failure_leaves_no_partial_export(self):
        add_sonar()
        add_ground()
        from blender_addon.blender import export
        original = export.write_gltf

        def broken(context, path, objects):
            pathlib.Path(path).write_text("{ half")
            raise api.SonarError("the glTF export failed: disk full")
        export.write_gltf = broken
        try:
            with support.temporary_folder() as tmp:
                self.assert_report("disk full", lambda: bpy.ops.sonar.export(directory=str(tmp / "e")))
                self.assertEqual(os.listdir(tmp), [])
        finally:
            export.write_gltf = original

    def test_unreadable_and_missing_photo(self):
        scene = bpy.context.scene
        with support.temporary_folder() as tmp:
            bad = tmp / "bad.png"
            bad.write_bytes(b"\x89PNG this is not an image")
            scene.sonar_seabed.texture = "photo_file"
            scene.sonar_seabed.scale_to_sonar = False
            for path, pattern in ((bad, "cannot read the photo"), (tmp / "none.png", "no such photo")):
                scene.sonar_seabed.photo_path = str(path)
                self.assert_report(pattern, bpy.ops.sonar.add_seabed)
        self.assertEqual(len(bpy.data.objects), 0)
        self.assertEqual(len(bpy.data.images), 0)

    def test_shipped_photos_make_seabeds(self):
        for name in ("mud", "gravel", "rock"):
            obj = api.add_seabed(bpy.context.collection, texture=f"photo_{name}", metres_per_texel=0.01)
            image = obj.active_material.node_tree.nodes["Sonar reflectivity"].image
            self.assertGreater(image.size[0], 32)
            self.assertIsNotNone(image.packed_file)


class InstallableZipTest(unittest.TestCase):
    def test_zip_is_self_contained(self):
        import importlib
        import subprocess
        import sys
        with support.temporary_folder() as tmp:
            subprocess.run(["/usr/bin/python3", str(support.REPO / "blender_addon" / "build_zip.py"),
                            "--out", str(tmp / "sonar_sim.zip")], check=True, capture_output=True)
            with zipfile.ZipFile(tmp / "sonar_sim.zip") as z:
                names = z.namelist()
                z.extractall(tmp / "addons")
            for required in ("sonar_sim/__init__.py", "sonar_sim/blender_manifest.toml",
                             "sonar_sim/presets/didson300.json", "sonar_sim/textures/generators.py",
                             "sonar_sim/textures/photos/mud.png", "sonar_sim/textures/photos/README.md",
                             "sonar_sim/sonarsim/__init__.py", "sonar_sim/sonarsim/sonar_description.schema.json",
                             "sonar_sim/classes.json"):
                self.assertIn(required, names)
            self.assertFalse(any("__pycache__" in n for n in names))
            sys.path.insert(0, str(tmp / "addons"))
            support.disable_addon()
            try:
                sonar_sim = importlib.import_module("sonar_sim")
                sonar_sim.register()
                try:
                    from sonar_sim.core import resources, sonarsim as readers
                    self.assertEqual(resources.preset_dir(), tmp / "addons" / "sonar_sim" / "presets")
                    # The pose CSV and sonar description go through the zip's own copy of sonarsim.
                    self.assertEqual(pathlib.Path(readers.__file__).parent, tmp / "addons" / "sonar_sim" / "sonarsim")
                    support.empty_scene()
                    bpy.ops.sonar.add_sonar(preset="didson300")
                    self.assertEqual(bpy.context.active_object.sonar.beams, 96)
                    bpy.context.scene.sonar_seabed.resolution = 16
                    bpy.context.scene.sonar_seabed.texture = "gaussian"
                    self.assertEqual(bpy.ops.sonar.add_seabed(), {"FINISHED"})
                    # The object library takes its class names from the zip's copy of the class catalogue.
                    from sonar_sim.core.objects import catalogue
                    self.assertEqual(catalogue.catalogue_path(), tmp / "addons" / "sonar_sim" / "classes.json")
                    self.assertEqual(catalogue.catalogue_path().read_bytes(),
                                     (support.REPO / "renderer" / "classes" / "sonar_classes.json").read_bytes())
                    self.assertEqual(bpy.ops.sonar.add_object(kind="barrel"), {"FINISHED"})
                    self.assertEqual(bpy.context.active_object["sonar_class"], "barrel")
                finally:
                    sonar_sim.unregister()
            finally:
                sys.path.remove(str(tmp / "addons"))
                support.enable_addon()
