"""Where the add-on finds the files it shares with the rest of the project.

Run from the repository, the add-on reads renderer/presets/ and textures/
directly, so a preset is defined once. The installable zip (build_zip.py)
carries copies of them inside the package.
"""
import importlib
import pathlib
import sys

PACKAGE_DIR = pathlib.Path(__file__).resolve().parents[1]
REPO_DIR = PACKAGE_DIR.parent


def preset_dir():
    from . import sonarsim
    return sonarsim.presets.preset_dir()


def textures_module():
    """The seabed texture package: bundled in the zip, else the repository's textures/."""
    if (PACKAGE_DIR / "textures" / "__init__.py").is_file():
        return importlib.import_module(__package__.rpartition(".")[0] + ".textures")
    if str(REPO_DIR) not in sys.path:
        sys.path.append(str(REPO_DIR))
    return importlib.import_module("textures")
