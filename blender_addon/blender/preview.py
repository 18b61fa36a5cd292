"""Preview: render the current frame with sonar-render and show the sonar image in Blender."""
import pathlib
import tempfile

import bpy

from ..core import SonarError, renderer_cli
from . import export

PREVIEW_IMAGE = "Sonar preview"


def renderer_path(context):
    """The installed sonar-render, else the add-on preference's, $SONAR_RENDER or PATH; None when there is none."""
    from .preferences import preferences
    prefs = preferences(context)
    return renderer_cli.find_sonar_render(prefs.renderer_path if prefs else "")


def _show(context, image):
    for area in (context.screen.areas if context.screen else ()):
        if area.type == "IMAGE_EDITOR":
            area.spaces.active.image = image
            return True
    return False


def preview_frame(context, frame=None):
    """Renders one frame; returns (image, shown in an Image Editor)."""
    executable = renderer_path(context)
    if executable is None:
        raise SonarError("sonar-render not found: install it (cmake --install, or the .deb), set its path in the "
                         "add-on preferences, or put it on PATH")
    frame = context.scene.frame_current if frame is None else frame
    with tempfile.TemporaryDirectory(prefix="sonar-preview-") as tmp:
        dataset = export.export_dataset(context, pathlib.Path(tmp) / "export", frames=[frame])
        out = pathlib.Path(tmp) / "render"
        renderer_cli.render(executable, dataset, out, extra_args=("--quiet",), timeout=600)
        png = out / f"frame_{frame:06d}.png"
        if not png.is_file():
            raise SonarError(f"sonar-render wrote no {png.name}")
        image = bpy.data.images.load(str(png))
        image.pack()
    old = bpy.data.images.get(PREVIEW_IMAGE)
    if old is not None:
        old.user_remap(image)
        bpy.data.images.remove(old)
    image.name = PREVIEW_IMAGE
    return image, _show(context, image)
