"""The paper's test scenario (Fig. 5), built with the add-on's API, exported for sonar-render.

Run inside Blender (make_dataset.py does it for you):

    blender -b --factory-startup --python-exit-code 1 --python pipelines/fig5.py -- \
        --texture gaussian --trajectory xy --export OUT/export [--overwrite]
        [--also rotation=OUT2/export ...]     # the same seabed on more trajectories, one Blender start

Scene: a seabed at z = 0 with four 50 x 50 x 2.5 cm cuboids forming a "T"
and four pairs of parallel bars enclosing them, centred on the origin. The
DIDSON 300 sonar flies 1 m above the seabed, pitched 15 degrees down, looking
along +x, on one of the three trajectories of section III. The seabed texture
is scaled to the sonar's resolution cell where its boresight meets the seabed
(textures/README.md); the sonar's noise seed is the dataset's own
(paper_datasets.noise_seed) unless --noise-seed says otherwise.
"""
import argparse
import math
import pathlib
import sys

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines.paper_datasets import SEABED_TEXTURES, TRAJECTORIES, range_window, noise_seed as dataset_noise_seed

SEABED_SIZE = (12.0, 12.0)          # metres
GENERATED_TEXELS = 1024             # a generated texture tile of 1024 x 1024 texels, repeated over the seabed
CUBOID = (0.5, 0.5, 0.025)
CUBOID_REFLECTIVITY = 0.9
BAR = (2.0, 0.05, 0.05)             # length, width, height
BAR_PAIR_GAP = 0.15                 # between the two bars of a pair, centre to centre
ENCLOSURE = 1.2                     # inner bars at +-1.2 m from the centre
BAR_REFLECTIVITY = 0.8
SONAR_ALTITUDE = 1.0
# Down from the horizontal. With C on the 0-255 scale a flat seabed's bins
# brighten steeply towards the fan's near edge (more rays per bin, steeper
# incidence: I ~ sin^3(g) / (h cos g) at depression g); at 15 degrees the
# seabed band (2.7-5 m) stays under the clamp but for its nearest ~5 %,
# where at 20 degrees its nearest quarter was white.
SONAR_PITCH_DEG = 15.0
# Start poses: the seabed patch the sonar sees (about 2-4.4 m ahead) sweeps the objects.
STARTS = {
    "alternating": ((-4.0, -2.5, SONAR_ALTITUDE), 0.0),
    "xy": ((-4.0, -2.5, SONAR_ALTITUDE), 0.0),
    "rotation": ((-3.0, 0.0, SONAR_ALTITUDE), -60.0),   # then 120 degrees about z: -60 to +60
}


def t_cuboid_centres():
    """Three cuboids across y (the bar of the T, farther from the start) and one below the middle (the stem)."""
    w = CUBOID[0]
    return [(w / 2, -w, 0.0), (w / 2, 0.0, 0.0), (w / 2, w, 0.0), (-w / 2, 0.0, 0.0)]


def bar_placements():
    """((x, y, z), yaw) of the eight bars: a pair on each side of a square around the T."""
    placements = []
    for offset in (ENCLOSURE, ENCLOSURE + BAR_PAIR_GAP):
        for sign in (-1.0, 1.0):
            placements.append(((sign * offset, 0.0, 0.0), math.pi / 2))  # along y, at x = +-offset
            placements.append(((0.0, sign * offset, 0.0), 0.0))          # along x, at y = +-offset
    return placements


def build_scene(context, api, texture="gaussian", trajectory="xy", seed=1, relief_m=0.0, noise_seed=None,
                range_m=None):
    """Builds the scenario in the (empty) scene; returns the sonar object.

    seed: the generated seabed texture's; noise_seed: the sonar's (default: the dataset's own,
    paper_datasets.noise_seed(texture, trajectory, seed)); range_m: (min, max) range window in metres
    (default the preset's, 0-5 m), set after the seabed's texture is scaled to the preset's resolution
    cell: a window zooms the image on the same seabed (docs/seabeds), it does not change it.
    """
    if texture not in SEABED_TEXTURES:
        raise api.SonarError(f"unknown seabed texture {texture!r} ({', '.join(SEABED_TEXTURES)})")
    if trajectory not in TRAJECTORIES:
        raise api.SonarError(f"unknown trajectory {trajectory!r} ({', '.join(TRAJECTORIES)})")
    collection = context.collection
    start, yaw = STARTS[trajectory]
    rotation = (0.0, math.radians(SONAR_PITCH_DEG), math.radians(yaw))
    sonar = api.add_sonar(collection, "didson300", location=start, rotation=rotation)
    sonar.sonar.seed = dataset_noise_seed(texture, trajectory, seed) if noise_seed is None else noise_seed
    api.paper_trajectory(context, sonar, trajectory, start, rotation)
    context.scene.frame_set(context.scene.frame_start)  # the texture is scaled to the sonar at its start pose
    api.add_seabed(collection, size=SEABED_SIZE, texture=texture, resolution=GENERATED_TEXELS, seed=seed,
                   relief_m=relief_m, sonar=sonar)
    if range_m is not None:
        if not 0.0 <= range_m[0] < range_m[1]:
            raise api.SonarError(f"range window {range_m[0]:g}-{range_m[1]:g} m: needs 0 <= min < max")
        sonar.sonar.range_min_m, sonar.sonar.range_max_m = range_m
    for n, centre in enumerate(t_cuboid_centres(), 1):
        api.add_box(collection, f"Cuboid {n}", CUBOID, centre, reflectivity=CUBOID_REFLECTIVITY)
    for n, (centre, yaw) in enumerate(bar_placements(), 1):
        api.add_box(collection, f"Bar {n}", BAR, centre, (0.0, 0.0, yaw), reflectivity=BAR_REFLECTIVITY)
    return sonar


def empty_scene(bpy):
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras, bpy.data.lights,
                       bpy.data.images):
        for item in list(collection):
            collection.remove(item)


def parse_args(argv):
    p = argparse.ArgumentParser(prog="fig5.py", description="Build and export the paper's Fig. 5 scenario")
    p.add_argument("--texture", choices=SEABED_TEXTURES, default="gaussian")
    p.add_argument("--trajectory", choices=TRAJECTORIES, default="xy")
    p.add_argument("--seed", type=int, default=1, help="seed of a generated seabed texture")
    p.add_argument("--relief", type=float, default=0.0, help="seabed relief std in metres (generated seabeds)")
    p.add_argument("--noise-seed", type=int, help="the sonar's noise seed (default: the dataset's own)")
    p.add_argument("--range", type=range_window, metavar="MIN:MAX",
                   help="the sonar's range window in metres (default the preset's, 0:5)")
    p.add_argument("--export", required=True, help="dataset folder to write (scene.gltf, poses.csv, sonar.json)")
    p.add_argument("--also", action="append", default=[], type=also_export, metavar="TRAJECTORY=DIR",
                   help="then export the same seabed on another trajectory into DIR, with that dataset's own "
                        "noise seed (repeatable; one Blender start for several datasets)")
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--save-blend", help="also save the scene as this .blend file")
    args = p.parse_args(argv)
    if args.save_blend and args.also:
        p.error("--save-blend saves one scene: not with --also")
    return args


def also_export(text):
    """'TRAJECTORY=DIR' -> (trajectory, dir), for argparse."""
    trajectory, _, folder = text.partition("=")
    if trajectory not in TRAJECTORIES or not folder:
        raise argparse.ArgumentTypeError(f"{text!r}: expected TRAJECTORY=DIR, TRAJECTORY one of "
                                         f"{', '.join(TRAJECTORIES)}")
    return trajectory, folder


def main(argv):
    import bpy
    import blender_addon.api as api

    args = parse_args(argv)
    api.register()
    folders = []
    try:
        for trajectory, export, noise_seed in [(args.trajectory, args.export, args.noise_seed)] + \
                [(trajectory, export, None) for trajectory, export in args.also]:
            empty_scene(bpy)
            build_scene(bpy.context, api, args.texture, trajectory, args.seed, args.relief, noise_seed, args.range)
            folders.append(api.export_dataset(bpy.context, export, overwrite=args.overwrite))
        if args.save_blend:
            bpy.ops.wm.save_as_mainfile(filepath=str(pathlib.Path(args.save_blend).resolve()))
    except api.SonarError as error:
        print(f"fig5: {error}", file=sys.stderr)
        raise SystemExit(1)
    finally:
        api.unregister()
    for folder in folders:
        print(f"fig5: exported {folder}")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
