"""Panels: View3D > Sidebar > Sonar, Properties > Material > Acoustics, File > Export and Add menus."""
import bpy

from ..core import SonarError, sonar_description
from . import seabed, sonar

_GROUPS = (
    ("Field of view", ("azimuth_aperture_deg", "elevation_aperture_deg", "beams", "beam_bearings_deg", "rays_per_beam",
                       "azimuth_samples", "elevation_scheme", "edge_subdivisions", "beam_pattern",
                       "elevation_beam_width_deg", "azimuth_pattern", "azimuth_beam_width_deg",
                       "azimuth_sidelobe_floor_db",
                       "texture_filter")),
    ("Range", ("range_min_m", "range_max_m", "range_bins")),
    ("Intensity", ("intensity_mode", "intensity_gain", "intensity_max", "intensity_gamma")),
    ("Noise", ("noise_model", "noise_gaussian_mean", "noise_gaussian_std", "noise_rayleigh_offset",
               "noise_rayleigh_mode", "noise_combine", "noise_range_resolution_m", "noise_beam_width_deg",
               "noise_scatterer_spacing_m", "noise_receiver_noise", "noise_looks", "noise_frame_correlation", "seed")),
    ("Propagation", ("propagation_spreading_exponent", "propagation_absorption_db_per_m", "propagation_frequency_khz",
                     "propagation_temperature_c", "propagation_salinity_ppt", "propagation_depth_m", "propagation_ph",
                     "tvg_spreading_db_per_decade", "tvg_absorption_db_per_m")),
)
assert {k for _, keys in _GROUPS for k in keys} | {"name", "description", "source"} == set(
    sonar_description.FIELDS_BY_KEY), "every sonar field has a place in the panel"


class _SidebarPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Sonar"


class SONAR_PT_sonar(_SidebarPanel, bpy.types.Panel):
    bl_label = "Sonar"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if not sonar.is_sonar(obj):
            layout.operator_menu_enum("sonar.add_sonar", "preset", text="Add Sonar", icon="ADD")
            layout.label(text="Select a sonar to edit it")
            return
        s = obj.sonar
        layout.prop(s, "name")
        row = layout.row(align=True)
        row.operator_menu_enum("sonar.apply_preset", "preset", text="Preset")
        row.operator("sonar.load_description", text="", icon="FILEBROWSER")
        for title, keys in _GROUPS:
            box = layout.box()
            box.label(text=title)
            for key in keys:
                box.prop(s, key)


class SONAR_PT_seabed(_SidebarPanel, bpy.types.Panel):
    bl_label = "Seabed"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        s = context.scene.sonar_seabed
        layout.prop(s, "size")
        layout.prop(s, "texture")
        if s.texture == "photo_file":
            layout.prop(s, "photo_path")
        if not s.texture.startswith("photo_"):
            layout.prop(s, "resolution")
            layout.prop(s, "seed")
            layout.prop(s, "mean")
            layout.prop(s, "std")
            layout.prop(s, "relief_m")
        if s.texture == "perlin":
            layout.prop(s, "correlation_length_m")
            layout.prop(s, "octaves")
            layout.prop(s, "persistence")
        layout.prop(s, "scale_to_sonar")
        if s.scale_to_sonar:
            _draw_seabed_scale(layout, context, s.texture)
        else:
            layout.prop(s, "metres_per_texel")
        layout.operator("sonar.add_seabed", icon="ADD")


def _draw_seabed_scale(layout, context, texture):
    """What 'Scale to the sonar' will give: the resolution cell and the metres per texel."""
    try:
        scale = seabed.seabed_scale(sonar.find_sonar(context))
    except SonarError as error:
        layout.label(text=str(error), icon="ERROR")
        return
    cell = scale.cell
    layout.label(text=f"Cell {cell.range_bin_m * 1000:.1f} x {cell.beam_m * 1000:.1f} mm at {scale.range_m:.2f} m")
    layout.label(text=f"{scale.metres_per_texel(texture) * 1000:.2f} mm per texel")


class SONAR_UL_segments(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, index=0):
        row = layout.row(align=True)
        row.label(text=f"{index + 1}")
        row.prop(item, "frames", text="")
        row.prop(item, "translation", text="")


class SONAR_PT_trajectory(_SidebarPanel, bpy.types.Panel):
    bl_label = "Trajectory"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        t = context.scene.sonar_trajectory
        layout.prop(t, "first_frame")
        layout.prop(t, "start_location")
        layout.prop(t, "start_rotation")
        box = layout.box()
        box.label(text="Motion scan")
        box.prop(t, "end_location")
        box.prop(t, "end_rotation")
        box.prop(t, "frames")
        box.operator("sonar.motion_scan")
        box = layout.box()
        box.label(text="Segments")
        row = box.row()
        row.template_list("SONAR_UL_segments", "", t, "segments", t, "active_segment", rows=3)
        col = row.column(align=True)
        col.operator("sonar.segment_add", text="", icon="ADD")
        col.operator("sonar.segment_remove", text="", icon="REMOVE")
        if 0 <= t.active_segment < len(t.segments):
            segment = t.segments[t.active_segment]
            box.prop(segment, "translation")
            box.prop(segment, "rotation")
        box.operator_menu_enum("sonar.paper_trajectory", "trajectory", text="Paper trajectory")
        box.operator("sonar.segment_trajectory")
        layout.label(text="Or keyframe the sonar by hand: export samples its evaluated pose.")


class SONAR_PT_export(_SidebarPanel, bpy.types.Panel):
    bl_label = "Export"

    def draw(self, context):
        layout = self.layout
        e = context.scene.sonar_export
        layout.prop(e, "directory")
        layout.prop(e, "overwrite")
        layout.operator_context = "EXEC_DEFAULT"  # use the folder above, no file browser
        layout.operator("sonar.export", icon="EXPORT")
        layout.operator("sonar.preview", icon="IMAGE_DATA")


class SONAR_PT_material(bpy.types.Panel):
    bl_label = "Acoustics"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "material"

    def draw(self, context):
        layout = self.layout
        material = context.material
        if material is None:
            layout.operator("sonar.acoustic_material")
            return
        a = material.sonar_acoustic
        layout.prop(a, "use_texture")
        if a.use_texture:
            layout.template_ID(a, "image", open="image.open")
        else:
            layout.prop(a, "reflectivity")
        layout.template_ID(a, "relief", open="image.open")


def menu_export(self, _context):
    self.layout.operator("sonar.export", text="Sonar dataset (glTF + poses + sonar.json)")


def menu_add(self, _context):
    self.layout.operator_menu_enum("sonar.add_sonar", "preset", text="Sonar", icon="LIGHT_SPOT")


classes = (SONAR_UL_segments, SONAR_PT_sonar, SONAR_PT_seabed, SONAR_PT_trajectory, SONAR_PT_export,
           SONAR_PT_material)


def register():
    bpy.types.TOPBAR_MT_file_export.append(menu_export)
    bpy.types.VIEW3D_MT_add.append(menu_add)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(menu_add)
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
