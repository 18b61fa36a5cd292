"""The sonar object: a wire fan of its field of view whose local +X is the boresight."""
import json

import bpy
import numpy as np

from ..core import SonarError, fan, sonar_description

FAN_SEGMENTS = 16
_bulk_edit = False  # set while many fields change at once, to rebuild the fan once


def is_sonar(obj):
    return obj is not None and obj.type == "MESH" and obj.sonar.is_sonar


def description(obj):
    """The object's sonar description (nested dict, the renderer's JSON)."""
    flat = {}
    for f in sonar_description.FIELDS:
        value = getattr(obj.sonar, f.key)
        # Blender stores floats in single precision: write the shortest decimal that reads back to it.
        if f.kind == "floats":
            try:
                value = json.loads(value) if value.strip() else []
            except ValueError:
                raise SonarError(f"{obj.name}: field {f.dotted}: must be a JSON array of numbers, got {value!r}") from None
        flat[f.key] = float(str(np.float32(value))) if f.kind == "float" else value
    return sonar_description.unflatten(flat)


def set_description(obj, desc):
    global _bulk_edit
    _bulk_edit = True
    try:
        for key, value in sonar_description.flatten(desc).items():
            if sonar_description.FIELDS_BY_KEY[key].kind == "floats":
                value = json.dumps(list(value)) if value else ""
            setattr(obj.sonar, key, value)
    finally:
        _bulk_edit = False
    update_fan(obj)


def update_fan(obj):
    s = obj.sonar
    verts, edges = fan.fan_wireframe(s.azimuth_aperture_deg, s.elevation_aperture_deg,
                                     s.range_min_m, max(s.range_max_m, s.range_min_m + 1e-3), FAN_SEGMENTS)
    mesh = obj.data
    mesh.clear_geometry()
    mesh.from_pydata(verts, edges, [])
    mesh.update()


def on_settings_edited(settings, _context):
    obj = settings.id_data
    if not _bulk_edit and is_sonar(obj):
        update_fan(obj)


def add_sonar(collection, preset=None, name="Sonar", location=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0)):
    """A new sonar object in `collection`, with a preset's description (or the defaults)."""
    desc = sonar_description.load_preset(preset) if preset else sonar_description.defaults()
    mesh = bpy.data.meshes.new(f"{name} fan")
    obj = bpy.data.objects.new(name, mesh)
    obj.sonar.is_sonar = True
    obj.display_type = "WIRE"
    obj.hide_render = True
    obj.show_in_front = True
    obj.location = location
    obj.rotation_mode = "XYZ"
    obj.rotation_euler = rotation
    collection.objects.link(obj)
    set_description(obj, desc)
    return obj


def find_sonar(context):
    """The active object when it is a sonar, else the only sonar of the scene."""
    if is_sonar(context.active_object):
        return context.active_object
    sonars = [o for o in context.scene.objects if is_sonar(o)]
    if not sonars:
        raise SonarError("no sonar in the scene: add one (Add > Sonar, or the Sonar tab of the sidebar)")
    if len(sonars) > 1:
        raise SonarError(f"{len(sonars)} sonars in the scene: make the one to use the active object")
    return sonars[0]
