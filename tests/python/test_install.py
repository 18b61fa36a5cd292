"""python/ installs with pip into a fresh virtual environment, offline (no package index), and imports."""
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import unittest

SOURCE = pathlib.Path(__file__).resolve().parents[2] / "python"


class Install(unittest.TestCase):
    def test_pip_install_without_network(self):
        with tempfile.TemporaryDirectory(prefix="sonarsim_install_") as tmp:
            tmp = pathlib.Path(tmp)
            # A copy: pip builds in the source folder, which stays clean.
            source = shutil.copytree(SOURCE, tmp / "src", ignore=shutil.ignore_patterns("build", "*.egg-info",
                                                                                         "__pycache__"))
            subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(tmp / "env")], check=True)
            python = tmp / "env" / "bin" / "python"
            env = dict(os.environ, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
            done = subprocess.run([str(python), "-m", "pip", "install", "-q", "."], cwd=source, env=env,
                                  capture_output=True, text=True)
            self.assertEqual(done.returncode, 0, done.stderr)
            shown = subprocess.run([str(python), "-c", "import sonarsim; print(sonarsim.__file__); "
                                    "print(sonarsim.SonarGeometry({'azimuth_aperture_deg': 30, "
                                    "'elevation_aperture_deg': 14, 'beams': 8, 'rays_per_beam': 4, 'range_bins': 10, "
                                    "'range_min_m': 0, 'range_max_m': 5, 'seed': 1}).bin_row(5.0))"],
                                   cwd=tmp, capture_output=True, text=True, check=True).stdout.split()
            self.assertTrue(shown[0].startswith(str(tmp / "env")), shown[0])
            self.assertEqual(shown[1], "0")


if __name__ == "__main__":
    unittest.main()
