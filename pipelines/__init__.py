"""Headless recipes: the paper's datasets and figures, object datasets, Slurm scale-out (pipelines/README.md).

A package of the checkout. Run a pipeline from the repository's folder as a module,

    /usr/bin/python3 -m pipelines.make_dataset --demo

or as a file (`python3 pipelines/make_dataset.py`, `blender -b --python pipelines/fig5.py -- ...`): a
runnable file starts, after its imports of pathlib and sys, with this bootstrap, after which `pipelines` and
`blender_addon` import as they do with -m (neither Python nor Blender puts the repository on the path for a file):

    if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
        sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

Importing the package puts the checkout's python/ first on the path, so `sonarsim` is the checkout's, as the
add-on's is (blender_addon/core). What pipelines share with the add-on lives there: finding and running
sonar-render and sonar-register (sonarsim.programs), the presets (sonarsim.presets), atomic writes
(sonarsim.atomic).
"""
import pathlib
import sys

if str(pathlib.Path(__file__).resolve().parents[1] / "python") not in sys.path:
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python"))

import sonarsim.atomic  # noqa: F401
import sonarsim.presets  # noqa: F401
import sonarsim.programs  # noqa: F401

REPO = pathlib.Path(__file__).resolve().parents[1]
