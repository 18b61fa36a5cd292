"""What a Slurm array job costs against one local run, side by side in one run: the bundled example's 300 frames
(didson300) rendered by `sonar-render --threads N` here, then by slurm_render.py on a one-node cluster started
here (slurm_cluster.py) as shards of --shard-size frames, one CPU a task, until the merge is done.

    /usr/bin/python3 tests/pipelines/bench_slurm.py [--shard-size 50] [--renderer build/renderer/sonar-render]

Needs root, slurm-wlm and munge. Prints wall-clock seconds of each and their ratio.
"""
import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
from slurm_cluster import SlurmCluster  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--shard-size", type=int, default=50)
    p.add_argument("--renderer", default=str(REPO / "build" / "renderer" / "sonar-render"))
    args = p.parse_args()
    example = REPO / "examples" / "default"
    inputs = ["--scene", str(example / "scene.gltf"), "--poses", str(example / "poses.csv"), "--sonar", "didson300"]
    threads = os.cpu_count()
    with tempfile.TemporaryDirectory() as tmp, SlurmCluster() as cluster:
        tmp = pathlib.Path(tmp)
        started = time.monotonic()
        subprocess.run([args.renderer, *inputs, "--out", str(tmp / "local"), "--threads", str(threads), "-q"],
                       check=True)
        local = time.monotonic() - started
        started = time.monotonic()
        done = subprocess.run(["/usr/bin/python3", str(REPO / "pipelines" / "slurm_render.py"), *inputs,
                               "--out", str(tmp / "cluster"), "--shard-size", str(args.shard_size),
                               "--jobs-dir", str(tmp / "jobs"), "--renderer", args.renderer],
                              capture_output=True, text=True, env=cluster.env, cwd=tmp, check=True)
        submitted = time.monotonic() - started
        cluster.wait_idle(600)
        slurm = time.monotonic() - started
        tasks = len(list((tmp / "jobs" / "logs").glob("render_*.log")))
        merged = (tmp / "cluster" / "manifest.json").read_bytes() == (tmp / "local" / "manifest.json").read_bytes()
        load = os.getloadavg()[0]
    print(done.stdout.strip())
    print(f"local sonar-render --threads {threads}: {local:.2f} s; Slurm, {tasks} tasks of {args.shard_size} frames "
          f"(1 CPU each) and the merge: {slurm:.2f} s (submission {submitted:.2f} s); ratio {slurm / local:.1f}; "
          f"manifest.json {'identical' if merged else 'DIFFERENT'}; load average {load:.1f}")
    return 0 if merged else 1


if __name__ == "__main__":
    sys.exit(main())
