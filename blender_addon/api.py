"""Scripting API for headless recipes (pipelines/) and tests: what the operators do, as functions.

    import blender_addon.api as sonar_api
    sonar_api.register()
    sonar = sonar_api.add_sonar(bpy.context.collection, "didson300", location=(0, 0, 1))
"""
from . import register, unregister  # noqa: F401
from .blender.export import audible_objects, export_dataset  # noqa: F401
from .blender.materials import acoustic_material, assign  # noqa: F401
from .blender.objects import add_object, class_of, set_class  # noqa: F401
from .blender.preview import preview_frame, renderer_path  # noqa: F401
from .blender.seabed import add_box, add_seabed, generated_texture, seabed_scale  # noqa: F401
from .blender.sonar import add_sonar, description, find_sonar, set_description, update_fan  # noqa: F401
from .blender.trajectory import (frame_time, keyframe_waypoints, motion_scan, paper_trajectory,  # noqa: F401
                                 sample_poses, segment_trajectory)
from .core import SonarError  # noqa: F401
from .core import trajectory  # noqa: F401
