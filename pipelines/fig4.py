"""The paper's Fig. 4: a cannon, a barrel and a boat on the seabed, seen from positions A, B and C.

    blender -b --factory-startup --python-exit-code 1 --python pipelines/fig4.py -- --out docs/fig4 [--overwrite]

Builds the scene with the add-on's object library (api.add_object) on a textured seabed, puts the
DIDSON 300 (preset didson300) at A, B and C, each in front of one object (frames 1, 2 and 3 of one
sonar), exports it into the work folder (--work, default out/fig4: export/), renders it with sonar-render
(images/: polar, fan and the EXR ground truth, and the labels when the renderer has --labels), then
renders an overview of the 3-D scene with Blender's own renderer (Workbench, or Cycles on the CPU with
--engine cycles) with the three sonars, their fans and the letters A, B and C, and writes into OUT:

    overview.png                      the 3-D scene
    A_polar.png, A_fan.png, ...       the sonar images from A, B and C (as sonar-render wrote them)
    fig4.png                          the figure: the overview above the three fan and polar images

--quick makes a small overview (the test's reduced mode: the sonar images are the same). Nothing in OUT
is replaced without --overwrite; every file is written whole under a temporary name and renamed.
"""
import argparse
import io
import math
import pathlib
import re
import subprocess
import sys
import time
from dataclasses import dataclass

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO
import sonarsim

# --- the scene -------------------------------------------------------------------------------------------
SEABED_TEXTURE = "perlin_low"       # the paper does not say which of its textures Fig. 4's seabed has
SEABED_SEED = 4
SEABED_SIZE = (16.0, 24.0)          # metres, centred on the origin: the three fans' seabed patches and more
GENERATED_TEXELS = 1024
SONAR_PRESET = "didson300"
# One altitude, pitch and range window for the three positions: the fan meets a flat seabed from
# h / sin(p + 7 deg) = 4.00 m, its boresight at h / sin(p) = 5.80 m (5.60 m ahead); the window (5 m long,
# 512 bins of 9.8 mm) holds the objects, the seabed before them and their shadows. A steeper fan (18 deg)
# left the nearest third of the seabed band white (clamped at 255), where the objects' highlights are.
SONAR_ALTITUDE = 1.5
SONAR_PITCH_DEG = 15.0
RANGE_WINDOW_M = (3.5, 8.5)
NOISE_SEED = 4
OBJECTS_X = 1.0                     # the objects stand on a line across the seabed, 7 m apart


@dataclass(frozen=True)
class Target:
    letter: str         # the sonar position in front of it
    kind: str           # api.add_object kind
    name: str           # the Blender object (and glTF node) name
    location: tuple     # (x, y) of the object's base centre on the seabed
    yaw_deg: float      # the object's turn about z
    standoff_m: float   # horizontal distance from the sonar to the object's base centre, along +x
    params: tuple = ()  # more api.add_object keywords, as (name, value) pairs


TARGETS = (
    Target("A", "cannon", "Cannon", (OBJECTS_X, 7.0), 35.0, 5.0),
    Target("B", "barrel", "Barrel", (OBJECTS_X, 0.0), 0.0, 4.2),
    Target("C", "boat", "Boat", (OBJECTS_X, -7.0), 12.0, 5.8),
)
FRAME_OF = {t.letter: n for n, t in enumerate(TARGETS, 1)}


def sonar_pose(target):
    """(location, XYZ Euler rotation) of the sonar at the target's position: looking along +x at the
    object, pitched down by SONAR_PITCH_DEG."""
    x, y = target.location
    return (x - target.standoff_m, y, SONAR_ALTITUDE), (0.0, math.radians(SONAR_PITCH_DEG), 0.0)


def build_scene(context, api):
    """The objects, the seabed and the sonar (frames 1-3 = A, B, C) in the (empty) scene; returns
    (sonar, {letter: object})."""
    from blender_addon.core.trajectory import Waypoint

    collection = context.collection
    location, rotation = sonar_pose(TARGETS[1])
    sonar = api.add_sonar(collection, SONAR_PRESET, location=location, rotation=rotation)
    sonar.sonar.seed = NOISE_SEED
    sonar.sonar.range_min_m, sonar.sonar.range_max_m = RANGE_WINDOW_M
    api.update_fan(sonar)
    api.keyframe_waypoints(context, sonar, [Waypoint(FRAME_OF[t.letter], *sonar_pose(t)) for t in TARGETS])
    context.scene.frame_set(FRAME_OF["B"])  # the seabed is scaled to the sonar's cell (the same at A, B, C)
    api.add_seabed(collection, size=SEABED_SIZE, texture=SEABED_TEXTURE, resolution=GENERATED_TEXELS,
                   seed=SEABED_SEED, sonar=sonar)
    objects = {}
    for t in TARGETS:
        obj = api.add_object(collection, t.kind, location=(*t.location, 0.0), rotation_z=math.radians(t.yaw_deg),
                             name=t.name, **dict(t.params))
        objects[t.letter] = obj
    context.scene.frame_set(FRAME_OF["A"])
    return sonar, objects


def empty_scene(bpy):
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras, bpy.data.lights,
                       bpy.data.images, bpy.data.curves):
        for item in list(collection):
            collection.remove(item)


# --- rendering the sonar images --------------------------------------------------------------------------
def renderer_has(renderer, option):
    """Whether `sonar-render --help` lists the option."""
    try:
        done = subprocess.run([renderer, "--help"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return re.search(rf"^\s*(-\w,)?{re.escape(option)}\b", done.stdout, re.MULTILINE) is not None


def render_sonar(renderer, export_dir, images_dir, overwrite, threads=None):
    """sonar-render: polar, fan and ground truth (and the labels when it has --labels); returns whether
    the labels were written."""
    labels = renderer_has(renderer, "--labels")
    extra = ["--quiet", "--fan", "--ground-truth", *(["--labels"] if labels else []),
             *(["--overwrite"] if overwrite else []), *(["--threads", str(threads)] if threads else [])]
    sonarsim.programs.render(renderer, export_dir, images_dir, extra_args=extra)
    return labels


# --- the overview (Blender's own renderer) ---------------------------------------------------------------
FAN_COLOUR = (1.0, 0.75, 0.1)
OVERVIEW_COLOURS = {"cannon": (0.10, 0.11, 0.10), "barrel": (0.42, 0.24, 0.10), "boat": (0.72, 0.60, 0.42)}
SAND = (0.78, 0.70, 0.52)


def _flat_material(bpy, name, colour, alpha=1.0, emission=0.0):
    """A material for the overview: its viewport colour (Workbench) and a Principled BSDF (Cycles)."""
    from blender_addon.blender.compat import use_nodes

    material = bpy.data.materials.new(name)
    material.diffuse_color = (*colour, alpha)
    use_nodes(material)
    bsdf = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
    bsdf.inputs["Alpha"].default_value = alpha
    if emission:
        socket = bsdf.inputs.get("Emission Color") or bsdf.inputs["Emission"]
        socket.default_value = (*colour, 1.0)
        bsdf.inputs["Emission Strength"].default_value = emission
    if alpha < 1.0:
        for name, value in (("blend_method", "BLEND"), ("shadow_method", "NONE")):  # Blender 5 drops both
            if hasattr(material, name):
                setattr(material, name, value)
    return material


def _seabed_material(bpy, seabed, block=32):
    """The seabed's reflectivity texture tinted with sand, averaged over blocks of block x block texels
    (its grain is finer than the overview's pixels: the mean keeps its blotches and the PNG small)."""
    import numpy as np
    from blender_addon.blender.compat import use_nodes

    source = next(n.image for n in seabed.active_material.node_tree.nodes if n.type == "TEX_IMAGE")
    width, height = source.size
    pixels = np.empty(width * height * 4, np.float32)
    source.pixels.foreach_get(pixels)
    grey = pixels.reshape(height // block, block, width // block, block, 4)[..., 0].mean(axis=(1, 3))
    grey = (grey - grey.mean()) / max(float(grey.std()), 1e-6)
    rgba = np.ones((*grey.shape, 4), np.float32)
    rgba[..., :3] = np.clip(1.0 + 0.12 * grey, 0.0, 1.3)[..., None] * np.array(SAND, np.float32)
    image = bpy.data.images.new("overview seabed", grey.shape[1], grey.shape[0], alpha=False)
    image.pixels.foreach_set(np.clip(rgba, 0, 1).ravel())
    material = bpy.data.materials.new("overview seabed")
    material.diffuse_color = (*SAND, 1.0)
    use_nodes(material)
    tree = material.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    node = tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    node.interpolation = "Linear"
    tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    tree.nodes.active = node
    bsdf.inputs["Roughness"].default_value = 0.9
    return material


def _curve_object(bpy, collection, name, polylines, radius, material):
    curve = bpy.data.curves.new(name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = radius
    curve.bevel_resolution = 2
    for points in polylines:
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        for p, xyz in zip(spline.points, points):
            p.co = (*xyz, 1.0)
    obj = bpy.data.objects.new(name, curve)
    obj.data.materials.append(material)
    collection.objects.link(obj)
    return obj


def seabed_patch(matrix, description, azimuths=49, ranges=97):
    """Quads of the seabed (z = 0) that the fan covers: points at (range, azimuth) within the window whose
    elevation lies within the aperture; returns (vertices, faces) in the world frame."""
    import numpy as np

    half_az = math.radians(description["azimuth_aperture_deg"]) / 2
    half_el = math.radians(description["elevation_aperture_deg"]) / 2
    r0, r1 = description["range_min_m"], description["range_max_m"]
    rotation = np.array([[matrix[i][j] for j in range(3)] for i in range(3)])
    origin = np.array([matrix[i][3] for i in range(3)])
    index, verts, faces = {}, [], []
    for i, theta in enumerate(np.linspace(half_az, -half_az, azimuths)):
        # A point at range r, azimuth theta, elevation phi has world z = origin_z + r (a cos phi + b sin phi).
        a = rotation[2] @ np.array([math.cos(theta), math.sin(theta), 0.0])
        b = rotation[2, 2]
        amplitude, phase = math.hypot(a, b), math.atan2(b, a)
        for j, r in enumerate(np.linspace(r0, r1, ranges)):
            c = -origin[2] / r / amplitude
            if abs(c) > 1:
                continue
            for phi in (phase + math.acos(c), phase - math.acos(c)):
                phi = (phi + math.pi) % (2 * math.pi) - math.pi
                if -half_el <= phi <= half_el:
                    d = np.array([math.cos(phi) * math.cos(theta), math.cos(phi) * math.sin(theta), math.sin(phi)])
                    point = origin + r * (rotation @ d)
                    index[i, j] = len(verts)
                    verts.append((float(point[0]), float(point[1]), 0.004))
                    break
    for (i, j) in list(index):
        quad = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
        if all(q in index for q in quad):
            faces.append(tuple(index[q] for q in quad))
    return verts, faces


def add_overview_extras(bpy, context, api, sonar, objects, seabed):
    """Overview-only objects and materials (after the export: the sonar never hears them): the sonar at A,
    B and C with its wire fan and the seabed it covers, the letters, a camera and a light."""
    import bmesh
    from mathutils import Euler, Matrix, Vector

    from blender_addon.core import fan

    scene, collection = context.scene, context.collection
    description = api.description(sonar)
    material = _seabed_material(bpy, seabed)
    seabed.data.materials.clear()
    seabed.data.materials.append(material)
    kinds = {t.letter: t.kind for t in TARGETS}
    for letter, obj in objects.items():
        material = _flat_material(bpy, f"overview {kinds[letter]}", OVERVIEW_COLOURS[kinds[letter]])
        for part in [obj, *obj.children_recursive]:
            if part.type == "MESH":
                part.data.materials.clear()
                part.data.materials.append(material)
    wire = _flat_material(bpy, "overview fan", FAN_COLOUR, emission=2.0)
    patch = _flat_material(bpy, "overview fan patch", FAN_COLOUR, alpha=0.35, emission=0.6)
    body = _flat_material(bpy, "overview sonar", (0.85, 0.35, 0.05))
    letters = _flat_material(bpy, "overview letters", (1.0, 1.0, 1.0), emission=1.5)
    # The wire fan from the sonar out to the window's far end (the seabed patch shows the window).
    verts, edges = fan.fan_wireframe(description["azimuth_aperture_deg"], description["elevation_aperture_deg"],
                                     0.0, description["range_max_m"], 16)
    camera = add_camera(bpy, collection)
    for t in TARGETS:
        location, rotation = sonar_pose(t)
        matrix = Matrix.Translation(Vector(location)) @ Euler(rotation, "XYZ").to_matrix().to_4x4()
        world = [tuple(matrix @ Vector(v)) for v in verts]
        _curve_object(bpy, collection, f"Fan {t.letter}", [[world[a], world[b]] for a, b in edges], 0.025, wire)
        pv, pf = seabed_patch(matrix, description)
        mesh = bpy.data.meshes.new(f"Fan {t.letter} on the seabed")
        mesh.from_pydata(pv, [], pf)
        mesh.update()
        obj = bpy.data.objects.new(mesh.name, mesh)
        obj.data.materials.append(patch)
        collection.objects.link(obj)
        # The sonar itself: a short cylinder along its boresight.
        housing = bpy.data.meshes.new(f"Sonar {t.letter}")
        bm = bmesh.new()
        bmesh.ops.create_cone(bm, cap_ends=True, segments=16, radius1=0.13, radius2=0.13, depth=0.45)
        bmesh.ops.rotate(bm, verts=bm.verts, cent=(0, 0, 0), matrix=Matrix.Rotation(math.pi / 2, 3, "Y"))
        bmesh.ops.translate(bm, verts=bm.verts, vec=(-0.23, 0, 0))
        bm.to_mesh(housing)
        bm.free()
        obj = bpy.data.objects.new(housing.name, housing)
        obj.matrix_world = matrix
        obj.data.materials.append(body)
        collection.objects.link(obj)
        text = bpy.data.curves.new(f"Letter {t.letter}", "FONT")
        text.body = t.letter
        text.size = 1.3
        text.align_x, text.align_y = "CENTER", "BOTTOM"
        text.extrude = 0.03
        label = bpy.data.objects.new(text.name, text)
        label.location = (location[0] - 0.2, location[1] + 0.8, location[2] - 0.1)
        label.data.materials.append(letters)
        track = label.constraints.new("TRACK_TO")
        track.target, track.track_axis, track.up_axis = camera, "TRACK_Z", "UP_Y"
        collection.objects.link(label)
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy = 3.5
    sun.angle = math.radians(5)
    light = bpy.data.objects.new("Sun", sun)
    light.rotation_euler = (math.radians(40), math.radians(-15), math.radians(-60))
    collection.objects.link(light)
    scene.camera = camera
    return camera


def add_camera(bpy, collection):
    from mathutils import Vector

    data = bpy.data.cameras.new("Overview")
    data.lens = 29
    camera = bpy.data.objects.new("Overview", data)
    camera.location = (-11.5, 0.0, 14.0)
    look_at = Vector((0.2, 0.0, 0.0))
    camera.rotation_euler = (look_at - camera.location).to_track_quat("-Z", "Y").to_euler()
    collection.objects.link(camera)
    return camera


def render_overview(bpy, context, path, engine, quick):
    scene = context.scene
    scene.render.resolution_x, scene.render.resolution_y = (384, 180) if quick else (1280, 600)
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = str(path)
    world = bpy.data.worlds.new("Overview water")
    world.color = (0.02, 0.06, 0.10)
    scene.world = world
    if engine == "workbench":
        scene.render.engine = "BLENDER_WORKBENCH"
        shading = scene.display.shading
        shading.light = "STUDIO"
        shading.color_type = "TEXTURE"
        shading.show_shadows = True
        shading.shadow_intensity = 0.6
        shading.show_cavity = True
        shading.cavity_type = "WORLD"
        scene.display.render_aa = "8" if not quick else "OFF"
        scene.display.light_direction = (0.45, -0.35, 0.8)
    else:
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = 4 if quick else 48
        scene.cycles.use_denoising = False
    bpy.ops.render.render(write_still=True)


# --- the figure ------------------------------------------------------------------------------------------
def _font(size):
    from PIL import ImageFont

    for name in ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def fan_window(geometry, fan_image):
    """The fan image cropped to the rows of the range window (the renderer draws it from the sonar);
    `geometry` the run's SonarGeometry (its sonar.json)."""
    import numpy as np

    rows = np.nonzero(geometry.fan(fan_image.height).mask().any(axis=1))[0]
    return fan_image.crop((0, max(int(rows[0]) - 2, 0), fan_image.width, min(int(rows[-1]) + 3, fan_image.height)))


def compose(overview_path, images_dir):
    """fig4.png: the overview above the three positions' fan and polar images, each panel titled. The fans
    keep their pixels (cropped to the window); the polar images are drawn two pixels a beam, as high as the
    fans (their own pixels are in A_polar.png, ...)."""
    from PIL import Image, ImageDraw

    overview = Image.open(overview_path).convert("RGB")
    panels, title, gap = [], 34, 16
    geometry = sonarsim.SonarGeometry(sonarsim.read_sonar_json(images_dir / "sonar.json"))
    title_font, label_font = _font(24), _font(18)
    for t in TARGETS:
        frame = FRAME_OF[t.letter]
        fan_image = fan_window(geometry, Image.open(images_dir / f"fan_{frame:06d}.png").convert("L"))
        polar = Image.open(images_dir / f"frame_{frame:06d}.png").convert("L")
        polar = polar.resize((polar.width * 2, fan_image.height), Image.LANCZOS)
        panel = Image.new("RGB", (fan_image.width + 10 + polar.width, title + fan_image.height), "white")
        panel.paste(fan_image.convert("RGB"), (0, title))
        panel.paste(polar.convert("RGB"), (fan_image.width + 10, title))
        draw = ImageDraw.Draw(panel)
        draw.text((4, 4), f"{t.letter}: {t.kind}", fill="black", font=title_font)
        draw.text((fan_image.width + 14, 8), "polar", fill="black", font=label_font)
        panels.append(panel)
    row_width = sum(p.width for p in panels) + gap * (len(panels) - 1)
    overview = overview.resize((row_width, round(overview.height * row_width / overview.width)), Image.LANCZOS)
    figure = Image.new("RGB", (row_width, overview.height + gap + max(p.height for p in panels)), "white")
    figure.paste(overview, (0, 0))
    x = 0
    for p in panels:
        figure.paste(p, (x, overview.height + gap))
        x += p.width + gap
    return figure


def png_bytes(image, palette=False):
    """PNG bytes, fully compressed; palette=True quantises a colour image to 256 colours (smaller files)."""
    if palette and image.mode == "RGB":
        image = image.quantize(colors=256, method=2, dither=0)  # fast octree: far smaller files here
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def outputs(out):
    names = ["overview.png", "fig4.png"]
    for t in TARGETS:
        names += [f"{t.letter}_polar.png", f"{t.letter}_fan.png"]
    return [out / n for n in names]


def write_docs(out, overview_png, images_dir, overwrite):
    from PIL import Image

    files = {out / "overview.png": png_bytes(Image.open(overview_png).convert("RGB"), palette=True)}
    for t in TARGETS:
        frame = FRAME_OF[t.letter]
        files[out / f"{t.letter}_polar.png"] = png_bytes(Image.open(images_dir / f"frame_{frame:06d}.png"))
        files[out / f"{t.letter}_fan.png"] = png_bytes(Image.open(images_dir / f"fan_{frame:06d}.png"))
    files[out / "fig4.png"] = png_bytes(compose(overview_png, images_dir), palette=True)
    for path, data in files.items():
        sonarsim.atomic.write_atomically(path, data, overwrite=overwrite)
    return files


# --- the command -----------------------------------------------------------------------------------------
def run_in_blender(out, work, blender="blender", overwrite=False, renderer=None, quick=False, engine="workbench"):
    """Runs this file in headless Blender (for reproduce_paper.py and the tests, which run without Blender);
    returns Blender's stdout, raises sonarsim.programs.ProgramError with the pipeline's one-line error."""
    command = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(pathlib.Path(__file__)),
               "--", "--out", str(out), "--work", str(work), "--engine", engine]
    command += (["--overwrite"] if overwrite else []) + (["--quick"] if quick else [])
    command += ["--renderer", str(renderer)] if renderer else []
    try:
        done = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise sonarsim.programs.ProgramError(f"cannot run Blender ({blender}): {error.strerror or error}") from None
    if done.returncode != 0:
        lines = [line for line in (done.stderr + done.stdout).splitlines() if line.startswith("fig4:")]
        raise sonarsim.programs.ProgramError(
            lines[-1] if lines else f"blender failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    return done.stdout


def parse_args(argv):
    p = argparse.ArgumentParser(prog="fig4.py", description="Make the paper's Fig. 4 (docs/fig4)")
    p.add_argument("--out", default=str(REPO / "docs" / "fig4"), help="folder of the figure's images")
    p.add_argument("--work", help="folder of the export and the renderer's output (default out/fig4)")
    p.add_argument("--overwrite", action="store_true", help="replace the images and the work folder's dataset")
    p.add_argument("--renderer", default="", help="path of sonar-render")
    p.add_argument("--threads", type=int, help="renderer threads (default: all cores)")
    p.add_argument("--engine", choices=("workbench", "cycles"), default="workbench",
                   help="Blender's renderer for the overview (Cycles on the CPU)")
    p.add_argument("--quick", action="store_true", help="a small overview (the sonar images are the same)")
    p.add_argument("--save-blend", help="also save the scene (with the overview's extras) as this .blend file")
    args = p.parse_args(argv)
    args.out = pathlib.Path(args.out).resolve()
    args.work = pathlib.Path(args.work).resolve() if args.work else REPO / "out" / "fig4"
    return args


def main(argv):
    import bpy
    import blender_addon.api as api

    args = parse_args(argv)
    started = time.monotonic()
    try:
        if not args.overwrite:
            existing = [p for p in outputs(args.out) if p.exists()] + \
                [p for p in (args.work / "export", args.work / "images") if p.exists()]
            if existing:
                raise api.SonarError(f"{existing[0]}: exists (--overwrite to replace it)")
        renderer = sonarsim.programs.require("sonar-render", args.renderer)
    except (api.SonarError, sonarsim.programs.ProgramError) as error:
        print(f"fig4: {error}", file=sys.stderr)
        raise SystemExit(1)
    api.register()
    try:
        empty_scene(bpy)
        sonar, objects = build_scene(bpy.context, api)
        export_dir = api.export_dataset(bpy.context, args.work / "export", sonar=sonar, overwrite=args.overwrite)
        exported = time.monotonic()
        images_dir = args.work / "images"
        labels = render_sonar(renderer, export_dir, images_dir, args.overwrite, args.threads)
        rendered = time.monotonic()
        seabed = bpy.data.objects["Seabed"]
        add_overview_extras(bpy, bpy.context, api, sonar, objects, seabed)
        if args.save_blend:
            bpy.ops.wm.save_as_mainfile(filepath=str(pathlib.Path(args.save_blend).resolve()))
        overview_png = args.work / "overview_render.png"
        render_overview(bpy, bpy.context, overview_png, args.engine, args.quick)
        overview_done = time.monotonic()
        write_docs(args.out, overview_png, images_dir, args.overwrite)
    except (api.SonarError, sonarsim.programs.ProgramError, FileExistsError) as error:
        print(f"fig4: {error}", file=sys.stderr)
        raise SystemExit(1)
    finally:
        api.unregister()
    print(f"fig4: wrote {args.out}/fig4.png (export {exported - started:.1f} s, sonar-render "
          f"{rendered - exported:.1f} s{' with labels' if labels else ''}, overview {overview_done - rendered:.1f} s; "
          f"dataset in {images_dir})")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
