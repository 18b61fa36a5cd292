"""The Blender-dependent half of the add-on: properties, operators, panels, menus."""
import bpy

from . import objects, operators, panels, preferences, properties

classes = (*properties.classes, *preferences.classes, *operators.classes, *panels.classes, *objects.classes)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    properties.register()
    panels.register()
    objects.register()


def unregister():
    objects.unregister()
    panels.unregister()
    properties.unregister()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
