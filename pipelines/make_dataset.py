"""One command, one dataset of the paper's Fig. 5 scenario: Blender headless, then sonar-render.

    /usr/bin/python3 pipelines/make_dataset.py --texture perlin_high --trajectory alternating --out out/fig5
    /usr/bin/python3 pipelines/make_dataset.py --demo          # the README's demo (Gaussian seabed, trajectory 2)

OUT/export holds what Blender exported (scene.gltf, poses.csv, sonar.json);
OUT/images holds the renderer's output (frame_NNNNNN.png, poses_gt.csv, ...).
Each dataset has its own noise seed, derived from (texture, trajectory, texture
seed) by paper_datasets.noise_seed, unless --noise-seed N.
"""
import argparse
import pathlib
import subprocess
import sys
import time

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO
from pipelines.paper_datasets import NOISE_SEED_MAX, SEABED_TEXTURES, TRAJECTORIES, noise_seed, range_window
import sonarsim
from blender_addon.core import SonarError, reported

HERE = REPO / "pipelines"
# The README's demo: trajectory 2 over the Gaussian seabed, all 300 frames (well under a minute on 2 cores).
DEMO = {"texture": "gaussian", "trajectory": "xy", "out": REPO / "out" / "demo"}


def find_renderer(explicit):
    """--renderer, $SONAR_RENDER, PATH, then the newest of the project's build*/renderer/sonar-render
    (sonarsim.programs); raises SonarError."""
    with reported():
        return sonarsim.programs.require("sonar-render", explicit or "")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--demo", action="store_true", help="the default demo dataset, into out/demo")
    p.add_argument("--texture", choices=SEABED_TEXTURES, default="gaussian")
    p.add_argument("--trajectory", choices=TRAJECTORIES, default="xy")
    p.add_argument("--seed", type=int, default=1, help="seed of a generated seabed texture")
    p.add_argument("--noise-seed", type=int,
                   help="the renderer's noise seed (default: the dataset's own, from texture, trajectory and --seed)")
    p.add_argument("--relief", type=float, default=0.0,
                   help="macro-texture: std (m) of a seabed height relief from the same noise (generated seabeds)")
    p.add_argument("--range", type=range_window, metavar="MIN:MAX",
                   help="the sonar's range window in metres (default the preset's, 0:5)")
    p.add_argument("--out", help="dataset folder (default out/fig5_<texture>_<trajectory>)")
    p.add_argument("--limit", type=int, help="render only the first N frames (all are exported)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset")
    p.add_argument("--renderer", help="path of sonar-render")
    p.add_argument("--blender", default="blender")
    p.add_argument("--threads", type=int, help="renderer threads (default: all cores)")
    p.add_argument("--exr", action="store_true", help="also write the multi-layer EXR ground truth")
    p.add_argument("--fan", action="store_true", help="also write Cartesian fan images")
    p.add_argument("--png-compression", choices=("huffman", "none"), default="huffman",
                   help="PNG compression: huffman (smaller files) or none (stored, faster to write)")
    p.add_argument("--embree-isa", choices=("auto", "sse2", "sse4.2", "avx", "avx2", "avx512"), default="auto",
                   help="cap on Embree's instruction set, so that machines with different CPUs render alike")
    args = p.parse_args(argv)
    if args.demo:
        args.texture, args.trajectory = DEMO["texture"], DEMO["trajectory"]
        args.out = args.out or str(DEMO["out"])
    args.out = pathlib.Path(args.out or REPO / "out" / f"fig5_{args.texture}_{args.trajectory}").resolve()
    if args.limit is not None and args.limit < 1:
        p.error("--limit must be at least 1")
    if args.noise_seed is None:
        args.noise_seed = noise_seed(args.texture, args.trajectory, args.seed)
    elif not 0 <= args.noise_seed <= NOISE_SEED_MAX:
        p.error(f"--noise-seed must be between 0 and {NOISE_SEED_MAX}")
    return args


def export_with_blender(args, export_dir, also=()):
    """Blender exports args' dataset into export_dir, then the same seabed on each (trajectory, folder) of
    `also` (each with its dataset's own noise seed). Raises SonarError."""
    command = [args.blender, "-b", "--factory-startup", "--python-exit-code", "1",
               "--python", str(HERE / "fig5.py"), "--", "--texture", args.texture, "--trajectory", args.trajectory,
               "--seed", str(args.seed), "--noise-seed", str(args.noise_seed), "--export", str(export_dir)]
    if args.overwrite:
        command.append("--overwrite")
    if args.relief:
        command += ["--relief", str(args.relief)]
    if args.range:
        command += ["--range", f"{args.range[0]!r}:{args.range[1]!r}"]
    for trajectory, folder in also:
        command += ["--also", f"{trajectory}={folder}"]
    try:
        done = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise SonarError(f"cannot run Blender ({args.blender}): {error.strerror or error}") from None
    if done.returncode != 0:
        lines = [line for line in (done.stderr + done.stdout).splitlines() if line.startswith("fig5:")]
        raise SonarError(lines[-1] if lines else f"blender failed (exit {done.returncode}):\n{done.stderr[-2000:]}")


def build_dataset(args, log=print, exported=False):
    """Exports args' dataset with Blender (unless `exported`: OUT/export is already written) and renders it;
    returns (frames rendered, {"export": s, "render": s}), wall-clock seconds of each step. Raises SonarError."""
    renderer = find_renderer(args.renderer)
    export_dir, images_dir = args.out / "export", args.out / "images"
    if not args.overwrite and ((export_dir.exists() and not exported) or images_dir.exists()):
        raise SonarError(f"{args.out}: a dataset already exists there (--overwrite to replace it)")
    started = time.monotonic()
    if not exported:
        log(f"building the Fig. 5 scene ({args.texture} seabed, {args.trajectory} trajectory, "
            f"noise seed {args.noise_seed}) in Blender...")
        export_with_blender(args, export_dir)
    export_done = time.monotonic()
    frames = [p.frame for p in sonarsim.read_pose_csv(export_dir / "poses.csv")]
    window = (frames[0], frames[0] + args.limit) if args.limit else None
    extra = [flag for flag, on in (("--overwrite", args.overwrite), ("--exr", args.exr), ("--fan", args.fan)) if on]
    if args.threads:
        extra += ["--threads", str(args.threads)]
    extra += ["--png-compression", args.png_compression, "--embree-isa", args.embree_isa]
    count = len(frames) if window is None else min(args.limit, len(frames))
    log(f"rendering {count} of {len(frames)} frames with {renderer}...")
    with reported():
        sonarsim.programs.render(renderer, export_dir, images_dir, frames=window, extra_args=["--quiet", *extra])
    return count, {"export": export_done - started, "render": time.monotonic() - export_done}


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        count, _seconds = build_dataset(args)
    except (SonarError, sonarsim.DatasetError) as error:
        print(f"make_dataset: {error}", file=sys.stderr)
        return 1
    images_dir = args.out / "images"
    print(f"sonar images: {images_dir}/frame_*.png ({count} frames; ground truth poses: {images_dir}/poses_gt.csv)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
