"""Blender-free parts of the add-on (importable with any Python 3 with numpy).

The pose CSV and the sonar description are read and written through sonarsim
(python/sonarsim), the project's one Python reader of those formats: the
add-on's zip carries a copy of it as sonar_sim/sonarsim (build_zip.py); run
from the checkout, the add-on takes the checkout's python/sonarsim.
"""
import contextlib
import importlib
import pathlib
import sys

try:
    from .. import sonarsim  # the installed add-on: its own copy
except ImportError:
    _CHECKOUT = pathlib.Path(__file__).resolve().parents[2] / "python"
    if (_CHECKOUT / "sonarsim").is_dir() and str(_CHECKOUT) not in sys.path:
        sys.path.insert(0, str(_CHECKOUT))
    import sonarsim
# What the add-on shares with the pipelines: the presets, finding and running the renderer, atomic writes.
importlib.import_module(".presets", sonarsim.__name__)
importlib.import_module(".programs", sonarsim.__name__)
importlib.import_module(".atomic", sonarsim.__name__)


class SonarError(Exception):
    """A problem the artist can fix; shown as a Blender report, never a traceback."""


@contextlib.contextmanager
def reported():
    """sonarsim's errors (a file or field the artist can fix) as SonarError."""
    try:
        yield
    except (sonarsim.DatasetError, sonarsim.programs.ProgramError) as error:
        raise SonarError(str(error)) from None
