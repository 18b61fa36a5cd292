"""Operators: every failure the artist can fix reaches them as a report, never a traceback."""
import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty

from ..core import SonarError, sonar_description
from ..core import trajectory as maths
from . import export, materials, preview, seabed, sonar, trajectory
from .compat import BLEND_RELATIVE_PATH

_preset_items_cache = []


def preset_items(_self, _context):
    # Blender keeps pointers to these strings: keep the list alive.
    _preset_items_cache[:] = [(pid, name, f"renderer/presets/{pid}.json")
                              for pid, name in sonar_description.list_presets()] or [("", "(no preset found)", "")]
    return _preset_items_cache


class _Reporting:
    """Runs self.act(context), turning SonarError and OS errors into an ERROR report."""

    def execute(self, context):
        try:
            message = self.act(context)
        except (SonarError, OSError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if message:
            self.report({"INFO"}, message)
        return {"FINISHED"}


class SONAR_OT_add_sonar(_Reporting, bpy.types.Operator):
    """Add a sonar (local +X = boresight) with a preset's description"""
    bl_idname = "sonar.add_sonar"
    bl_label = "Sonar"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", items=preset_items)

    def act(self, context):
        obj = sonar.add_sonar(context.collection, self.preset or None, location=context.scene.cursor.location)
        for o in context.view_layer.objects:
            o.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        return f"added sonar {obj.name}"


class SONAR_OT_apply_preset(_Reporting, bpy.types.Operator):
    """Replace the sonar's description by a preset"""
    bl_idname = "sonar.apply_preset"
    bl_label = "Apply Preset"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", items=preset_items)

    def act(self, context):
        obj = sonar.find_sonar(context)
        sonar.set_description(obj, sonar_description.load_preset(self.preset))
        return None


class SONAR_OT_load_description(_Reporting, bpy.types.Operator):
    """Read the sonar's description from a JSON file"""
    bl_idname = "sonar.load_description"
    bl_label = "Load Sonar JSON"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(subtype="FILE_PATH", options=BLEND_RELATIVE_PATH)

    def invoke(self, context, _event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def act(self, context):
        sonar.set_description(sonar.find_sonar(context), sonar_description.load_file(bpy.path.abspath(self.filepath)))
        return None


class SONAR_OT_add_seabed(_Reporting, bpy.types.Operator):
    """Add a seabed plane with the texture set in the Seabed panel"""
    bl_idname = "sonar.add_seabed"
    bl_label = "Add Seabed"
    bl_options = {"REGISTER", "UNDO"}

    def act(self, context):
        s = context.scene.sonar_seabed
        scaled_to = sonar.find_sonar(context) if s.scale_to_sonar else None
        obj = seabed.add_seabed(context.collection, tuple(s.size), s.texture, s.resolution,
                                None if scaled_to else s.metres_per_texel, s.seed, s.mean, s.std,
                                s.correlation_length_m, s.octaves, s.persistence, s.photo_path, s.relief_m,
                                sonar=scaled_to)
        return f"added {obj.name} ({obj[seabed.TEXEL_KEY] * 1000:.3g} mm per texel)"


class SONAR_OT_acoustic_material(_Reporting, bpy.types.Operator):
    """Give the active object an acoustic material (reflectivity control)"""
    bl_idname = "sonar.acoustic_material"
    bl_label = "Acoustic Material"
    bl_options = {"REGISTER", "UNDO"}

    def act(self, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            raise SonarError("select a mesh object first")
        materials.assign(obj, materials.acoustic_material(f"{obj.name} acoustic"))
        return None


class SONAR_OT_motion_scan(_Reporting, bpy.types.Operator):
    """Keyframe the sonar's motion scan: N frames from start to end, linear in position and angles"""
    bl_idname = "sonar.motion_scan"
    bl_label = "Keyframe Motion Scan"
    bl_options = {"REGISTER", "UNDO"}

    def act(self, context):
        t = context.scene.sonar_trajectory
        trajectory.motion_scan(context, sonar.find_sonar(context), tuple(t.start_location), tuple(t.end_location),
                               tuple(t.start_rotation), tuple(t.end_rotation), t.frames, t.first_frame)
        return f"{t.frames} frames keyframed"


def _segments(settings):
    return [maths.Segment(tuple(s.translation), tuple(s.rotation), s.frames) for s in settings.segments]


class SONAR_OT_segment_trajectory(_Reporting, bpy.types.Operator):
    """Keyframe the sonar along the segment list, from the start pose"""
    bl_idname = "sonar.segment_trajectory"
    bl_label = "Keyframe Segments"
    bl_options = {"REGISTER", "UNDO"}

    def act(self, context):
        t = context.scene.sonar_trajectory
        waypoints = trajectory.segment_trajectory(context, sonar.find_sonar(context), tuple(t.start_location),
                                                  tuple(t.start_rotation), _segments(t), t.first_frame)
        return f"{waypoints[-1].frame - waypoints[0].frame + 1} frames keyframed"


class SONAR_OT_paper_trajectory(_Reporting, bpy.types.Operator):
    """Fill the segment list with one of the paper's trajectories (section III) and keyframe it"""
    bl_idname = "sonar.paper_trajectory"
    bl_label = "Paper Trajectory"
    bl_options = {"REGISTER", "UNDO"}

    trajectory: EnumProperty(name="Trajectory", items=[
        ("alternating", "1: alternating x / y", "250 + 100 + 250 + 100 + 250 frames, 950 in all"),
        ("xy", "2: xy translation", "300 frames along 2.3 m in x and 5 m in y"),
        ("rotation", "3: rotation about z", "300 frames over 120 degrees in place"),
    ])

    def act(self, context):
        t = context.scene.sonar_trajectory
        t.segments.clear()
        for s in maths.PAPER_TRAJECTORIES[self.trajectory]:
            item = t.segments.add()
            item.translation, item.rotation, item.frames = s.translation, s.rotation, s.frames
        return SONAR_OT_segment_trajectory.act(self, context)


class SONAR_OT_segment_add(bpy.types.Operator):
    """Append a segment"""
    bl_idname = "sonar.segment_add"
    bl_label = "Add Segment"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        t = context.scene.sonar_trajectory
        t.segments.add()
        t.active_segment = len(t.segments) - 1
        return {"FINISHED"}


class SONAR_OT_segment_remove(bpy.types.Operator):
    """Remove the selected segment"""
    bl_idname = "sonar.segment_remove"
    bl_label = "Remove Segment"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        t = context.scene.sonar_trajectory
        if 0 <= t.active_segment < len(t.segments):
            t.segments.remove(t.active_segment)
            t.active_segment = max(0, t.active_segment - 1)
        return {"FINISHED"}


class SONAR_OT_export(_Reporting, bpy.types.Operator):
    """Export the scene, the sonar's poses and its description into one folder for sonar-render"""
    bl_idname = "sonar.export"
    bl_label = "Export Sonar Dataset"
    bl_options = {"REGISTER"}

    directory: StringProperty(name="Folder", subtype="DIR_PATH", options=BLEND_RELATIVE_PATH,
                              description="The export folder (empty: the folder and overwrite set in the Sonar panel)")
    overwrite: BoolProperty(name="Overwrite", default=False, description="Replace an existing export")
    filter_folder: BoolProperty(default=True, options={"HIDDEN"})

    def invoke(self, context, _event):
        # From File > Export: pick the folder in a file browser.
        self.overwrite = context.scene.sonar_export.overwrite
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def act(self, context):
        settings = context.scene.sonar_export
        if self.directory:
            path = export.export_dataset(context, self.directory, overwrite=self.overwrite)
        else:
            path = export.export_dataset(context, settings.directory, overwrite=settings.overwrite)
        return f"exported to {path}"


class SONAR_OT_preview(_Reporting, bpy.types.Operator):
    """Render the current frame with sonar-render and show the sonar image"""
    bl_idname = "sonar.preview"
    bl_label = "Preview Sonar Image"
    bl_options = {"REGISTER"}

    def act(self, context):
        image, shown = preview.preview_frame(context)
        where = "in the Image Editor" if shown else "open it in an Image Editor"
        return f"sonar image of frame {context.scene.frame_current}: image '{image.name}' ({where})"


classes = (
    SONAR_OT_add_sonar,
    SONAR_OT_apply_preset,
    SONAR_OT_load_description,
    SONAR_OT_add_seabed,
    SONAR_OT_acoustic_material,
    SONAR_OT_motion_scan,
    SONAR_OT_segment_trajectory,
    SONAR_OT_paper_trajectory,
    SONAR_OT_segment_add,
    SONAR_OT_segment_remove,
    SONAR_OT_export,
    SONAR_OT_preview,
)
