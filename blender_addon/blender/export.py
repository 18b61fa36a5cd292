"""Export of a sonar dataset: one folder the renderer takes alone (sonar-render --input DIR).

    scene.gltf (+ scene.bin, textures as PNG)   what the sonar can hear, through Blender's glTF exporter (+Y up)
    poses.csv                                   the sonar's evaluated world pose at every frame
    sonar.json                                  the sonar description

An object's class (its custom property sonar_class, see objects.py) goes to its glTF node's extras as
{"sonar_class": "barrel"}; nothing else does. The exporter's own export_extras is not used: it writes
every custom property, the add-on's property groups among them (material, scene), and Blender 3.4's
exporter fails outright on one that holds an image. The classes are written into the exporter's JSON
afterwards instead, in the exporter's own layout; a scene without classes keeps the exporter's bytes.
"""
import contextlib
import json
import pathlib
import re

import bpy

from ..core import SonarError, export_folder, sonar_description, sonarsim
from . import sonar as sonar_mod
from . import trajectory

CLASS_KEY = "sonar_class"          # the object custom property, and its key in the glTF node's extras
BACKGROUND = "background"          # the implicit class 0: written as no class at all
CLASS_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def _rides_on_a_sonar(obj):
    while obj is not None:
        if sonar_mod.is_sonar(obj):
            return True
        obj = obj.parent
    return False


def audible_objects(context):
    """Visible mesh objects, less the sonars and whatever is parented to one (the sonar's own housing)."""
    view_layer = context.view_layer
    return [o for o in context.scene.objects
            if o.type == "MESH" and o.visible_get(view_layer=view_layer) and not _rides_on_a_sonar(o)]


@contextlib.contextmanager
def _selection(context, objects):
    """Selects exactly `objects` for the exporter, then restores the artist's selection."""
    view_layer = context.view_layer
    before = [o for o in view_layer.objects if o.select_get()]
    active = view_layer.objects.active
    try:
        for o in before:
            o.select_set(False)
        for o in objects:
            o.select_set(True)
        yield
    finally:
        for o in objects:
            o.select_set(False)
        for o in before:
            o.select_set(True)
        view_layer.objects.active = active


def write_gltf(context, path, objects):
    with _selection(context, objects):
        try:
            result = bpy.ops.export_scene.gltf(
                filepath=str(path), export_format="GLTF_SEPARATE", use_selection=True, export_yup=True,
                export_apply=True, export_cameras=False, export_lights=False, export_animations=False,
                export_materials="EXPORT", export_image_format="AUTO", export_extras=False)
        except (RuntimeError, TypeError) as error:
            raise SonarError(f"the glTF export failed: {error}") from None
    if "FINISHED" not in result or not pathlib.Path(path).is_file():
        raise SonarError("the glTF export did not finish")
    classes = object_classes(objects)
    if classes:
        write_node_classes(path, classes)


def object_classes(objects):
    """{object name: class name} of the objects with a class (the custom property sonar_class).

    An empty string or "background" is no class. The name must be a class name (^[a-z][a-z0-9_]*$); whether
    it is in the catalogue is the renderer's to say (sonar-render --classes may give another catalogue)."""
    classes = {}
    for obj in objects:
        value = obj.get(CLASS_KEY)
        if value is None or value in ("", BACKGROUND):
            continue
        if not isinstance(value, str):
            raise SonarError(f"object {obj.name!r}: custom property {CLASS_KEY} must be a class name (text), "
                             f"got {type(value).__name__} {value!r}")
        if not CLASS_NAME.match(value):
            raise SonarError(f"object {obj.name!r}: custom property {CLASS_KEY}: {value!r} is not a class name "
                             "(lower-case letters, digits and _, starting with a letter)")
        classes[obj.name] = value
    return classes


def _json_layout(text, gltf):
    """The (indent, separators) with which json.dumps gives back the exporter's text exactly (None: none does).
    Blender 3.4's exporter writes 4 spaces and " : ", 4.3's a tab and ":" (its io/exp/export.py)."""
    for indent, separators in ((4, (",", " : ")), ("\t", (",", ":")), (None, (",", ":")), (2, (",", ": ")),
                               (4, (",", ": "))):
        if json.dumps(gltf, indent=indent, separators=separators) + "\n" == text:
            return indent, separators
    return None


def write_node_classes(path, classes):
    """Adds extras.sonar_class to the glTF nodes of the classed objects (a node is named after its object)."""
    path = pathlib.Path(path)
    text = path.read_text(encoding="utf-8")
    gltf = json.loads(text)
    layout = _json_layout(text, gltf) or (4, (",", " : "))
    found = {}
    for node in gltf.get("nodes", []):
        name = node.get("name")
        if name in classes:
            if name in found:
                raise SonarError(f"object {name!r}: two glTF nodes carry its name; cannot place its class")
            node.setdefault("extras", {})[CLASS_KEY] = classes[name]
            found[name] = True
    missing = sorted(set(classes) - set(found))
    if missing:
        raise SonarError(f"object {missing[0]!r}: the glTF exporter wrote no node of that name for its class")
    sonarsim.atomic.write_atomically(path, json.dumps(gltf, indent=layout[0], separators=layout[1]) + "\n")


def export_dataset(context, folder, sonar=None, overwrite=False, frames=None):
    """Writes the dataset folder atomically and returns its path. Raises SonarError."""
    sonar = sonar or sonar_mod.find_sonar(context)
    description = sonar_mod.description(sonar)
    sonar_description.check(description, f"sonar {sonar.name!r}")
    objects = audible_objects(context)
    if not objects:
        raise SonarError("nothing for the sonar to hear: the scene has no visible mesh object")
    if str(folder).startswith("//") and not bpy.data.filepath:
        raise SonarError(f"{folder} is relative to the .blend file: save the file first, or choose another folder")
    poses = trajectory.sample_poses(context, sonar, frames)
    folder = bpy.path.abspath(str(folder))
    with export_folder.staged_folder(folder, overwrite) as staging:
        export_folder.write_sidecars(staging, description, poses)
        write_gltf(context, staging / export_folder.SCENE_FILE, objects)
    return pathlib.Path(folder).resolve()
