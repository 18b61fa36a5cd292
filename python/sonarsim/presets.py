"""The sonar presets (renderer/presets/*.json): where they are, which there are, one read."""
import json
import pathlib

from . import description
from .errors import DatasetError

_HERE = pathlib.Path(__file__).resolve().parent


def preset_dir():
    """The presets bundled beside the package (the add-on's zip: sonar_sim/presets), else the checkout's
    renderer/presets."""
    bundled = _HERE.parent / "presets"
    return bundled if bundled.is_dir() and any(bundled.glob("*.json")) else _HERE.parents[1] / "renderer" / "presets"


def list_presets():
    """[(id, display name)] of the presets, sorted by id; unreadable files are skipped."""
    presets = []
    for path in sorted(preset_dir().glob("*.json")):
        try:
            name = json.loads(path.read_text(encoding="utf-8")).get("name", path.stem)
        except (OSError, ValueError, AttributeError):
            continue
        presets.append((path.stem, str(name)))
    return presets


def preset_path(preset_id):
    """The preset's file; an unknown id is a DatasetError listing the known ones."""
    path = preset_dir() / f"{preset_id}.json"
    if not path.is_file():
        ids = ", ".join(i for i, _ in list_presets()) or "none found"
        raise DatasetError(preset_dir(), "", f"unknown sonar preset {preset_id!r} (presets: {ids})")
    return path


def load_preset(preset_id, fields=description.FIELDS):
    """The preset's sonar description, checked (sonarsim.description.load)."""
    return description.load(preset_path(preset_id), fields)
