"""The object library inside Blender: the Add > Sonar Object menu and operator, api.add_object, burial and
tilt, the per-object sonar class and its way into the glTF node's extras."""
import json
import unittest

import bmesh
import bpy
import numpy as np

import blender_support as support

support.enable_addon()

import blender_addon.api as api  # noqa: E402
from blender_addon.blender import export, objects  # noqa: E402
from blender_addon.core import objects as library  # noqa: E402

Z_TOL = 1e-5  # metres: the object's world vertices are single-precision floats of a metre-sized object


def closed_problems(obj):
    """Why the object's mesh is not closed and consistently oriented ([] when it is), by bmesh's own tests."""
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    try:
        problems = [f"edge {e.index}: not manifold" for e in bm.edges if not e.is_manifold]
        problems += [f"edge {e.index}: its faces disagree on the orientation" for e in bm.edges
                     if e.is_manifold and not e.is_contiguous]
        return problems[:5]
    finally:
        bm.free()


def world_z(obj):
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    m = np.array(obj.matrix_basis)  # no parent; matrix_world waits for a depsgraph update
    return co @ m[2, :3] + m[2, 3]


def rotation(rx, ry, rz):
    """Rz Ry Rx, written out here (Blender's XYZ Euler)."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def reflectivity(obj):
    return obj.active_material.sonar_acoustic.reflectivity


class RegistrationTest(unittest.TestCase):
    def test_menu_operator_and_property_come_and_go_with_the_addon(self):
        self.assertIn("add_object", dir(bpy.ops.sonar))
        self.assertTrue(hasattr(bpy.types.Object, "sonar_object_class"))
        self.assertIn(objects.menu_add, bpy.types.VIEW3D_MT_add.draw._draw_funcs)
        support.disable_addon()
        try:
            self.assertNotIn("add_object", dir(bpy.ops.sonar))
            self.assertFalse(hasattr(bpy.types.Object, "sonar_object_class"))
            self.assertFalse(hasattr(bpy.types, "VIEW3D_MT_sonar_object_add"))
            self.assertFalse(hasattr(bpy.types, "SONAR_PT_object_class"))
            self.assertNotIn(objects.menu_add, bpy.types.VIEW3D_MT_add.draw._draw_funcs)
        finally:
            support.enable_addon()
        self.assertIn("add_object", dir(bpy.ops.sonar))


class RecordingLayout:
    """Stands in for a UILayout: records the operators a menu offers and the properties a panel shows."""

    def __init__(self):
        self.operators, self.props = [], []

    def operator(self, idname, **kwargs):
        record = type("Props", (), {})()
        self.operators.append((idname, kwargs.get("text"), record))
        return record

    def prop(self, data, name, **_):
        if name not in data.bl_rna.properties.keys():
            raise AssertionError(f"{data} has no property {name}")
        self.props.append(name)

    def __getattr__(self, _name):
        return lambda *args, **kwargs: self


class MenuAndPanelTest(unittest.TestCase):
    def test_the_add_menu_offers_every_kind(self):
        layout = RecordingLayout()
        objects.VIEW3D_MT_sonar_object_add.draw(type("Menu", (), {"layout": layout})(), bpy.context)
        self.assertEqual({idname for idname, _, _ in layout.operators}, {"sonar.add_object"})
        self.assertEqual([record.kind for _, _, record in layout.operators], list(library.KINDS))
        self.assertEqual([text for _, text, _ in layout.operators], [k.label for k in library.KINDS.values()])

    def test_the_class_panel_shows_the_class_of_mesh_objects_only(self):
        support.empty_scene()
        box = api.add_box(bpy.context.collection, "Box", (1, 1, 1), (0, 0, 0))
        sonar = api.add_sonar(bpy.context.collection, "didson300")
        panel = objects.SONAR_PT_object_class
        self.assertTrue(panel.poll(type("C", (), {"object": box})()))
        self.assertFalse(panel.poll(type("C", (), {"object": sonar})()))
        layout = RecordingLayout()
        panel.draw(type("P", (), {"layout": layout})(), type("C", (), {"object": box})())
        self.assertEqual(layout.props, ["sonar_object_class"])

    def test_the_redo_panel_shows_the_chosen_kinds_parameters(self):
        rna = bpy.ops.sonar.add_object.get_rna_type()
        for kind in library.KINDS.values():
            layout = RecordingLayout()
            holder = type("Op", (), {"layout": layout, "bl_rna": rna, "kind": kind.name, "kind_reflectivity": True})()
            objects.SONAR_OT_add_object.draw(holder, bpy.context)
            shown = [p for p in layout.props if "__" in p]
            self.assertEqual(shown, [f"{kind.name}__{p}" for p in kind.params], kind.name)


class AddObjectTest(unittest.TestCase):
    def setUp(self):
        support.empty_scene()

    def check_object(self, obj, kind, seed=0, **params):
        core = library.generate(kind, seed, **params)
        self.assertEqual(len(obj.data.vertices), len(core.vertices), kind)
        self.assertEqual(len(obj.data.polygons), len(core.faces), kind)
        self.assertEqual(closed_problems(obj), [], kind)
        co = np.empty(len(obj.data.vertices) * 3)
        obj.data.vertices.foreach_get("co", co)  # the core's vertices, in order, to single precision
        np.testing.assert_allclose(co.reshape(-1, 3), np.array(core.vertices), rtol=0, atol=1e-6, err_msg=kind)
        self.assertEqual(obj["sonar_class"], library.KINDS[kind].name)
        self.assertEqual(obj.sonar_object_class, library.KINDS[kind].name)
        self.assertAlmostEqual(reflectivity(obj), library.KINDS[kind].reflectivity, places=6)
        # Resting on the seabed: lowest point at z = 0, the height the core mesh's.
        z = world_z(obj)
        self.assertAlmostEqual(z.min(), 0.0, delta=Z_TOL, msg=kind)
        self.assertAlmostEqual(z.max(), max(v[2] for v in core.vertices), delta=Z_TOL, msg=kind)

    def test_every_kind_through_the_api(self):
        for kind in library.KINDS:
            with self.subTest(kind=kind):
                obj = api.add_object(bpy.context.collection, kind, location=(1.0, 2.0, 0.0))
                self.check_object(obj, kind)
                self.assertEqual(tuple(obj.location[:2]), (1.0, 2.0))

    def test_every_kind_through_the_operator(self):
        for kind in library.KINDS:
            with self.subTest(kind=kind):
                self.assertEqual(bpy.ops.sonar.add_object(kind=kind, seed=3), {"FINISHED"})
                obj = bpy.context.active_object
                self.check_object(obj, kind, seed=3)
                self.assertTrue(obj.select_get())

    def test_operator_parameters_reach_the_generator(self):
        bpy.ops.sonar.add_object(kind="barrel", barrel__height=1.25, barrel__hoops=3, kind_reflectivity=False,
                                 reflectivity=0.4, sonar_class="background")
        obj = bpy.context.active_object
        core = library.generate("barrel", 0, height=1.25, hoops=3)
        self.assertEqual(len(obj.data.polygons), len(core.faces))
        self.assertAlmostEqual(world_z(obj).max(), 1.25, delta=Z_TOL)  # the drum's height along its axis
        self.assertAlmostEqual(reflectivity(obj), 0.4, places=6)
        self.assertNotIn("sonar_class", obj)
        self.assertEqual(obj.sonar_object_class, "background")

    def test_burial_sinks_its_share_of_the_turned_height(self):
        tilt, heading, burial = (0.2, -0.15), 0.7, 0.3
        for kind in library.KINDS:
            with self.subTest(kind=kind):
                obj = api.add_object(bpy.context.collection, kind, location=(0.5, -1.0, 0.25), rotation_z=heading,
                                     tilt=tilt, burial=burial)
                core = np.array(library.generate(kind).vertices)
                turned = core @ rotation(tilt[0], tilt[1], heading).T
                height = turned[:, 2].max() - turned[:, 2].min()
                z = world_z(obj)
                self.assertAlmostEqual(z.min(), 0.25 - burial * height, delta=Z_TOL)
                self.assertAlmostEqual(z.max(), 0.25 + (1.0 - burial) * height, delta=Z_TOL)
                self.assertEqual(tuple(round(a, 6) for a in obj.rotation_euler), (0.2, -0.15, 0.7))

    def test_parameters_class_and_reflectivity(self):
        obj = api.add_object(bpy.context.collection, "tyre", seed=2, reflectivity=0.25, name="Old tyre",
                             outer_diameter=0.7, sonar_class="rock")
        self.check_object_counts(obj, "tyre", 2, outer_diameter=0.7)
        self.assertEqual(obj.name, "Old tyre")
        self.assertAlmostEqual(reflectivity(obj), 0.25, places=6)
        self.assertEqual(obj["sonar_class"], "rock")
        unclassed = api.add_object(bpy.context.collection, "tyre", sonar_class=None)
        self.assertNotIn("sonar_class", unclassed)

    def check_object_counts(self, obj, kind, seed, **params):
        core = library.generate(kind, seed, **params)
        self.assertEqual((len(obj.data.vertices), len(obj.data.polygons)), (len(core.vertices), len(core.faces)))

    def test_bad_input_is_a_sonar_error_and_adds_nothing(self):
        cases = [(("barel",), {}), (("barrel",), {"diameter": -1.0}), (("barrel",), {"colour": 1}),
                 (("barrel",), {"burial": 1.5}), (("barrel",), {"reflectivity": 2.0}),
                 (("barrel",), {"sonar_class": "barel"}), (("barrel",), {"tilt": (0.1,)})]
        for args, kwargs in cases:
            with self.subTest(args=args, kwargs=kwargs):
                with self.assertRaises(api.SonarError) as caught:
                    api.add_object(bpy.context.collection, *args, **kwargs)
                self.assertEqual(len(str(caught.exception).splitlines()), 1)
                self.assertEqual((len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)), (0, 0, 0))
        self.assertIn("barel", str(self.raised(lambda: api.add_object(bpy.context.collection, "barel"))))

    def raised(self, call):
        with self.assertRaises(api.SonarError) as caught:
            call()
        return caught.exception

    def test_operator_reports_bad_parameters(self):
        with self.assertRaises(RuntimeError) as caught:  # bpy.ops turns the ERROR report into RuntimeError
            bpy.ops.sonar.add_object(kind="barrel", barrel__hoops=8, barrel__hoop_width=0.3)
        self.assertIn("hoop_width", str(caught.exception))
        self.assertEqual(len(bpy.data.objects), 0)


class ClassPropertyTest(unittest.TestCase):
    def setUp(self):
        support.empty_scene()

    def test_any_mesh_object_takes_a_catalogue_class(self):
        box = api.add_box(bpy.context.collection, "Box", (1, 1, 1), (0, 0, 0))
        self.assertNotIn("sonar_class", box)
        self.assertEqual(box.sonar_object_class, "background")
        box.sonar_object_class = "concrete_block"  # the panel's menu
        self.assertEqual(box["sonar_class"], "concrete_block")
        api.set_class(box, "wreck")
        self.assertEqual(box.sonar_object_class, "wreck")
        api.set_class(box, "background")
        self.assertNotIn("sonar_class", box)
        api.set_class(box, "box")
        api.set_class(box, None)
        self.assertNotIn("sonar_class", box)
        self.assertEqual([item.identifier for item in bpy.types.Object.bl_rna.properties["sonar_object_class"]
                          .enum_items], ["background", *library.catalogue.class_names()])

    def test_set_class_refuses_unknown_names_and_non_meshes(self):
        box = api.add_box(bpy.context.collection, "Box", (1, 1, 1), (0, 0, 0))
        with self.assertRaises(api.SonarError) as caught:
            api.set_class(box, "barel")
        self.assertIn("'Box'", str(caught.exception))
        self.assertIn("barrel", str(caught.exception))  # lists the catalogue
        empty = bpy.data.objects.new("Empty", None)
        with self.assertRaises(api.SonarError):
            api.set_class(empty, "barrel")
        bpy.data.objects.remove(empty)

    def test_the_box_kind_is_add_boxs_cuboid(self):
        size = (0.7, 0.45, 0.3)
        box = api.add_box(bpy.context.collection, "Cuboid", size, (0, 0, 0))
        kind = api.add_object(bpy.context.collection, "box", width=size[0], depth=size[1], height=size[2])
        corners = [sorted(tuple(round(c, 6) for c in v.co) for v in o.data.vertices) for o in (box, kind)]
        self.assertEqual(corners[0], corners[1])
        self.assertEqual((len(kind.data.polygons), kind["sonar_class"]), (6, "box"))
        self.assertAlmostEqual(reflectivity(kind), reflectivity(box), places=6)

    def test_add_box_keeps_working_and_takes_a_class(self):
        plain = api.add_box(bpy.context.collection, "Plain", (0.5, 0.5, 0.025), (0, 0, 0), reflectivity=0.9)
        self.assertNotIn("sonar_class", plain)
        self.assertEqual(len(plain.data.polygons), 6)
        classed = api.add_box(bpy.context.collection, "Classed", (0.5, 0.5, 0.025), (1, 0, 0), sonar_class="box")
        self.assertEqual(classed["sonar_class"], "box")
        with self.assertRaises(api.SonarError):
            api.add_box(bpy.context.collection, "Bad", (1, 1, 1), (0, 0, 0), sonar_class="boxx")
        self.assertNotIn("Bad", bpy.data.objects)
        self.assertNotIn("Bad", bpy.data.meshes)


class ExportTest(unittest.TestCase):
    """Only classed objects' nodes carry extras, and only sonar_class."""

    def setUp(self):
        support.empty_scene()
        collection = bpy.context.collection
        api.add_sonar(collection, "didson300", location=(-3, 0, 1), rotation=(0, 0.3, 0))
        api.add_seabed(collection, size=(8, 8), resolution=16, seed=1)  # textured: its material holds an image
        self.barrel = api.add_object(collection, "barrel", location=(0, 0, 0))
        self.rock = api.add_object(collection, "rock", location=(1, 1, 0), sonar_class=None)
        self.box = api.add_box(collection, "Box", (0.5, 0.5, 0.5), (1, -1, 0), sonar_class="box")
        self.plain = api.add_box(collection, "Plain", (0.5, 0.5, 0.5), (-1, -1, 0))
        self.plain["my_note"] = "an artist's own custom property"

    def export(self, folder):
        api.export_dataset(bpy.context, folder)
        text = (folder / "scene.gltf").read_text()
        return text, json.loads(text)

    def test_extras_on_exactly_the_classed_nodes(self):
        with support.temporary_folder() as tmp:
            _, gltf = self.export(tmp / "classed")
        extras = {n["name"]: n["extras"] for n in gltf["nodes"] if "extras" in n}
        self.assertEqual(extras, {"barrel": {"sonar_class": "barrel"}, "Box": {"sonar_class": "box"}})
        self.assertEqual({n["name"] for n in gltf["nodes"]}, {"Seabed", "barrel", "rock", "Box", "Plain"})

        def extras_anywhere(item, where):
            if isinstance(item, dict):
                for key, value in item.items():
                    if key == "extras" and not where.startswith("nodes"):
                        yield where
                    yield from extras_anywhere(value, f"{where}.{key}" if where else key)
            elif isinstance(item, list):
                for i, value in enumerate(item):
                    yield from extras_anywhere(value, f"{where}[{i}]")
        self.assertEqual(list(extras_anywhere(gltf, "")), [])  # no scene, material or mesh extras

    def test_without_classes_the_export_is_the_exporters_and_with_them_only_the_extras_differ(self):
        with support.temporary_folder() as tmp:
            classed_text, classed = self.export(tmp / "classed")
            for obj in (self.barrel, self.box):
                api.set_class(obj, None)
            plain_text, plain = self.export(tmp / "plain")
        self.assertFalse(any("extras" in n for n in plain["nodes"]))
        for node in classed["nodes"]:
            node.pop("extras", None)
        self.assertEqual(classed, plain)
        # The classes are written in the exporter's own layout (that of the untouched export).
        layout = export._json_layout(plain_text, plain)
        self.assertIsNotNone(layout)
        self.assertEqual(len(classed_text.splitlines()), len(plain_text.splitlines()) + 2 * 3)

    def test_a_class_of_the_wrong_type_or_form_is_an_error_naming_the_object(self):
        for value, words in ((3, "must be a class name"), ("Barrel!", "is not a class name")):
            self.plain["sonar_class"] = value
            with support.temporary_folder() as tmp:
                with self.assertRaises(api.SonarError) as caught:
                    api.export_dataset(bpy.context, tmp / "out")
                self.assertFalse((tmp / "out").exists())
                self.assertEqual([p.name for p in tmp.iterdir()], [])  # nothing half-written
            self.assertIn("'Plain'", str(caught.exception))
            self.assertIn("sonar_class", str(caught.exception))
            self.assertIn(words, str(caught.exception))


if __name__ == "__main__":
    unittest.main()
