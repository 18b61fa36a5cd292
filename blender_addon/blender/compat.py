"""What differs between the Blender versions the add-on runs on (3.4 to 5.x)."""
import bpy

# Options of the path properties that may hold a blend-file relative path
# ('//...', resolved with bpy.path.abspath). Blender 4.5 added the option
# PATH_SUPPORTS_BLEND_RELATIVE, which such paths need from then on (Blender 5
# flags a '//' path without it); older versions reject the option. ANIMATABLE
# is the default that an options argument replaces.
BLEND_RELATIVE_PATH = {"ANIMATABLE"} | ({"PATH_SUPPORTS_BLEND_RELATIVE"} if bpy.app.version >= (4, 5, 0) else set())


def use_nodes(material):
    """Gives the material its node tree. Blender 5 deprecates Material.use_nodes: materials always have one."""
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True


def smooth_by_angle(mesh, angle):
    """Smooth shading, with the edges whose faces meet at more than `angle` (radians) kept sharp. Blender 4.1
    replaced the mesh's auto smooth (use_auto_smooth, auto_smooth_angle) by sharp edges set from the angle."""
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    if hasattr(mesh, "set_sharp_from_angle"):
        mesh.set_sharp_from_angle(angle=angle)
    else:
        mesh.use_auto_smooth = True
        mesh.auto_smooth_angle = angle
