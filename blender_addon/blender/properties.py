"""The add-on's properties: one PropertyGroup per thing the artist edits."""
import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, FloatVectorProperty,
                       IntProperty, PointerProperty, StringProperty)

from ..core import sonar_description, textures_choice
from . import materials, sonar
from .compat import BLEND_RELATIVE_PATH


def _sonar_field_property(field):
    """A Blender property for one field of the sonar description (core.sonar_description.FIELDS)."""
    common = {"name": field.label, "update": sonar.on_settings_edited}
    if field.kind == "string":
        return StringProperty(default=field.default, **common)
    if field.kind == "floats":  # kept as its JSON text ("" = none), see sonar.description
        return StringProperty(default="", **common)
    if field.kind == "enum":
        return EnumProperty(items=[(v, v.capitalize(), "") for v in field.items], default=field.default, **common)
    limits = {}
    if field.minimum is not None:
        limits["min"] = field.minimum
    if field.maximum is not None:
        limits["max"] = field.maximum
    if field.kind == "int":
        return IntProperty(default=field.default, **{k: int(v) for k, v in limits.items()}, **common)
    return FloatProperty(default=field.default, precision=3, **limits, **common)


SONAR_PG_sonar = type("SONAR_PG_sonar", (bpy.types.PropertyGroup,), {
    "__doc__": "The sonar description of a sonar object (the renderer's JSON fields)",
    "__annotations__": {
        "is_sonar": BoolProperty(name="Is a sonar", default=False),
        **{f.key: _sonar_field_property(f) for f in sonar_description.FIELDS},
    },
})


class SONAR_PG_acoustic_material(bpy.types.PropertyGroup):
    """Reflectivity of a material: the red channel of its base colour (paper II.A)"""
    reflectivity: FloatProperty(name="Reflectivity", min=0.0, max=1.0, default=0.5, update=materials.on_edited,
                                description="Acoustic reflectivity (the red of the base colour, linear)")
    use_texture: BoolProperty(name="Texture", default=False, update=materials.on_edited,
                              description="Take the reflectivity from an image (its red channel, sRGB-encoded)")
    image: PointerProperty(name="Image", type=bpy.types.Image, update=materials.on_edited)
    relief: PointerProperty(name="Relief", type=bpy.types.Image, update=materials.on_edited,
                            description="Macro-texture: a tangent-space normal map (Non-Color)")


class SONAR_PG_seabed(bpy.types.PropertyGroup):
    """Settings of the next seabed to add"""
    size: FloatVectorProperty(name="Size (m)", size=2, min=0.01, default=(10.0, 10.0))
    texture: EnumProperty(name="Texture", items=textures_choice.ENUM_ITEMS, default="gaussian")
    photo_path: StringProperty(name="Photo", subtype="FILE_PATH", options=BLEND_RELATIVE_PATH,
                              description="Image file for the 'photo file' texture")
    resolution: IntProperty(name="Resolution (texels)", min=1, max=16384, default=1024,
                            description="Width and height of a generated texture")
    scale_to_sonar: BoolProperty(name="Scale to the sonar", default=True,
                                 description="Metres per texel (per pixel of a photo) and the Perlin presets' "
                                             "correlation lengths from the sonar's resolution cell where its "
                                             "boresight meets the seabed (textures/README.md)")
    metres_per_texel: FloatProperty(name="Metres per texel", min=1e-5, default=0.01, precision=4,
                                    description="Texel size when not scaled to the sonar")
    seed: IntProperty(name="Seed", min=0, default=1)
    mean: FloatProperty(name="Mean", min=0.0, max=1.0, default=0.5)
    std: FloatProperty(name="Std", min=0.0, max=1.0, default=0.2)
    correlation_length_m: FloatProperty(name="Correlation length (m)", min=1e-5, default=0.05, precision=4)
    octaves: IntProperty(name="Octaves", min=1, max=12, default=3)
    persistence: FloatProperty(name="Persistence", min=0.01, max=1.0, default=0.5)
    relief_m: FloatProperty(name="Relief (m)", min=0.0, default=0.0, precision=4,
                            description="Macro-texture: std of a height relief following the same noise (0: flat)")


class SONAR_PG_trajectory_segment(bpy.types.PropertyGroup):
    """One leg of a segment trajectory, relative to the previous end"""
    translation: FloatVectorProperty(name="Move (m)", size=3, subtype="TRANSLATION")
    rotation: FloatVectorProperty(name="Turn", size=3, subtype="EULER")
    frames: IntProperty(name="Frames", min=1, default=100)


class SONAR_PG_trajectory(bpy.types.PropertyGroup):
    """The sonar's motion scan (start, end, frames) and segment list"""
    first_frame: IntProperty(name="First frame", default=1)
    frames: IntProperty(name="Frames", min=2, default=300)
    start_location: FloatVectorProperty(name="Start", size=3, subtype="TRANSLATION")
    end_location: FloatVectorProperty(name="End", size=3, subtype="TRANSLATION", default=(0.0, 5.0, 0.0))
    start_rotation: FloatVectorProperty(name="Start rotation", size=3, subtype="EULER")
    end_rotation: FloatVectorProperty(name="End rotation", size=3, subtype="EULER")
    segments: CollectionProperty(type=SONAR_PG_trajectory_segment)
    active_segment: IntProperty(default=0)


class SONAR_PG_export(bpy.types.PropertyGroup):
    """Where the sonar dataset is exported"""
    directory: StringProperty(name="Folder", subtype="DIR_PATH", default="//sonar_export",
                              options=BLEND_RELATIVE_PATH)
    overwrite: BoolProperty(name="Overwrite", default=False, description="Replace an existing export in that folder")


classes = (
    SONAR_PG_sonar,
    SONAR_PG_acoustic_material,
    SONAR_PG_seabed,
    SONAR_PG_trajectory_segment,
    SONAR_PG_trajectory,
    SONAR_PG_export,
)

# (owner type, attribute, property group)
POINTERS = (
    (bpy.types.Object, "sonar", SONAR_PG_sonar),
    (bpy.types.Material, "sonar_acoustic", SONAR_PG_acoustic_material),
    (bpy.types.Scene, "sonar_seabed", SONAR_PG_seabed),
    (bpy.types.Scene, "sonar_trajectory", SONAR_PG_trajectory),
    (bpy.types.Scene, "sonar_export", SONAR_PG_export),
)


def register():
    for owner, attribute, group in POINTERS:
        setattr(owner, attribute, PointerProperty(type=group))


def unregister():
    for owner, attribute, _ in reversed(POINTERS):
        delattr(owner, attribute)
