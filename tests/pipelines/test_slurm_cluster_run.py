"""slurm_render.py on a real one-node Slurm cluster started here (slurm_cluster.py): an 80-frame dataset as an
array job of 4 shards, byte for byte a local run's; then a task cancelled mid-run, the merge not done, and the
resubmission rendering that shard alone. Needs root, Debian's slurm-wlm and munge, and $SONAR_RENDER; exits 77
(ctest's SKIP_RETURN_CODE) with the reason when any is missing or the daemons cannot run here.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
from slurm_cluster import SlurmCluster, SlurmUnavailable, missing_programs  # noqa: E402

SCRIPT = REPO / "pipelines" / "slurm_render.py"
EXAMPLE = REPO / "examples" / "default"
FRAMES, SHARD = 80, 20  # 4 array tasks
SKIP = 77
# Slow enough frames (~70 ms of CPU each, paper scheme with 8192 rays a beam) that a task can be caught mid-shard.
SONAR = {"rays_per_beam": 8192, "elevation_scheme": "paper", "intensity": {"mode": "normalized", "gain": 700}}
CLUSTER = None


def files(folder):
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).iterdir()) if p.is_file()}


class SlurmRenderRun(unittest.TestCase):
    def setUp(self):
        self.tmp = pathlib.Path(tempfile.mkdtemp(prefix="sonar-slurm-run-"))
        self.addCleanup(shutil.rmtree, self.tmp, ignore_errors=True)
        lines = (EXAMPLE / "poses.csv").read_text().splitlines(keepends=True)
        (self.tmp / "poses.csv").write_text("".join(lines[:FRAMES + 1]))
        (self.tmp / "sonar.json").write_text(json.dumps(SONAR))
        self.inputs = ["--scene", str(EXAMPLE / "scene.gltf"), "--poses", str(self.tmp / "poses.csv"),
                       "--sonar", str(self.tmp / "sonar.json")]
        local = subprocess.run([os.environ["SONAR_RENDER"], *self.inputs, "--out", str(self.tmp / "local"),
                                "--quiet"], capture_output=True, text=True)
        self.assertEqual(local.returncode, 0, local.stderr)
        self.local = files(self.tmp / "local")
        self.out = self.tmp / "cluster"

    def submit(self, *extra):
        return subprocess.run(["/usr/bin/python3", str(SCRIPT), *self.inputs, "--out", str(self.out),
                               "--shard-size", str(SHARD), *extra, "--name", "sonar-test",
                               "--jobs-dir", str(self.tmp / "jobs"), "--partition", CLUSTER.partition,
                               "--time", "10", "--renderer", os.environ["SONAR_RENDER"]],
                              capture_output=True, text=True, env=CLUSTER.env, cwd=self.tmp)

    @staticmethod
    def job_ids(stdout):
        """(array job id or None, merge job id) from slurm_render.py's report."""
        words = {line.split()[0] + " " + line.split()[1]: line.split()[2].rstrip(":")
                 for line in stdout.splitlines() if line.startswith(("array job", "merge job"))}
        return words.get("array job"), words["merge job"]

    def assert_same_as_local(self):
        cluster = files(self.out)
        shard_manifests = {n for n in cluster if n.startswith("manifest_frames_")}
        self.assertEqual(set(cluster) - shard_manifests, set(self.local))
        for name, data in self.local.items():
            self.assertEqual(cluster[name], data, name)

    def test_array_job_then_resubmission_after_a_cancelled_task(self):
        dry = self.submit("--dry-run")
        self.assertEqual(dry.returncode, 0, dry.stderr)
        self.assertIn("--array=0-3", dry.stdout)
        self.assertFalse((self.tmp / "jobs").exists())  # a dry run writes nothing

        # 16 shards of 5 frames need task ids up to 15: beyond this cluster's MaxArraySize, 10.
        small = self.submit("--shard-size", "5")
        self.assertEqual(small.returncode, 1)
        self.assertIn("task id 15 is beyond the cluster's MaxArraySize (10)", small.stderr)

        first = self.submit()
        self.assertEqual(first.returncode, 0, first.stderr)
        self.assertIn("4 shard(s) of up to 20 frames, 0 complete, 4 to render", first.stdout)
        array, merge = self.job_ids(first.stdout)
        # Another submission while these are queued is refused (two tasks would write one shard).
        again = self.submit()
        self.assertEqual(again.returncode, 1)
        self.assertIn("still queued or running", again.stderr)

        # Cancel the last task once its first frame has landed, before its shard is complete.
        last = [self.out / f"frame_{f:06d}.png" for f in range(FRAMES - SHARD, FRAMES)]
        deadline = time.monotonic() + 120
        while not any(p.exists() for p in last):
            self.assertLess(time.monotonic(), deadline, "task 3 landed no frame in 120 s")
            time.sleep(0.01)
        cancel = CLUSTER.client(["scancel", f"{array}_3"])
        self.assertEqual(cancel.returncode, 0, cancel.stderr)
        self.assertTrue(CLUSTER.wait_idle(120), CLUSTER.queue())
        states = CLUSTER.job_states(array)
        self.assertEqual({k: states[k] for k in "012"}, dict.fromkeys("012", "COMPLETED"))
        self.assertEqual(states["3"], "CANCELLED")
        self.assertNotEqual(CLUSTER.job_states(merge)[merge], "COMPLETED")
        self.assertFalse((self.out / "manifest.json").exists())
        # The cancelled shard's manifest lists the frames that landed (SIGTERM: those under way land too).
        shard = json.loads((self.out / "manifest_frames_60-80.json").read_text())
        self.assertIs(shard["complete"], False, "task 3 finished before the cancel")
        landed = {n: (self.out / n).stat() for e in shard["frames"] for n in e["files"]}
        self.assertTrue(0 < len(landed) < SHARD, len(landed))
        print(f"task 3 cancelled with {len(landed)} of its {SHARD} frames landed", file=sys.stderr)

        second = self.submit()
        self.assertEqual(second.returncode, 0, second.stderr)
        self.assertIn("4 shard(s) of up to 20 frames, 3 complete, 1 to render", second.stdout)
        array2, merge2 = self.job_ids(second.stdout)
        self.assertTrue(CLUSTER.wait_idle(120), CLUSTER.queue())
        self.assertEqual(CLUSTER.job_states(array2), {"3": "COMPLETED"})  # the missing shard alone
        self.assertEqual(CLUSTER.job_states(merge2), {merge2: "COMPLETED"},
                         (self.tmp / "jobs" / "logs" / f"merge_{merge2}.log").read_text(errors="replace"))
        logs = sorted(p.name for p in (self.tmp / "jobs" / "logs").glob(f"render_{array2}_*.log"))
        self.assertEqual(logs, [f"render_{array2}_3.log"])
        # The frames of task 3 that landed before the cancel were kept, not rendered again.
        for name, before in landed.items():
            after = (self.out / name).stat()
            self.assertEqual((after.st_ino, after.st_mtime_ns), (before.st_ino, before.st_mtime_ns), name)
        self.assert_same_as_local()

        # Done: a third submission finds nothing to do.
        third = self.submit()
        self.assertEqual(third.returncode, 0, third.stderr)
        self.assertIn("nothing to submit", third.stdout)


def main():
    global CLUSTER
    if os.geteuid() != 0:
        print("SKIP: the Slurm test cluster runs its daemons as root")
        return SKIP
    missing = missing_programs()
    if missing:
        print(f"SKIP: {' '.join(missing)} not installed (apt-get install slurm-wlm munge)")
        return SKIP
    if not os.access(os.environ.get("SONAR_RENDER", ""), os.X_OK):
        print("SKIP: set SONAR_RENDER")
        return SKIP
    started = time.monotonic()
    try:
        CLUSTER = SlurmCluster(max_array_size=10).__enter__()
    except SlurmUnavailable as error:
        print(f"SKIP: no Slurm cluster here: {error}")
        return SKIP
    try:
        print(f"cluster up in {time.monotonic() - started:.1f} s ({CLUSTER.root})")
        result = unittest.main(exit=False, verbosity=2).result
    finally:
        CLUSTER.stop()
    left = CLUSTER.leftover_processes()
    if left:
        print(f"FAIL: processes of the cluster left running: {left}")
        return 1
    print(f"every daemon stopped, no process left; {time.monotonic() - started:.1f} s in all")
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
