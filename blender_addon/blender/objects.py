"""Sonar objects: the object library (core.objects) as Blender objects, and every mesh object's class.

A library object is a mesh made by core.objects.generate (its frame: centred on x/y, lowest point at
z = 0), smooth shaded where its faces meet at less than SMOOTH_ANGLE (the renderer reads the shading
normals), with an acoustic material of the kind's reflectivity, set on the seabed as
core.objects.placement says: turned by rotation_euler = (tilt about x, tilt about y, rotation about z),
then dropped so that a share `burial` of its height is below the seabed's z.

Any mesh object may have a class: the custom property sonar_class (a class catalogue name, see
core.objects.catalogue), which the export writes into the object's glTF node as
extras.sonar_class. Objects without one are background. Object.sonar_object_class shows and edits it
as a menu of the catalogue (Properties > Object > Sonar class); it stores nothing of its own.
"""
import math

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty

from ..core import SonarError
from ..core import objects as library
from ..core.objects import catalogue
from . import materials
from .compat import smooth_by_angle
from .export import BACKGROUND, CLASS_KEY

# Faces meeting at more than this keep a sharp edge (hoops, rims, the ends of a pipe). Curved surfaces have
# 8 segments or more around (core.objects.mesh.MIN_SEGMENTS): 45 degrees from facet to facet at most.
SMOOTH_ANGLE = math.radians(50.0)
# Kinds whose flat faces meet at less than that: the concrete block's 45-degree chamfers stay sharp.
SMOOTH_ANGLES = {"concrete_block": math.radians(30.0), "rock": math.radians(25.0)}
KIND_CLASS = "KIND"                # the operator's class choice: the kind's own class

CLASS_NAMES = catalogue.class_names()  # read once: Blender keeps pointers to the enum's strings
_CLASS_ITEMS = [(BACKGROUND, "None (background)", "No class: the object is background (class 0)", "", 0)] + [
    (name, name.replace("_", " ").capitalize(), f"Class '{name}' of the class catalogue", "", i)
    for i, name in enumerate(CLASS_NAMES, 1)]


def class_of(obj):
    """The object's class name, or None for background."""
    value = obj.get(CLASS_KEY)
    return None if value in (None, "", BACKGROUND) else value


def checked_class(name):
    """A class name of the catalogue, or None for None, "" and "background"; else SonarError."""
    if name in (None, "", BACKGROUND):
        return None
    if name not in CLASS_NAMES:
        raise SonarError(f"unknown sonar class {name!r} (classes: {', '.join(CLASS_NAMES)}, or background)")
    return name


def set_class(obj, name):
    """Gives a mesh object a class of the catalogue; None, "" or "background" removes it. Raises SonarError."""
    if obj is None or getattr(obj, "type", None) != "MESH":
        raise SonarError(f"{getattr(obj, 'name', obj)!r}: only mesh objects have a sonar class")
    try:
        name = checked_class(name)
    except SonarError as error:
        raise SonarError(f"object {obj.name!r}: {error}") from None
    if name is None:
        if CLASS_KEY in obj:
            del obj[CLASS_KEY]
    else:
        obj[CLASS_KEY] = name


def _get_class_item(obj):
    value = class_of(obj)
    return CLASS_NAMES.index(value) + 1 if value in CLASS_NAMES else 0


def _set_class_item(obj, value):
    set_class(obj, _CLASS_ITEMS[value][0])


def mesh_from(name, mesh, smooth_angle=SMOOTH_ANGLE):
    """A Blender mesh of a core.objects Mesh (faces as they are: triangles and quads), smooth shaded by angle."""
    data = bpy.data.meshes.new(name)
    data.from_pydata([tuple(v) for v in mesh.vertices], [], [tuple(f) for f in mesh.faces])
    data.validate(verbose=False)
    smooth_by_angle(data, smooth_angle)
    data.update()
    return data


def add_object(collection, kind, location=(0.0, 0.0, 0.0), rotation_z=0.0, seed=0, burial=0.0, tilt=(0.0, 0.0),
               reflectivity=None, name=None, sonar_class=KIND_CLASS, **params):
    """A library object of `kind` in `collection`; returns the object. Raises SonarError.

    location: where its base centre goes; its z is the seabed's height there (the object rests on it).
    rotation_z: heading (radians) about the vertical; tilt: (about x, about y) radians, turned first.
    burial: the share of its (turned) height below the seabed. params: the kind's parameters
    (core.objects.KINDS[kind].params), the others at their defaults. reflectivity: None for the kind's.
    sonar_class: the kind's own class (the default), a catalogue name, or None / "background" for none.
    """
    try:
        spec = library.kind(kind)
        mesh = library.generate(kind, seed, **params)
        placed = library.placement(mesh, burial, tilt, rotation_z)
    except ValueError as error:
        raise SonarError(str(error)) from None
    if reflectivity is None:
        reflectivity = spec.reflectivity
    if isinstance(reflectivity, bool) or not isinstance(reflectivity, (int, float)) or not 0 <= reflectivity <= 1:
        raise SonarError(f"{kind}: reflectivity {reflectivity!r} must be a number in [0, 1]")
    sonar_class = checked_class(spec.name if sonar_class == KIND_CLASS else sonar_class)
    name = name or kind
    obj = bpy.data.objects.new(name, mesh_from(name, mesh, SMOOTH_ANGLES.get(kind, SMOOTH_ANGLE)))
    set_class(obj, sonar_class)
    obj.rotation_mode = "XYZ"
    obj.rotation_euler = placed["rotation_euler"]
    obj.location = (location[0], location[1], location[2] + placed["offset_z"])
    collection.objects.link(obj)
    materials.assign(obj, materials.acoustic_material(f"{obj.name} material", reflectivity))
    return obj


# --- The operator: one property per (kind, parameter), the redo panel showing the chosen kind's ---------

def _param_key(kind, param):
    return f"{kind}__{param}"


def _param_property(param, spec):
    """The operator property of one parameter of a kind (core.objects.catalogue.Param)."""
    common = {"name": param.replace("_", " ").capitalize(), "description": spec.doc}
    if spec.type == "choice":
        return EnumProperty(items=[(c, c.capitalize(), "") for c in spec.choices], default=spec.default, **common)
    if spec.type == "bool":
        return BoolProperty(default=spec.default, **common)
    if spec.type == "int":  # 0 is "automatic" for some (segments): the library says whether 1.. is allowed
        return IntProperty(default=spec.default, min=0 if spec.auto_zero else spec.lo, max=spec.hi, **common)
    return FloatProperty(default=spec.default, min=spec.lo, max=spec.hi, precision=4, step=1, **common)


def _changed(value, spec):
    """Whether an operator property holds other than the parameter's default (floats are stored in single
    precision: the default is passed as the library has it, so the operator's untouched mesh is the api's)."""
    if spec.type == "float":
        return np.float32(value) != np.float32(spec.default)
    return value != spec.default


class _AddObject:
    """Add an object of the sonar object library, on the seabed at the 3-D cursor"""
    bl_idname = "sonar.add_object"
    bl_label = "Add Sonar Object"
    bl_options = {"REGISTER", "UNDO"}

    def kind_params(self):
        spec = library.KINDS[self.kind]
        return {p: getattr(self, _param_key(self.kind, p)) for p, s in spec.params.items()
                if _changed(getattr(self, _param_key(self.kind, p)), s)}

    def execute(self, context):
        try:
            obj = add_object(context.collection, self.kind, tuple(context.scene.cursor.location), self.rotation_z,
                             self.seed, self.burial, (self.tilt_x, self.tilt_y),
                             None if self.kind_reflectivity else self.reflectivity,
                             sonar_class=self.sonar_class, **self.kind_params())
        except SonarError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        for o in context.view_layer.objects:
            o.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        return {"FINISHED"}

    def draw(self, _context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "kind")
        layout.prop(self, "seed")
        box = layout.box()
        for param in library.KINDS[self.kind].params:
            box.prop(self, _param_key(self.kind, param))
        layout.prop(self, "rotation_z")
        layout.prop(self, "tilt_x")
        layout.prop(self, "tilt_y")
        layout.prop(self, "burial")
        layout.prop(self, "kind_reflectivity")
        if not self.kind_reflectivity:
            layout.prop(self, "reflectivity")
        layout.prop(self, "sonar_class")


_KIND_ITEMS = [(k.name, k.label, k.description) for k in library.KINDS.values()]
_OPERATOR_CLASS_ITEMS = [(KIND_CLASS, "The kind's", "The class of the object's kind"),
                         *[(n, label, d) for n, label, d, _icon, _i in _CLASS_ITEMS]]

SONAR_OT_add_object = type("SONAR_OT_add_object", (_AddObject, bpy.types.Operator), {
    "__doc__": _AddObject.__doc__,
    "__annotations__": {
        "kind": EnumProperty(name="Kind", items=_KIND_ITEMS),
        "seed": IntProperty(name="Seed", min=0, default=0, description="Seed of the kind's random details"),
        "rotation_z": FloatProperty(name="Heading", subtype="ANGLE", default=0.0,
                                    description="Rotation about the vertical"),
        "tilt_x": FloatProperty(name="Tilt X", subtype="ANGLE", default=0.0, min=-math.pi / 2, max=math.pi / 2,
                                description="Tilt about the object's x axis, before the heading"),
        "tilt_y": FloatProperty(name="Tilt Y", subtype="ANGLE", default=0.0, min=-math.pi / 2, max=math.pi / 2,
                                description="Tilt about the object's y axis, before the heading"),
        "burial": FloatProperty(name="Burial", subtype="FACTOR", min=0.0, max=1.0, default=0.0,
                                description="Share of the object's height sunk below the seabed"),
        "kind_reflectivity": BoolProperty(name="Kind's reflectivity", default=True,
                                          description="The reflectivity of the kind's material"),
        "reflectivity": FloatProperty(name="Reflectivity", min=0.0, max=1.0, default=0.5),
        "sonar_class": EnumProperty(name="Class", items=_OPERATOR_CLASS_ITEMS, default=KIND_CLASS),
        **{_param_key(k.name, p): _param_property(p, spec) for k in library.KINDS.values()
           for p, spec in k.params.items()},
    },
})


class VIEW3D_MT_sonar_object_add(bpy.types.Menu):
    """Objects of the sonar object library"""
    bl_idname = "VIEW3D_MT_sonar_object_add"
    bl_label = "Sonar Object"

    def draw(self, _context):
        layout = self.layout
        for kind in library.KINDS.values():
            layout.operator(SONAR_OT_add_object.bl_idname, text=kind.label).kind = kind.name


class SONAR_PT_object_class(bpy.types.Panel):
    """The sonar class of a mesh object (written to its glTF node's extras)"""
    bl_label = "Sonar Class"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "MESH" and not obj.sonar.is_sonar

    def draw(self, context):
        layout = self.layout
        obj = context.object
        layout.prop(obj, "sonar_object_class", text="Class")
        value = class_of(obj)
        if value is not None and value not in CLASS_NAMES:
            layout.label(text=f"'{value}': not in the class catalogue", icon="ERROR")


def menu_add(self, _context):
    self.layout.menu(VIEW3D_MT_sonar_object_add.bl_idname, text="Sonar Object", icon="MESH_CYLINDER")


classes = (SONAR_OT_add_object, VIEW3D_MT_sonar_object_add, SONAR_PT_object_class)


def register():
    bpy.types.Object.sonar_object_class = EnumProperty(
        name="Sonar class", items=_CLASS_ITEMS, get=_get_class_item, set=_set_class_item,
        description="The object's class for labelled datasets (custom property sonar_class, exported in its "
                    "glTF node's extras); background: none")
    bpy.types.VIEW3D_MT_add.append(menu_add)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(menu_add)
    del bpy.types.Object.sonar_object_class
