"""The picture of the sonar object library: every kind at its default size and seed, on a gridded seabed.

    blender -b --factory-startup --python-exit-code 1 --python docs/objects/make_library_picture.py -- \
        [--out docs/objects/library.png] [--overwrite]

Each kind is added with the add-on (api.add_object: its mesh, smoothing and placement as Add > Sonar Object
makes them), resting on a sand-coloured plane ruled in squares of a round size (10 cm, 25 cm, 1 m ...,
written under the tile: the kinds' sizes differ by twenty times, so each tile has its own scale), and
rendered by Blender's Workbench engine from the same direction (orthographic, 35 degrees above the
seabed). PIL puts the tiles in a grid, with the kind's menu name, class, size and triangle count under each.
An existing picture is replaced only with --overwrite; the file is written whole or not at all.
"""
import argparse
import io
import math
import pathlib
import sys
import tempfile

import bpy
import mathutils
import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "python"))

import blender_addon.api as api  # noqa: E402
from blender_addon.core import objects as library  # noqa: E402
from sonarsim.atomic import write_atomically  # noqa: E402

WIDTH, HEIGHT = 1600, 900
COLUMNS = 5
TITLE_HEIGHT, CAPTION_HEIGHT, MARGIN = 46, 58, 6
SUPERSAMPLE = 2                      # tiles are rendered this many times larger, then reduced (smooth edges)
AZIMUTH, ELEVATION = math.radians(-55.0), math.radians(35.0)  # the camera's direction from the object
FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"       # Debian: fonts-dejavu-core
FONT_BOLD = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"
GRID_STEPS = (0.05, 0.1, 0.25, 0.5, 1.0, 2.0)                  # metres: the first giving at most 8 squares
SAND, GRID_LINE, BACKGROUND = (1.0, 0.86, 0.58), (0.45, 0.36, 0.22), (0.93, 0.95, 0.97)
COLOURS = {  # Workbench object colours (linear), by material: steel, iron, wood, rubber, glass, stone, concrete
    "barrel": (0.45, 0.17, 0.06), "cannon": (0.16, 0.16, 0.17), "boat": (0.42, 0.24, 0.10),
    "wreck": (0.28, 0.20, 0.14), "tyre": (0.05, 0.05, 0.05), "bottle": (0.05, 0.25, 0.08),
    "chain": (0.22, 0.23, 0.25), "pipe": (0.35, 0.40, 0.45), "anchor": (0.20, 0.20, 0.22),
    "rock": (0.30, 0.28, 0.25), "concrete_block": (0.50, 0.50, 0.48), "mine_cylinder": (0.14, 0.18, 0.10),
    "mine_sphere": (0.15, 0.16, 0.18), "box": (0.22, 0.26, 0.15),
}


def parse_args(argv):
    p = argparse.ArgumentParser(prog="make_library_picture.py", description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(REPO / "docs" / "objects" / "library.png"))
    p.add_argument("--overwrite", action="store_true", help="replace an existing picture")
    return p.parse_args(argv)


def empty_scene():
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras, bpy.data.lights):
        for item in list(collection):
            collection.remove(item)


def grid_step(extent):
    return next((s for s in GRID_STEPS if extent / s <= 8), GRID_STEPS[-1])


def seabed(name, half, step):
    """A square plane of side 2 half at z = 0 and its grid lines (thin quads just above it), two objects."""
    plane = bpy.data.meshes.new(name)
    plane.from_pydata([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)], [], [(0, 1, 2, 3)])
    lines = bpy.data.meshes.new(f"{name} grid")
    width, lift = step / 80.0, half * 1e-4
    verts, faces = [], []
    n = int(half // step)
    for i in range(-n, n + 1):
        c = i * step
        for quad in (((c - width, -half), (c + width, -half), (c + width, half), (c - width, half)),
                     ((-half, c - width), (half, c - width), (half, c + width), (-half, c + width))):
            faces.append(tuple(range(len(verts), len(verts) + 4)))
            verts += [(x, y, lift) for x, y in quad]
    lines.from_pydata(verts, [], faces)
    out = []
    for mesh, colour in ((plane, SAND), (lines, GRID_LINE)):
        obj = bpy.data.objects.new(mesh.name, mesh)
        obj.color = (*colour, 1.0)
        bpy.context.collection.objects.link(obj)
        out.append(obj)
    return out


def camera_for(obj, aspect):
    """An orthographic camera looking at the object from (AZIMUTH, ELEVATION), framing its bounding box."""
    back = np.array([math.cos(ELEVATION) * math.cos(AZIMUTH), math.cos(ELEVATION) * math.sin(AZIMUTH),
                     math.sin(ELEVATION)])
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    corners = np.array([obj.matrix_world @ v.co for v in obj.data.vertices])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    centre = (lo + hi) / 2.0
    u, v = (box - centre) @ right, (box - centre) @ up
    width = max(u.max() - u.min(), (v.max() - v.min()) * aspect) * 1.25
    shift = centre + right * (u.max() + u.min()) / 2.0 + up * (v.max() + v.min()) / 2.0
    data = bpy.data.cameras.new("camera")
    data.type = "ORTHO"
    data.ortho_scale = width
    data.clip_start, data.clip_end = 0.01, 1000.0
    camera = bpy.data.objects.new("camera", data)
    camera.location = tuple(shift + back * 50.0 * max(width, 1.0))
    camera.rotation_euler = mathutils.Vector(tuple(-back)).to_track_quat("-Z", "Y").to_euler()
    bpy.context.collection.objects.link(camera)
    return camera, float(np.linalg.norm(hi - lo))


def render_settings(scene, width, height):
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.display_settings.display_device = "sRGB"
    scene.view_settings.view_transform = "Standard"
    scene.display.render_aa = "8"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.studio_light = "paint.sl"  # a shipped studio light, lit from the front: the seabed reads as sand
    shading.color_type = "OBJECT"
    shading.show_shadows = True
    shading.shadow_intensity = 0.45
    shading.show_cavity = True
    shading.cavity_type = "BOTH"
    shading.show_object_outline = False
    shading.background_type = "VIEWPORT"
    shading.background_color = BACKGROUND
    scene.display.light_direction = (-0.45, -0.35, 0.82)


def render_tile(kind, folder, tile_w, tile_h):
    """Renders one kind; returns (PNG path, caption lines)."""
    empty_scene()
    scene = bpy.context.scene
    obj = api.add_object(scene.collection, kind)
    obj.color = (*COLOURS.get(kind, (0.3, 0.3, 0.3)), 1.0)
    mesh = library.generate(kind)
    (x0, y0, _), (x1, y1, z1) = library.bounds(mesh)
    extent = max(x1 - x0, y1 - y0, z1)
    step = grid_step(extent)
    seabed("seabed", 4.0 * extent, step)
    camera, _ = camera_for(obj, tile_w / tile_h)
    scene.camera = camera
    render_settings(scene, tile_w * SUPERSAMPLE, tile_h * SUPERSAMPLE)
    path = folder / f"{kind}.png"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    spec = library.KINDS[kind]
    size = " x ".join(f"{d:.2f}" for d in (x1 - x0, y1 - y0, z1))
    squares = f"{step * 100:.0f} cm" if step < 1 else f"{step:.0f} m"
    return path, [spec.label, f"class {spec.name}, {size} m",
                  f"{library.triangle_count(mesh)} triangles, grid squares {squares}"]


def font(path, size):
    from PIL import ImageFont
    try:
        return ImageFont.truetype(path, size)
    except OSError:
        return ImageFont.load_default()


def compose(tiles, tile_w, tile_h):
    from PIL import Image, ImageDraw
    canvas = Image.new("RGB", (WIDTH, HEIGHT), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    title = f"The sonar object library: {len(tiles)} kinds at their default sizes (Workbench render)"
    box = draw.textbbox((0, 0), title, font=font(FONT_BOLD, 22))
    draw.text(((WIDTH - box[2]) // 2, (TITLE_HEIGHT - box[3]) // 2), title, fill=(20, 20, 20),
              font=font(FONT_BOLD, 22))
    rows = [tiles[i:i + COLUMNS] for i in range(0, len(tiles), COLUMNS)]
    cell_w, cell_h = tile_w + 2 * MARGIN, tile_h + CAPTION_HEIGHT + MARGIN
    for r, row in enumerate(rows):
        x = (WIDTH - len(row) * cell_w) // 2
        y = TITLE_HEIGHT + r * cell_h
        for path, (label, size_line, mesh_line) in row:
            with Image.open(path) as image:
                canvas.paste(image.convert("RGB").resize((tile_w, tile_h), Image.LANCZOS), (x + MARGIN, y))
            lines = ((label, FONT_BOLD, 15, 3), (size_line, FONT, 12, 23), (mesh_line, FONT, 12, 39))
            for text, face, size, dy in lines:
                f = font(face, size)
                w = draw.textbbox((0, 0), text, font=f)[2]
                draw.text((x + (cell_w - w) // 2, y + tile_h + dy), text, fill=(30, 30, 30), font=f)
            x += cell_w
    return canvas


def main(argv):
    args = parse_args(argv)
    out = pathlib.Path(args.out).resolve()
    if out.exists() and not args.overwrite:
        raise SystemExit(f"make_library_picture: {out}: exists (--overwrite replaces it)")
    rows = math.ceil(len(library.KINDS) / COLUMNS)
    tile_w = WIDTH // COLUMNS - 2 * MARGIN
    tile_h = (HEIGHT - TITLE_HEIGHT) // rows - CAPTION_HEIGHT - MARGIN
    api.register()
    try:
        with tempfile.TemporaryDirectory(prefix="sonar-library-") as tmp:
            tiles = [render_tile(kind, pathlib.Path(tmp), tile_w, tile_h) for kind in library.KINDS]
            data = io.BytesIO()
            compose(tiles, tile_w, tile_h).save(data, format="PNG", optimize=True)
        write_atomically(out, data.getvalue(), overwrite=args.overwrite)
    except api.SonarError as error:
        raise SystemExit(f"make_library_picture: {error}")
    finally:
        api.unregister()
    print(f"make_library_picture: wrote {out}")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
