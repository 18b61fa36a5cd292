"""Each of the paper's datasets gets its own noise seed (no Blender, no renderer)."""
import hashlib
import itertools
import pathlib
import sys
import unittest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from pipelines import make_dataset, paper_datasets  # noqa: E402


class NoiseSeedTest(unittest.TestCase):
    def test_the_documented_hash(self):
        # pipelines/README.md: the first 4 bytes of SHA-256("texture:trajectory:seed"), big-endian, top bit cleared.
        digest = hashlib.sha256(b"perlin_high:alternating:3").digest()
        expected = ((digest[0] & 0x7F) << 24) | (digest[1] << 16) | (digest[2] << 8) | digest[3]
        self.assertEqual(paper_datasets.noise_seed("perlin_high", "alternating", 3), expected)

    def test_different_datasets_different_seeds(self):
        seeds = {}
        for texture, trajectory, texture_seed in itertools.product(paper_datasets.SEABED_TEXTURES,
                                                                   paper_datasets.TRAJECTORIES, (1, 2)):
            seed = paper_datasets.noise_seed(texture, trajectory, texture_seed)
            self.assertTrue(0 <= seed <= paper_datasets.NOISE_SEED_MAX)
            seeds[(texture, trajectory, texture_seed)] = seed
        self.assertEqual(len(set(seeds.values())), len(seeds))   # the 18 datasets, with two texture seeds each
        self.assertNotIn(1, seeds.values())                      # none falls back on the old shared seed

    def test_same_dataset_same_seed(self):
        self.assertEqual(paper_datasets.noise_seed("gaussian", "xy", 1), paper_datasets.noise_seed("gaussian", "xy", 1))

    def test_make_dataset_default_and_override(self):
        args = make_dataset.parse_args(["--texture", "photo_mud", "--trajectory", "rotation", "--seed", "4"])
        self.assertEqual(args.noise_seed, paper_datasets.noise_seed("photo_mud", "rotation", 4))
        self.assertEqual(make_dataset.parse_args(["--texture", "photo_mud", "--noise-seed", "77"]).noise_seed, 77)
        self.assertEqual(make_dataset.parse_args(["--noise-seed", "0"]).noise_seed, 0)
        demo = make_dataset.parse_args(["--demo"])
        self.assertEqual(demo.noise_seed, paper_datasets.noise_seed("gaussian", "xy", 1))
        for bad in ("-1", str(2**31)):
            with self.assertRaises(SystemExit):
                make_dataset.parse_args(["--noise-seed", bad])


if __name__ == "__main__":
    unittest.main()
