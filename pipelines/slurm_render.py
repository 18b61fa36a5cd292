"""Renders a dataset, or a sweep of datasets, on a Slurm cluster: one array task per shard of frames
(`sonar-render --frames A:B --resume`), then a task that depends on them and merges the shards' manifests.

    /usr/bin/python3 pipelines/slurm_render.py --input out/fig5/export --out out/fig5/images --shard-size 100
    /usr/bin/python3 pipelines/slurm_render.py --paper out/paper --shard-size 200 --partition batch --time 0:30:00
    /usr/bin/python3 pipelines/slurm_render.py --spec sweep.json --dry-run       # prints the sbatch lines
    /usr/bin/python3 pipelines/slurm_render.py --objects out/objects --shard-size 100   # make_object_dataset.py's

Run it again after a failure: the shards whose manifest is complete are not submitted again, the others are
(each finishes only its missing frames), then the merge. Paths are used as given, relative ones from the folder
the command runs in, which is the tasks' working folder too (so the merged manifest.json names the inputs as a
local run from here does). Every node needs the same paths: a shared file system.
"""
import argparse
import json
import os
import pathlib
import shlex
import shutil
import subprocess
import sys

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO, make_dataset
from pipelines.paper_datasets import SEABED_TEXTURES, TRAJECTORIES
from pipelines.reproduce_paper import RANGE_WINDOW_M, dataset_name
import sonarsim
from sonarsim.atomic import write_atomically
from blender_addon.core import SonarError

HERE = REPO / "pipelines"

PLAN = "plan.json"
# Options that the pipeline sets per task, or that would break a resumable, mergeable shard.
RESERVED = ("--out", "--frames", "--resume", "--overwrite", "--threads", "--merge-shards", "--quiet", "-q")
INPUTS = ("input", "scene", "poses", "sonar")


class Dataset:
    """One renderer run to split: its inputs and options (sonar-render's arguments but --out), its output
    folder, and its frame numbers (from the pose CSV)."""

    def __init__(self, name, out, inputs, options, source):
        self.name, self.out, self.inputs, self.options = name, str(out), dict(inputs), list(options)
        for option in self.options:
            if option.split("=", 1)[0] in RESERVED:
                raise SonarError(f"{source}: options: {option} is set by the pipeline for each task")
        if "input" not in self.inputs and not ("scene" in self.inputs and "poses" in self.inputs):
            raise SonarError(f"{source}: needs input (an exported folder) or scene and poses")
        poses = self.inputs.get("poses") or os.path.join(self.inputs["input"], "poses.csv")
        self.frames = [p.frame for p in sonarsim.read_pose_csv(poses)]

    def render_args(self):
        args = []
        for key in INPUTS:
            if key in self.inputs:
                args += [f"--{key}", self.inputs[key]]
        return args + self.options + ["--out", self.out]

    def to_json(self):
        return {"name": self.name, "out": self.out, "inputs": self.inputs, "options": self.options}


def shards(frames, size):
    """[(A, B)]: the frame ranges A <= f < B of consecutive runs of `size` frames of the sorted `frames`."""
    return [(frames[i], frames[min(i + size, len(frames)) - 1] + 1) for i in range(0, len(frames), size)]


def shard_manifest(first, last):
    """The name of the manifest sonar-render --frames first:last writes."""
    return f"manifest_frames_{first}-{last}.json"


def read_manifest(path):
    """A manifest's JSON, or None when it is missing or unreadable (an interrupted run writes none)."""
    try:
        return json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def manifest_problem(out, manifest, frames):
    """Why `manifest` (parsed JSON) does not account for exactly `frames` with their files in `out`, or ''."""
    if not isinstance(manifest, dict) or not isinstance(manifest.get("frames"), list):
        return "no frames list"
    if manifest.get("complete") is False:
        return "the run did not finish (complete: false)"
    listed = [entry.get("frame") if isinstance(entry, dict) else None for entry in manifest["frames"]]
    if listed != list(frames):
        missing = sorted(set(frames) - set(listed))
        return f"frames {missing[:3]}... missing" if missing else "frames other than the trajectory's"
    for entry in manifest["frames"]:
        names = entry.get("files", [])
        for name, size in zip(names, entry.get("bytes", [None] * len(names))):
            path = os.path.join(out, name)
            if not os.path.isfile(path):
                return f"frame {entry['frame']}: {name} missing"
            if size is not None and os.path.getsize(path) != size:
                return f"frame {entry['frame']}: {name} holds {os.path.getsize(path)} bytes, not {size}"
    return ""


def shard_done(out, frames, first, last):
    """Whether the shard first:last of `out` is complete: its manifest says so and lists its frames, whose files
    exist with their recorded sizes. (Shards of another size, from an earlier --shard-size, do not count: their
    frames are kept by sonar-render --resume only within their own shard; --merge-shards takes them in.)"""
    manifest = read_manifest(os.path.join(out, shard_manifest(first, last)))
    return manifest is not None and manifest.get("frame_range") == f"{first}-{last}" and \
        not manifest_problem(out, manifest, [f for f in frames if first <= f < last])


def dataset_done(dataset):
    """Whether the dataset is merged: manifest.json lists every frame and its files."""
    path = os.path.join(dataset.out, "manifest.json")
    if not os.path.exists(path):
        return False
    problem = manifest_problem(dataset.out, read_manifest(path), dataset.frames)
    if problem:
        raise SonarError(f"{path}: {problem} (remove it to merge the shards again)")
    return True


def array_ids(ids):
    """sbatch's --array list of task ids: consecutive ids as ranges, '0-3,7,9-11'."""
    parts, ids = [], sorted(ids)
    start = prev = ids[0]
    for i in ids[1:] + [None]:
        if i is not None and i == prev + 1:
            prev = i
            continue
        parts.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = i
    return ",".join(parts)


def plan_tasks(datasets, size):
    """[(task id, dataset index, A, B)] of every shard of every dataset, and the ids of those not complete,
    and the indices of the datasets to merge."""
    tasks, missing, merge = [], [], []
    for d, dataset in enumerate(datasets):
        ranges = shards(dataset.frames, size)
        if dataset_done(dataset):
            continue
        merge.append(d)
        for first, last in ranges:
            if not shard_done(dataset.out, dataset.frames, first, last):
                missing.append(len(tasks))
            tasks.append((len(tasks), d, first, last))
    return tasks, missing, merge


def render_script(datasets, tasks, renderer):
    """The array job's script: task id -> one shard's sonar-render command."""
    lines = ["#!/bin/bash", "# One shard of frames per array task (pipelines/slurm_render.py).", "set -euo pipefail",
             f"renderer={shlex.quote(renderer)}", 'case "$SLURM_ARRAY_TASK_ID" in']
    for task, d, first, last in tasks:
        args = datasets[d].render_args() + ["--frames", f"{first}:{last}"]
        lines.append(f"  {task}) args=({' '.join(shlex.quote(a) for a in args)}) ;;")
    lines += ['  *) echo "slurm_render: no shard for array task $SLURM_ARRAY_TASK_ID" >&2; exit 1 ;;', "esac",
              'echo "task $SLURM_ARRAY_TASK_ID on $(hostname): sonar-render ${args[*]} --resume"',
              '"$renderer" "${args[@]}" --resume --quiet --threads "${SLURM_CPUS_PER_TASK:-1}"',
              'echo "task $SLURM_ARRAY_TASK_ID done"', ""]
    return "\n".join(lines)


def merge_script(plan_path):
    return "\n".join(["#!/bin/bash",
                      "# Merges the shards of every dataset and checks every frame (pipelines/slurm_render.py).",
                      "set -euo pipefail", f"exec /usr/bin/python3 {shlex.quote(str(HERE / 'slurm_render.py'))} "
                      f"--merge {shlex.quote(str(plan_path))}", ""])


def sbatch_options(args):
    options = []
    for flag, value in (("--partition", args.partition), ("--time", args.time), ("--mem", args.mem)):
        if value:
            options.append(f"{flag}={value}")
    return options + list(args.sbatch_arg)


def last_line(done):
    """A failed command's last line of stderr (Slurm's commands print the cause last), or its exit code."""
    lines = [line.strip() for line in done.stderr.splitlines() if line.strip()]
    return lines[-1] if lines else f"exit code {done.returncode}"


def submit(command):
    """Runs an sbatch --parsable line; returns the job id."""
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SonarError(f"sbatch failed: {last_line(done)}")
    return done.stdout.strip().split(";")[0]


def queued(names):
    """Ids of the jobs named `names` that Slurm still holds (pending, running, ...), from squeue."""
    if not shutil.which("squeue"):
        raise SonarError("squeue not found: submit from a machine with Slurm's client commands")
    done = subprocess.run(["squeue", "--noheader", "--format=%i", f"--name={','.join(names)}"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SonarError(f"squeue failed: {last_line(done)}")
    return done.stdout.split()


def max_array_size():
    """The cluster's MaxArraySize (task ids must be below it), from scontrol show config; None if not shown."""
    done = subprocess.run(["scontrol", "show", "config"], capture_output=True, text=True)
    for line in done.stdout.splitlines():
        key, _, value = line.partition("=")
        if key.strip() == "MaxArraySize" and value.strip().isdigit():
            return int(value.strip())
    return None


def run_submission(args, datasets):
    """Writes the job scripts and the plan into the jobs folder, submits the missing shards and the merge."""
    tasks, missing, merge = plan_tasks(datasets, args.shard_size)
    if not merge:
        print(f"slurm_render: every dataset is merged ({', '.join(d.out for d in datasets)}): nothing to submit")
        for command in args.then:
            print(f"then run: {shlex.join(command)}")
        return 0
    jobs = pathlib.Path(args.jobs_dir).resolve()
    logs = jobs / "logs"
    render_sh, merge_sh, plan = jobs / "render.sh", jobs / "merge.sh", jobs / PLAN
    common = [f"--chdir={os.getcwd()}", *sbatch_options(args)]
    array = array_ids(missing) if missing else ""
    if missing and args.max_running:
        array += f"%{args.max_running}"
    render_line = ["sbatch", "--parsable", f"--job-name={args.name}", f"--array={array}",
                   f"--cpus-per-task={args.cpus_per_task}", f"--output={logs}/render_%A_%a.log", *common,
                   str(render_sh)]
    merge_line = ["sbatch", "--parsable", f"--job-name={args.name}-merge", "--cpus-per-task=1",
                  f"--output={logs}/merge_%j.log", *common, str(merge_sh)]
    done = len(tasks) - len(missing)
    print(f"slurm_render: {len(merge)} dataset(s), {len(tasks)} shard(s) of up to {args.shard_size} frames, "
          f"{done} complete, {len(missing)} to render")
    if args.dry_run:
        if missing:
            print(shlex.join(render_line))
            merge_line[2:2] = ["--dependency=afterok:<array job id>", "--kill-on-invalid-dep=yes"]
        print(shlex.join(merge_line))
        return 0
    held = queued([args.name, f"{args.name}-merge"])
    if held:
        raise SonarError(f"jobs {','.join(held)} named {args.name} are still queued or running (squeue): "
                         "wait for them or scancel them first")
    limit = max_array_size() if missing else None
    if limit is not None and missing[-1] >= limit:
        raise SonarError(f"{len(tasks)} shards: task id {missing[-1]} is beyond the cluster's MaxArraySize "
                         f"({limit}): submit with a larger --shard-size")
    write_atomically(plan, json.dumps({"renderer": args.renderer, "datasets": [datasets[d].to_json() for d in merge],
                                       "frames": [datasets[d].frames for d in merge], "then": args.then},
                                      indent=1) + "\n")
    write_atomically(render_sh, render_script(datasets, tasks, args.renderer))
    write_atomically(merge_sh, merge_script(plan))
    logs.mkdir(parents=True, exist_ok=True)
    if missing:
        array_job = submit(render_line)
        print(f"array job {array_job}: tasks {array}")
        merge_line[2:2] = [f"--dependency=afterok:{array_job}", "--kill-on-invalid-dep=yes"]
    merge_job = submit(merge_line)
    print(f"merge job {merge_job}" + (f" after {array_job}" if missing else ""))
    return 0


def run_merge(plan_path):
    """The merge task: sonar-render --merge-shards on each dataset, then every frame and file checked."""
    plan = read_manifest(plan_path)
    if not isinstance(plan, dict):
        raise SonarError(f"{plan_path}: not a plan written by slurm_render.py")
    for entry, frames in zip(plan["datasets"], plan["frames"]):
        out = entry["out"]
        if not os.path.exists(os.path.join(out, "manifest.json")):
            done = subprocess.run([plan["renderer"], "--merge-shards", "--out", out], capture_output=True, text=True)
            if done.returncode != 0:
                raise SonarError(f"{out}: sonar-render --merge-shards failed: {last_line(done)}")
        problem = manifest_problem(out, read_manifest(os.path.join(out, "manifest.json")), frames)
        if problem:
            raise SonarError(f"{os.path.join(out, 'manifest.json')}: {problem}")
        print(f"{out}: merged, {len(frames)} frames")
    for command in plan.get("then", []):  # e.g. make_object_dataset.py --finish: the splits' COCO and the card
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise SonarError(f"{shlex.join(command)} failed: {last_line(done)}")
        print(done.stdout.strip())
    return 0


def datasets_from_spec(path):
    """The datasets of a spec file: {"name": ..., "datasets": [{"input" | "scene", "poses", "sonar", "out",
    "options": [...], "name"}]}."""
    try:
        spec = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise SonarError(f"{path}: {error.strerror}") from None
    except ValueError as error:
        raise SonarError(f"{path}: not JSON: {error}") from None
    entries = spec.get("datasets") if isinstance(spec, dict) else None
    if not isinstance(entries, list) or not entries:
        raise SonarError(f"{path}: field datasets: expected a non-empty list of datasets")
    datasets = []
    for i, entry in enumerate(entries):
        where = f"{path}: datasets[{i}]"
        if not isinstance(entry, dict):
            raise SonarError(f"{where}: expected an object")
        unknown = sorted(set(entry) - {"name", "out", "options", *INPUTS})
        if unknown:
            raise SonarError(f"{where}: unknown field {unknown[0]}")
        for key in ("out", "name", *INPUTS):
            if key in entry and not isinstance(entry[key], str):
                raise SonarError(f"{where}.{key}: expected a string")
        if "out" not in entry:
            raise SonarError(f"{where}.out: missing")
        options = entry.get("options", [])
        if not isinstance(options, list) or not all(isinstance(o, str) for o in options):
            raise SonarError(f"{where}.options: expected a list of strings")
        datasets.append(Dataset(entry.get("name", f"dataset{i}"), entry["out"],
                                {k: entry[k] for k in INPUTS if k in entry}, options, where))
    return spec.get("name") or pathlib.Path(path).stem, datasets


def export_paper_datasets(work, textures, trajectories, blender):
    """Exports, here, those of the paper's datasets that WORK does not hold yet, as reproduce_paper.py does:
    one Blender start per seabed for its trajectories, the range window 2.5-5 m, each dataset's own seed."""
    for texture in textures:
        todo = [j for j in trajectories
                if not os.path.exists(os.path.join(work, dataset_name(texture, j), "export"))]
        if not todo:
            continue
        window = f"{RANGE_WINDOW_M[0]!r}:{RANGE_WINDOW_M[1]!r}"
        first = make_dataset.parse_args(["--texture", texture, "--trajectory", todo[0], "--range", window,
                                         "--blender", blender,
                                         "--out", os.path.join(work, dataset_name(texture, todo[0]))])
        print(f"slurm_render: exporting {texture} ({', '.join(todo)}) with Blender", flush=True)
        make_dataset.export_with_blender(first, first.out / "export", also=[
            (j, pathlib.Path(work, dataset_name(texture, j), "export").resolve()) for j in todo[1:]])


def paper_datasets(work, textures, trajectories, options):
    """The paper's datasets as reproduce_paper.py lays them out: WORK/<seabed>_<trajectory>/export (exported)
    rendered into .../images."""
    datasets = []
    for texture in textures:
        for trajectory in trajectories:
            folder = os.path.join(work, dataset_name(texture, trajectory))
            export = os.path.join(folder, "export")
            if not os.path.isfile(os.path.join(export, "poses.csv")):
                raise SonarError(f"{export}: not exported (--export exports it here with Blender)")
            datasets.append(Dataset(dataset_name(texture, trajectory), os.path.join(folder, "images"),
                                    {"input": export}, options, export))
    return datasets


def object_datasets(out, options, renderer):
    """The scenes of a dataset exported by make_object_dataset.py --export-only: each scene's export rendered
    into its images/ with the plan's options (--labels, ...), then, after the merge, the splits' COCO files and
    the card (make_object_dataset.py --finish)."""
    from pipelines import make_object_dataset
    plan = make_object_dataset.read_plan(out)
    datasets = []
    for scene in plan["scenes"]:
        export, images = make_object_dataset.scene_dirs(out, scene)
        if not (export / "poses.csv").is_file():
            raise SonarError(f"{export}: not exported (make_object_dataset.py --export-only exports it)")
        datasets.append(Dataset(scene["name"], images, {"input": str(export)},
                                make_object_dataset.render_options(plan) + options, str(export)))
    then = [[sys.executable, str(HERE / "make_object_dataset.py"), "--out", str(pathlib.Path(out).resolve()),
             "--finish", "--renderer", renderer]]
    return pathlib.Path(out).resolve().name, datasets, then


def parse_args(argv):
    if "--" in argv:
        cut = argv.index("--")
        argv, options = argv[:cut], argv[cut + 1:]
    else:
        options = []
    p = argparse.ArgumentParser(prog="slurm_render.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Renderer options (e.g. --exr --fan --seed N) go after '--'.")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--spec", help="a JSON file of datasets (a sweep): {\"datasets\": [{\"input\" or \"scene\", "
                                     "\"poses\", \"sonar\", \"out\", \"options\": [...]}]}")
    what.add_argument("--paper", metavar="WORK", help="the paper's datasets exported under WORK (out/paper)")
    what.add_argument("--objects", metavar="OUT", help="the scenes of an object dataset exported by "
                                                       "make_object_dataset.py --export-only")
    what.add_argument("--input", help="a folder exported by the add-on (scene, poses.csv, sonar.json)")
    what.add_argument("--scene", help="a glTF scene (with --poses and --sonar)")
    what.add_argument("--merge", metavar="PLAN", help=argparse.SUPPRESS)  # what the merge task runs
    p.add_argument("--poses", help="pose CSV (with --scene, or overriding the --input folder's)")
    p.add_argument("--sonar", help="preset id or sonar description JSON (with --scene, or overriding --input's)")
    p.add_argument("--out", help="output folder of a single dataset (--input or --scene)")
    p.add_argument("--textures", nargs="+", choices=SEABED_TEXTURES, default=list(SEABED_TEXTURES),
                   help="with --paper: these seabeds only")
    p.add_argument("--trajectories", nargs="+", choices=TRAJECTORIES, default=list(TRAJECTORIES),
                   help="with --paper: these trajectories only")
    p.add_argument("--export", action="store_true",
                   help="with --paper: first export here, with Blender, the datasets WORK does not hold yet")
    p.add_argument("--blender", default="blender", help="with --export: Blender's executable")
    p.add_argument("--shard-size", type=int, default=100, help="frames per array task (default 100)")
    p.add_argument("--name", help="Slurm job name (default sonar-<dataset or spec name>)")
    p.add_argument("--jobs-dir", help="where the job scripts, plan and task logs go (default slurm/<name>)")
    p.add_argument("--partition")
    p.add_argument("--time", help="each task's time limit (sbatch --time)")
    p.add_argument("--mem", help="each task's memory (sbatch --mem)")
    p.add_argument("--cpus-per-task", type=int, default=1, help="CPUs, and renderer threads, per task (default 1)")
    p.add_argument("--max-running", type=int, help="at most this many tasks at a time (--array=...%%N)")
    p.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                   help="an extra sbatch option for every job, e.g. --sbatch-arg=--account=sonar (repeatable)")
    p.add_argument("--renderer", help="sonar-render as the nodes see it (default the one found here: --renderer, "
                                      "$SONAR_RENDER, PATH, the newest build*/renderer/sonar-render)")
    p.add_argument("--dry-run", action="store_true", help="print the sbatch lines; write and submit nothing")
    args = p.parse_args(argv)
    args.options = options
    if args.merge:
        return args
    if (args.input or args.scene) and not args.out:
        p.error("--out is needed with --input or --scene")
    if args.scene and not (args.poses and args.sonar):
        p.error("--scene needs --poses and --sonar")
    if args.shard_size < 1 or args.cpus_per_task < 1 or (args.max_running is not None and args.max_running < 1):
        p.error("--shard-size, --cpus-per-task and --max-running must be at least 1")
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.merge:
            return run_merge(args.merge)
        args.renderer = args.renderer or make_dataset.find_renderer(None)
        args.then = []
        if args.objects:
            name, datasets, args.then = object_datasets(args.objects, args.options, args.renderer)
        elif args.spec:
            name, datasets = datasets_from_spec(args.spec)
            for dataset in datasets:
                dataset.options += args.options
        elif args.paper:
            if args.export and not args.dry_run:
                export_paper_datasets(args.paper, args.textures, args.trajectories, args.blender)
            name, datasets = "paper", paper_datasets(args.paper, args.textures, args.trajectories, args.options)
        else:
            inputs = {k: getattr(args, k) for k in INPUTS if getattr(args, k)}
            out = pathlib.Path(os.path.abspath(args.out))
            name = out.parent.name if out.name == "images" else out.name  # OUT/images as make_dataset.py lays out
            datasets = [Dataset(name, args.out, inputs, args.options, "command line")]
        args.name = args.name or f"sonar-{name}"
        args.jobs_dir = args.jobs_dir or os.path.join("slurm", args.name)
        return run_submission(args, datasets)
    except (SonarError, sonarsim.DatasetError) as error:
        print(f"slurm_render: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
