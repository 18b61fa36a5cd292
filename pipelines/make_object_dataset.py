"""A labelled object-detection dataset of seeded random scenes: plan, Blender export, sonar-render --labels,
train/val/test split by scene, COCO files per split and a dataset card.

    /usr/bin/python3 pipelines/make_object_dataset.py --out out/objects --scenes 20 --frames 10 --seed 1
    /usr/bin/python3 pipelines/make_object_dataset.py --out out/objects --scenes 20 --frames 10 --seed 1 --resume
    /usr/bin/python3 pipelines/make_object_dataset.py --out out/objects --scenes 200 --export-only   # then Slurm:
    /usr/bin/python3 pipelines/slurm_render.py --objects out/objects --shard-size 100

What each scene holds and where the sonar looks from is drawn from --seed (pipelines/object_scenes.py); the
same command gives the same bytes. Layout of OUT:

    plan.json                          every scene as drawn: seabed, objects, poses (and what the run renders)
    scenes/scene_NNNNN/export/         what Blender exported (scene.gltf, poses.csv, sonar.json)
    scenes/scene_NNNNN/images/         sonar-render --labels: frames, masks, labels_*.json, coco_polar.json
    coco/{train,val,test}_polar.json   the split's frames in one COCO file (and _fan.json with --fan)
    dataset.json, dataset_card.md      classes, counts per split and class, sonar, seeds, version, command
"""
import argparse
import json
import os
import pathlib
import shlex
import shutil
import subprocess
import sys
import time

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO, object_scenes
from pipelines.paper_datasets import SEABED_TEXTURES
from pipelines.progress import Progress
from pipelines.slurm_render import manifest_problem, read_manifest
import sonarsim
import sonarsim.labels
from sonarsim.atomic import write_atomically
from blender_addon.core import SonarError, reported
from blender_addon.core import objects as library

SPLITS = ("train", "val", "test")
PLAN, CARD, CARD_JSON = "plan.json", "dataset_card.md", "dataset.json"
BLENDER_BATCH = 20  # scenes per Blender start
GEOMETRIES = {"polar": "coco_polar.json", "fan": "coco_fan.json"}  # a scene's COCO file of each geometry


def split_fractions(text):
    """'TRAIN:VAL:TEST' shares -> a tuple of three summing to 1, for argparse."""
    try:
        parts = tuple(float(v) for v in text.split(":"))
    except ValueError:
        parts = ()
    if len(parts) != 3 or min(parts) < 0 or abs(sum(parts) - 1.0) > 1e-9 or parts[0] <= 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected TRAIN:VAL:TEST shares summing to 1, train > 0")
    return parts


def assign_splits(count, fractions, seed):
    """{scene index: split}: a permutation of the scenes drawn from the seed, cut into val and test scenes of
    count x share rounded half up each (at least one of each share > 0 when there are 3 scenes or more), the rest train.
    Whole scenes only: the frames of one scene are never in two splits."""
    import random
    order = list(range(count))
    random.Random(object_scenes.derived_seed("objects-split", seed)).shuffle(order)
    sizes = []
    for share in fractions[1:]:
        n = int(count * share + 0.5)
        sizes.append(max(n, 1) if share > 0 and count >= 3 else n)
    val, test = order[:sizes[0]], order[sizes[0]:sizes[0] + sizes[1]]
    return {i: "val" if i in val else "test" if i in test else "train" for i in range(count)}


def make_plan(args):
    """The whole plan (JSON-ready): the options that shape the data, the sonar, the splits and every scene."""
    with reported():
        sonar = sonarsim.presets.load_preset(args.sonar)
    try:
        kinds = object_scenes.available_kinds(args.kinds)
        splits = assign_splits(args.scenes, args.split, args.seed)
        scenes = [object_scenes.plan_scene(args.seed, i, sonar, args.max_objects, args.frames, args.seabeds, kinds)
                  for i in range(args.scenes)]
    except ValueError as error:
        raise SonarError(str(error)) from None
    for scene in scenes:
        scene["split"] = splits[scene["index"]]
    return {"version": object_scenes.PLAN_VERSION, "command": args.command, "seed": args.seed, "scene_count": args.scenes,
            "frames_per_scene": args.frames, "max_objects": args.max_objects, "seabeds": list(args.seabeds),
            "kinds": kinds, "split": list(args.split), "sonar_preset": args.sonar,
            "texture_resolution": args.texture_resolution,
            "render": {"fan": args.fan, "png_compression": args.png_compression, "embree_isa": args.embree_isa},
            "scenes": scenes}


def render_options(plan):
    """sonar-render's options for a scene of the plan (but --input, --out and the run's own)."""
    render = plan["render"]
    return ["--labels", *(["--fan"] if render["fan"] else []), "--png-compression", render["png_compression"],
            "--embree-isa", render["embree_isa"]]


def scene_dirs(out, scene):
    folder = pathlib.Path(out) / "scenes" / scene["name"]
    return folder / "export", folder / "images"


def rendered(images, scene):
    """Whether images/ holds the scene's whole run (manifest.json with every frame and its files)."""
    manifest = read_manifest(images / "manifest.json")
    return manifest is not None and not manifest_problem(str(images), manifest, [p["frame"] for p in scene["poses"]])


def export_scenes(args, plan_path, plan, log):
    """Exports the scenes whose export/ is missing, BLENDER_BATCH scenes per Blender start."""
    todo = [s["index"] for s in plan["scenes"] if not scene_dirs(args.out, s)[0].exists()]
    if not todo:
        return
    bar = Progress("exporting scenes (Blender)", len(todo))
    runs, start = [], todo[0]
    for prev, i in zip(todo, todo[1:] + [None]):
        if i != prev + 1 or prev + 1 - start == BLENDER_BATCH:
            runs.append((start, prev + 1))
            start = i
    for a, b in runs:
        command = [args.blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                   str(REPO / "pipelines" / "object_scenes.py"), "--", "--plan", str(plan_path), "--scenes", f"{a}:{b}"]
        try:
            process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as error:
            raise SonarError(f"cannot run Blender ({args.blender}): {error.strerror or error}") from None
        for line in process.stdout:
            if line.startswith("object_scenes: exported"):
                bar.step(note=pathlib.Path(line.split()[-1]).parent.name)
        stderr = process.stderr.read()
        if process.wait() != 0:
            lines = [x for x in stderr.splitlines() if x.startswith("object_scenes:")]
            raise SonarError(lines[-1] if lines else f"blender failed (exit {process.returncode}):\n{stderr[-2000:]}")
    log(f"exported {len(todo)} scenes")


def render_scenes(args, plan):
    """Renders the scenes not rendered yet (an interrupted run's scene is finished with --resume)."""
    renderer = find_renderer(args.renderer)
    todo = [s for s in plan["scenes"] if not rendered(scene_dirs(args.out, s)[1], s)]
    bar = Progress("rendering scenes (sonar-render --labels)", sum(len(s["poses"]) for s in todo))
    for scene in todo:
        export, images = scene_dirs(args.out, scene)
        extra = render_options(plan) + ["--quiet"] + (["--threads", str(args.threads)] if args.threads else [])
        if images.exists():
            extra.append("--resume")
        with reported():
            sonarsim.programs.render(renderer, export, images, extra_args=extra)
        bar.step(len(scene["poses"]), scene["name"])
    return renderer


def find_renderer(explicit):
    with reported():
        return sonarsim.programs.require("sonar-render", explicit or "")


def _load_json(path):
    with reported():
        return sonarsim.errors.read_json(path)


def write_split_coco(out, plan, split, geometry):
    """coco/<split>_<geometry>.json: the COCO files of the split's scenes as one, written image by image (two
    passes over the scenes: images, then annotations), so memory stays flat in the frame count. Image ids run
    1, 2, ... over the split; file_name is relative to OUT; each image names its scene and frame."""
    coco_name = GEOMETRIES[geometry]
    scenes = [s for s in plan["scenes"] if s["split"] == split]
    target = pathlib.Path(out) / "coco" / f"{split}_{geometry}.json"
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.partial")
    ids, categories = {}, None
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write('{"info": ' + json.dumps({"description": f"{split} split ({geometry} images), "
                                                             "pipelines/make_object_dataset.py",
                                              "seed": plan["seed"], "scenes": [s["name"] for s in scenes]}))
            f.write(', "images": [')
            first = True
            for scene in scenes:
                coco = _load_json(scene_dirs(out, scene)[1] / coco_name)
                categories = coco["categories"] if categories is None else categories
                for image in coco["images"]:
                    ids[(scene["name"], image["id"])] = len(ids) + 1
                    entry = dict(image, id=ids[(scene["name"], image["id"])], scene=scene["name"], frame=image["id"],
                                 file_name=f"scenes/{scene['name']}/images/{image['file_name']}")
                    f.write(("" if first else ", ") + json.dumps(entry))
                    first = False
            f.write('], "annotations": [')
            first, annotation_id = True, 0
            for scene in scenes:
                for annotation in _load_json(scene_dirs(out, scene)[1] / coco_name)["annotations"]:
                    annotation_id += 1
                    entry = dict(annotation, id=annotation_id, image_id=ids[(scene["name"], annotation["image_id"])])
                    f.write(("" if first else ", ") + json.dumps(entry))
                    first = False
            if categories is None:  # a split without scenes: the whole catalogue, as the renderer lists it
                categories = [{"id": i, "name": name, "supercategory": "object"}
                              for i, name in sonarsim.labels.class_catalogue().items()]
            f.write('], "categories": ' + json.dumps(categories) + "}\n")
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target


def count_labels(out, plan):
    """Per split: scenes, frames, objects placed, labelled instances (an object in a frame with pixels), frames
    with at least one label; and the same per class. Counted from the plan and the labels_NNNNNN.json files."""
    counts = {}
    for split in SPLITS:
        scenes = [s for s in plan["scenes"] if s["split"] == split]
        per_class = {}
        totals = {"scenes": len(scenes), "frames": 0, "objects": 0, "annotations": 0, "annotated_frames": 0}
        for scene in scenes:
            for obj in scene["objects"]:
                per_class.setdefault(obj["class"], {"objects": 0, "annotations": 0, "annotated_frames": 0})
                per_class[obj["class"]]["objects"] += 1
                totals["objects"] += 1
            images = scene_dirs(out, scene)[1]
            for pose in scene["poses"]:
                totals["frames"] += 1
                labels = _load_json(images / f"labels_{pose['frame']:06d}.json")
                seen = set()
                for instance in labels["instances"]:
                    per_class.setdefault(instance["class"], {"objects": 0, "annotations": 0, "annotated_frames": 0})
                    per_class[instance["class"]]["annotations"] += 1
                    totals["annotations"] += 1
                    seen.add(instance["class"])
                for name in seen:
                    per_class[name]["annotated_frames"] += 1
                totals["annotated_frames"] += bool(seen)
        counts[split] = dict(totals, classes={k: per_class[k] for k in sorted(per_class)})
    return counts


def project_version():
    """`git describe --always --dirty` of the checkout, else sonarsim's package version."""
    try:
        done = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"], capture_output=True,
                              text=True, timeout=30)
        if done.returncode == 0 and done.stdout.strip():
            return done.stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        pass
    return f"sonarsim {sonarsim.__version__}"


def card_data(out, plan, command, renderer_version):
    sonar = sonarsim.presets.load_preset(plan["sonar_preset"])
    counts = count_labels(out, plan)
    classes = sorted({c for split in counts.values() for c in split["classes"]})
    return {
        "name": pathlib.Path(out).name, "generator": "pipelines/make_object_dataset.py",
        "command": command, "project_version": project_version(), "renderer": renderer_version,
        "seed": plan["seed"], "scenes": plan["scene_count"], "frames_per_scene": plan["frames_per_scene"],
        "max_objects_per_scene": plan["max_objects"], "seabeds": plan["seabeds"], "kinds": plan["kinds"],
        "split_shares": dict(zip(SPLITS, plan["split"])),
        "splits": {split: [s["name"] for s in plan["scenes"] if s["split"] == split] for split in SPLITS},
        "sonar": {"preset": plan["sonar_preset"], "name": sonar["name"], "beams": sonar["beams"],
                  "range_bins": sonar["range_bins"], "range_m": [sonar["range_min_m"], sonar["range_max_m"]],
                  "azimuth_aperture_deg": sonar["azimuth_aperture_deg"],
                  "elevation_aperture_deg": sonar["elevation_aperture_deg"]},
        "seeds": {s["name"]: {"noise": s["noise_seed"], "seabed": s["seabed"]["seed"]} for s in plan["scenes"]},
        "classes": classes, "counts": counts,
        "files": {split: {g: f"coco/{split}_{g}.json" for g in (("polar", "fan") if plan["render"]["fan"]
                                                                 else ("polar",))} for split in SPLITS},
    }


def card_markdown(data):
    lines = [f"# Dataset card: {data['name']}", "",
             f"Seeded random sonar scenes with objects of the add-on's library on random seabeds, rendered with "
             f"`sonar-render --labels` ({data['renderer']}), made by `{data['generator']}` at project version "
             f"`{data['project_version']}`:", "", "    " + data["command"], "",
             *([f"then rendered and finished with `{data['generator']} --out OUT --finish` (or "
                "`pipelines/slurm_render.py --objects OUT`).", ""] if "--export-only" in data["command"] else []),
             f"- seed {data['seed']}: {data['scenes']} scenes of {data['frames_per_scene']} frames, 1 to "
             f"{data['max_objects_per_scene']} objects each; seabeds: {', '.join(data['seabeds'])}; object kinds: "
             f"{', '.join(data['kinds'])}",
             f"- sonar: {data['sonar']['name']} (`{data['sonar']['preset']}`), {data['sonar']['beams']} beams x "
             f"{data['sonar']['range_bins']} range bins, {data['sonar']['azimuth_aperture_deg']:g} x "
             f"{data['sonar']['elevation_aperture_deg']:g} deg, range window {data['sonar']['range_m'][0]:g}-"
             f"{data['sonar']['range_m'][1]:g} m",
             "- split by scene (train/val/test shares " + ":".join(f"{v:g}" for v in data["split_shares"].values())
             + "): no scene has frames in two splits; each scene's seeds (noise, seabed texture) are in "
             "`dataset.json`, everything drawn for it in `plan.json`",
             "- a pixel is an object's when it has an echo and the object gives at least half of it (the "
             "renderer's labels rule); annotations: instances with at least one pixel in a frame", "",
             "| split | scenes | frames | objects | annotations | annotated frames |", "|---|---|---|---|---|---|"]
    for split, c in data["counts"].items():
        lines.append(f"| {split} | {c['scenes']} | {c['frames']} | {c['objects']} | {c['annotations']} | "
                     f"{c['annotated_frames']} |")
    lines += ["", "| class | " + " | ".join(f"{s} objects / annotations / frames" for s in SPLITS) + " |",
              "|---|" + "---|" * len(SPLITS)]
    for name in data["classes"]:
        cells = []
        for split in SPLITS:
            c = data["counts"][split]["classes"].get(name, {"objects": 0, "annotations": 0, "annotated_frames": 0})
            cells.append(f"{c['objects']} / {c['annotations']} / {c['annotated_frames']}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "Files: " + ", ".join(f"`{f}`" for split in data["files"].values() for f in split.values())
              + "; per scene `scenes/<scene>/images/` (frames, `instances_*`, `classes_*`, `shadows_*` masks, "
              "`labels_*.json`, `coco_polar.json`)."]
    return "\n".join(lines) + "\n"


def renderer_version(renderer):
    try:
        return sonarsim.programs.run(renderer, ["--version"]).strip() or "sonar-render"
    except sonarsim.programs.ProgramError:
        return "sonar-render"


def finish(out, plan, renderer):
    """The split COCO files and the dataset card, from the rendered scenes."""
    for split in SPLITS:
        for geometry in (("polar", "fan") if plan["render"]["fan"] else ("polar",)):
            write_split_coco(out, plan, split, geometry)
    data = card_data(out, plan, plan["command"], renderer_version(renderer))
    write_atomically(pathlib.Path(out) / CARD_JSON, json.dumps(data, indent=1) + "\n")
    write_atomically(pathlib.Path(out) / CARD, card_markdown(data))
    return data


def the_command(argv):
    """The command line as typed (from the repository's folder), for the card (without --resume and
    --overwrite: a resumed dataset is the same one)."""
    return shlex.join(["/usr/bin/python3", "pipelines/make_object_dataset.py", *argv])


def parse_args(argv):
    p = argparse.ArgumentParser(prog="make_object_dataset.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="dataset folder")
    p.add_argument("--finish", action="store_true",
                   help="finish OUT from its plan.json and exported scenes (the other options but --renderer and "
                        "--threads are not used): render what is not rendered, then the splits' COCO and the card")
    p.add_argument("--scenes", type=int, default=10, help="number of scenes (default 10)")
    p.add_argument("--frames", type=int, default=10, help="sonar poses per scene (default 10)")
    p.add_argument("--max-objects", type=int, default=4, help="objects per scene: 1 to this (default 4)")
    p.add_argument("--seed", type=int, default=1, help="the dataset's seed (default 1)")
    p.add_argument("--sonar", default="didson300", help="sonar preset (default didson300)")
    p.add_argument("--seabeds", nargs="+", choices=SEABED_TEXTURES, default=list(SEABED_TEXTURES),
                   help="seabed kinds to draw from (default all six)")
    p.add_argument("--kinds", nargs="+", choices=list(library.KINDS), help="object kinds to draw from (default all)")
    p.add_argument("--split", type=split_fractions, default=(0.7, 0.15, 0.15), metavar="TRAIN:VAL:TEST",
                   help="shares of the scenes per split (default 0.7:0.15:0.15)")
    p.add_argument("--texture-resolution", type=int, default=1024,
                   help="texels of a generated seabed's tile (default 1024, as fig5.py)")
    p.add_argument("--fan", action="store_true", help="also Cartesian fan images, masks and COCO")
    p.add_argument("--png-compression", choices=("huffman", "none"), default="huffman")
    p.add_argument("--embree-isa", choices=("auto", "sse2", "sse4.2", "avx", "avx2", "avx512"), default="auto")
    p.add_argument("--threads", type=int, help="renderer threads (default: all cores)")
    p.add_argument("--renderer", help="path of sonar-render")
    p.add_argument("--blender", default="blender")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--overwrite", action="store_true", help="replace an existing dataset in OUT")
    what.add_argument("--resume", action="store_true",
                      help="finish an interrupted run of the same command (same plan): what is missing is made")
    p.add_argument("--export-only", action="store_true",
                   help="plan and export, do not render (then pipelines/slurm_render.py --objects OUT)")
    args = p.parse_args(argv)
    if args.scenes < 1 or args.frames < 1 or args.max_objects < 1 or args.texture_resolution < 8:
        p.error("--scenes, --frames and --max-objects must be at least 1, --texture-resolution at least 8")
    args.out = pathlib.Path(args.out).resolve()
    args.command = the_command([a for a in argv if a not in ("--resume", "--overwrite")])
    return args


def read_plan(out):
    path = pathlib.Path(out) / PLAN
    plan = _load_json(path)
    if not isinstance(plan, dict) or plan.get("version") != object_scenes.PLAN_VERSION:
        raise SonarError(f"{path}: field version: not a plan of this make_object_dataset.py")
    return plan


def prepare(args, plan):
    """Writes OUT/plan.json, or checks it against an existing one (--resume: the same but for the command's
    spelling, which stays the first run's); returns the plan in force."""
    path = args.out / PLAN
    if args.out.exists() and any(args.out.iterdir()):
        if args.overwrite:
            shutil.rmtree(args.out)
        elif not path.is_file():
            raise SonarError(f"{args.out}: exists and holds no {PLAN} (choose another --out, or --overwrite)")
        elif not args.resume:
            raise SonarError(f"{args.out}: a dataset already exists there (--resume to finish it, --overwrite to "
                             "replace it)")
        else:
            existing = read_plan(args.out)
            if dict(existing, command=None) != json.loads(json.dumps(dict(plan, command=None))):
                raise SonarError(f"{path}: the dataset there was made with other options or another version "
                                 "(--overwrite to replace it)")
            return existing
    write_atomically(path, json.dumps(plan, indent=1) + "\n")
    return plan


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    started = time.monotonic()
    try:
        if args.finish:
            plan, exported = read_plan(args.out), started
            missing = [s["name"] for s in plan["scenes"] if not (scene_dirs(args.out, s)[0] / "poses.csv").is_file()]
            if missing:
                raise SonarError(f"{args.out / 'scenes' / missing[0]}: not exported")
            renderer = render_scenes(args, plan)
        else:
            plan = prepare(args, make_plan(args))
            export_scenes(args, args.out / PLAN, plan, log=lambda text: print(f"make_object_dataset: {text}"))
            exported = time.monotonic()
            if args.export_only:
                print(f"make_object_dataset: exported {len(plan['scenes'])} scenes into {args.out}/scenes "
                      f"({exported - started:.0f} s); render them with pipelines/slurm_render.py --objects {args.out}")
                return 0
            renderer = render_scenes(args, plan)
        data = finish(args.out, plan, renderer)
    except (SonarError, sonarsim.DatasetError) as error:
        print(f"make_object_dataset: {error}", file=sys.stderr)
        return 1
    total = data["counts"]
    frames = sum(c["frames"] for c in total.values())
    print(f"make_object_dataset: {len(plan['scenes'])} scenes, {frames} frames, "
          f"{sum(c['annotations'] for c in total.values())} labelled instances in {time.monotonic() - started:.0f} s "
          f"(export {exported - started:.0f} s) -> {args.out / CARD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
