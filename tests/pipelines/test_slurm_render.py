"""slurm_render.py without a cluster: shards, array lists, which shards are complete, the task script's
commands, the spec file's errors and the dry run's sbatch lines (the cluster run: test_slurm_cluster_run.py)."""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines import slurm_render  # noqa: E402
from pipelines.slurm_render import SonarError, array_ids, shards  # noqa: E402

SCRIPT = REPO / "pipelines" / "slurm_render.py"
HEADER = "frame,time_s,x,y,z,qw,qx,qy,qz\n"


def write_poses(path, frames):
    path.write_text(HEADER + "".join(f"{f},{f / 10},0,0,1,1,0,0,0\n" for f in frames))


def write_shard(out, frames, first, last, complete=True):
    """What sonar-render --frames first:last leaves: its frames' PNGs and its manifest."""
    out.mkdir(parents=True, exist_ok=True)
    entries = []
    for f in frames:
        if first <= f < last:
            entries.append({"frame": f, "time_s": f / 10, "files": [f"frame_{f:06d}.png"], "bytes": [3]})
            (out / f"frame_{f:06d}.png").write_bytes(b"png")
    (out / f"manifest_frames_{first}-{last}.json").write_text(
        json.dumps({"frame_range": f"{first}-{last}", "complete": complete, "frames": entries}))


class ShardsTest(unittest.TestCase):
    def test_consecutive_frames_in_shards_of_the_size_and_a_shorter_last(self):
        self.assertEqual(shards(list(range(10)), 4), [(0, 4), (4, 8), (8, 10)])
        self.assertEqual(shards(list(range(10)), 10), [(0, 10)])
        self.assertEqual(shards(list(range(10)), 25), [(0, 10)])

    def test_sparse_frame_numbers_are_counted_not_spanned(self):
        # Frames 1, 3, ..., 9 two at a time: 1:4 holds 1 and 3, 5:8 holds 5 and 7, 9:10 holds 9.
        self.assertEqual(shards([1, 3, 5, 7, 9], 2), [(1, 4), (5, 8), (9, 10)])

    def test_array_lists_join_consecutive_ids(self):
        self.assertEqual(array_ids([0, 1, 2, 3]), "0-3")
        self.assertEqual(array_ids([3]), "3")
        self.assertEqual(array_ids([8, 7, 5, 0, 1, 2]), "0-2,5,7-8")


class CompletenessTest(unittest.TestCase):
    def setUp(self):
        self.tmp = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(lambda: subprocess.run(["rm", "-rf", str(self.tmp)]))
        write_poses(self.tmp / "poses.csv", range(10))
        self.out = self.tmp / "out"
        self.dataset = slurm_render.Dataset("d", self.out, {"scene": "s.gltf", "poses": str(self.tmp / "poses.csv"),
                                                            "sonar": "didson300"}, [], "test")

    def test_a_shard_is_done_when_its_manifest_lists_its_frames_and_their_files_exist(self):
        write_shard(self.out, range(10), 0, 4)
        self.assertTrue(slurm_render.shard_done(str(self.out), range(10), 0, 4))
        (self.out / "frame_000002.png").unlink()
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 0, 4))

    def test_an_interrupted_shard_is_not_done(self):
        write_shard(self.out, [4, 5], 4, 8, complete=False)  # killed after two frames landed
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 4, 8))
        (self.out / "manifest_frames_4-8.json").unlink()
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 4, 8))
        (self.out / "manifest_frames_4-8.json").write_text('{"frames": [')  # not a manifest
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 4, 8))

    def test_a_manifest_of_other_frames_or_sizes_does_not_count(self):
        write_shard(self.out, [4, 5, 6], 4, 8)  # frame 7 missing from the list
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 4, 8))
        write_shard(self.out, range(10), 4, 8)
        (self.out / "frame_000005.png").write_bytes(b"pn")  # not the size the manifest recorded
        self.assertFalse(slurm_render.shard_done(str(self.out), range(10), 4, 8))

    def test_resubmission_plans_only_the_incomplete_shards(self):
        write_shard(self.out, range(10), 0, 4)
        write_shard(self.out, range(10), 8, 10)
        tasks, missing, merge = slurm_render.plan_tasks([self.dataset], 4)
        self.assertEqual(tasks, [(0, 0, 0, 4), (1, 0, 4, 8), (2, 0, 8, 10)])
        self.assertEqual((missing, merge), ([1], [0]))

    def test_a_merged_dataset_is_left_alone_and_a_wrong_merge_is_an_error(self):
        write_shard(self.out, range(10), 0, 10)
        (self.out / "manifest.json").write_text((self.out / "manifest_frames_0-10.json").read_text())
        self.assertEqual(slurm_render.plan_tasks([self.dataset], 4), ([], [], []))
        (self.out / "frame_000009.png").unlink()
        with self.assertRaisesRegex(SonarError, r"manifest.json: frame 9: frame_000009.png missing"):
            slurm_render.plan_tasks([self.dataset], 4)

    def test_shards_of_another_size_do_not_count(self):
        write_shard(self.out, range(10), 0, 5)
        self.assertEqual(slurm_render.plan_tasks([self.dataset], 4)[1], [0, 1, 2])


class ScriptsTest(unittest.TestCase):
    def test_each_task_runs_its_shard_with_resume_and_its_cpus(self):
        with tempfile.TemporaryDirectory() as tmp:
            tmp = pathlib.Path(tmp)
            write_poses(tmp / "poses.csv", range(5))
            fake = tmp / "fake render"
            fake.write_text('#!/bin/bash\nprintf "%s\\n" "$@"\n')
            fake.chmod(0o755)
            d = slurm_render.Dataset("d", tmp / "out dir", {"scene": "a b.gltf", "poses": str(tmp / "poses.csv"),
                                                            "sonar": "didson300"}, ["--seed", "7"], "test")
            tasks, _missing, _merge = slurm_render.plan_tasks([d], 2)
            script = tmp / "render.sh"
            script.write_text(slurm_render.render_script([d], tasks, str(fake)))
            env = dict(os.environ, SLURM_ARRAY_TASK_ID="2", SLURM_CPUS_PER_TASK="3")
            done = subprocess.run(["bash", str(script)], capture_output=True, text=True, env=env)
            self.assertEqual(done.returncode, 0, done.stderr)
            args = done.stdout.splitlines()[1:-1]  # between the task's two log lines
            self.assertEqual(args, ["--scene", "a b.gltf", "--poses", str(tmp / "poses.csv"), "--sonar", "didson300",
                                    "--seed", "7", "--out", str(tmp / "out dir"), "--frames", "4:5", "--resume",
                                    "--quiet", "--threads", "3"])
            env["SLURM_ARRAY_TASK_ID"] = "3"  # no such shard
            done = subprocess.run(["bash", str(script)], capture_output=True, text=True, env=env)
            self.assertEqual(done.returncode, 1)
            self.assertIn("no shard for array task 3", done.stderr)


class CommandLineTest(unittest.TestCase):
    def setUp(self):
        self.tmp = pathlib.Path(tempfile.mkdtemp())
        self.addCleanup(lambda: subprocess.run(["rm", "-rf", str(self.tmp)]))
        write_poses(self.tmp / "poses.csv", range(10))

    def run_script(self, *args):
        return subprocess.run(["/usr/bin/python3", str(SCRIPT), "--renderer", "/nodes/bin/sonar-render", *args],
                              capture_output=True, text=True, cwd=self.tmp)

    def spec(self, datasets):
        (self.tmp / "sweep.json").write_text(json.dumps({"datasets": datasets}))
        return self.run_script("--spec", "sweep.json", "--dry-run")

    def test_dry_run_prints_the_array_and_the_dependent_merge_and_writes_nothing(self):
        write_shard(self.tmp / "out", range(10), 4, 8)
        done = self.run_script("--scene", "s.gltf", "--poses", "poses.csv", "--sonar", "didson300", "--out", "out",
                               "--shard-size", "4", "--partition", "gpu", "--time", "0:10:00", "--max-running", "2",
                               "--sbatch-arg=--account=sonar", "--dry-run")
        self.assertEqual(done.returncode, 0, done.stderr)
        lines = done.stdout.splitlines()
        self.assertIn("3 shard(s) of up to 4 frames, 1 complete, 2 to render", lines[0])
        self.assertIn("--array=0,2%2", lines[1])
        for option in ("--partition=gpu", "--time=0:10:00", "--account=sonar", "--cpus-per-task=1",
                       f"--chdir={self.tmp}"):
            self.assertIn(option, lines[1])
            self.assertIn(option, lines[2])
        self.assertIn("--dependency=afterok:<array job id>' --kill-on-invalid-dep=yes", lines[2])
        self.assertEqual(sorted(p.name for p in self.tmp.iterdir()), ["out", "poses.csv"])

    def test_spec_errors_name_the_file_and_field(self):
        cases = [({"input": "x"}, "sweep.json: datasets[1].out: missing"),
                 ({"out": "o", "poses": "poses.csv", "scene": "s", "colour": 1}, "datasets[1]: unknown field colour"),
                 ({"out": "o", "poses": "poses.csv", "scene": "s", "options": "--exr"},
                  "datasets[1].options: expected a list of strings"),
                 ({"out": "o", "poses": "poses.csv", "scene": "s", "options": ["--frames=1:2"]},
                  "datasets[1]: options: --frames=1:2 is set by the pipeline"),
                 ({"out": "o", "sonar": "didson300"},
                  "datasets[1]: needs input (an exported folder) or scene and poses"),
                 ({"out": "o", "scene": "s", "poses": "nowhere.csv"}, "nowhere.csv")]
        good = {"out": "a", "scene": "s.gltf", "poses": "poses.csv", "sonar": "didson300"}
        for entry, message in cases:
            done = self.spec([good, entry])
            self.assertEqual(done.returncode, 1, entry)
            self.assertEqual(len(done.stderr.splitlines()), 1, done.stderr)
            self.assertIn(message, done.stderr)

    def test_a_sweep_is_one_array_over_every_datasets_shards(self):
        write_poses(self.tmp / "short.csv", range(3))
        done = self.spec([{"out": "a", "scene": "s.gltf", "poses": "poses.csv", "sonar": "didson300"},
                          {"out": "b", "scene": "s.gltf", "poses": "short.csv", "sonar": "didson300"}])
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("2 dataset(s), 2 shard(s) of up to 100 frames, 0 complete, 2 to render", done.stdout)
        self.assertIn("--array=0-1 ", done.stdout)


if __name__ == "__main__":
    unittest.main()
