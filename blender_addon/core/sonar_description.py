"""The sonar description (the renderer's JSON, renderer/presets/*.json) as plain data.

Its fields, defaults, limits, checks and JSON are sonarsim's
(sonarsim.description, from the schema the renderer's parser is tested
against); the Blender properties are built from FIELDS, so a field is
declared once. The add-on's table differs in two places: a new sonar is
named "Sonar", and the seed stops at Blender's integer limit.
"""
import dataclasses

from . import reported, sonarsim

_description = sonarsim.description
INT32_MAX = 2**31 - 1  # Blender's IntProperty limit
MAX_RAYS_PER_FRAME = _description.MAX_RAYS_PER_FRAME
MAX_PIXELS_PER_FRAME = _description.MAX_PIXELS_PER_FRAME
_BLENDER = {"name": {"default": "Sonar"}, "seed": {"maximum": INT32_MAX}}
FIELDS = tuple(dataclasses.replace(f, **_BLENDER.get(f.key, {})) for f in _description.FIELDS)
FIELDS_BY_KEY = {f.key: f for f in FIELDS}
dumps = _description.dumps


def defaults():
    return _description.defaults(FIELDS)


def flatten(description):
    """Nested description -> {flat key: value} for every field."""
    return _description.flatten(description, FIELDS)


def unflatten(flat):
    return _description.unflatten(flat, FIELDS)


def parse(data, source):
    """A JSON object (as loaded) -> a complete, checked description; missing fields take defaults."""
    with reported():
        return _description.parse(data, source, FIELDS)


def check(description, source):
    """Checks between fields and every field's limits (as the renderer does)."""
    with reported():
        _description.check(description, source, FIELDS)


def load_file(path):
    with reported():
        return _description.load(path, FIELDS)


def list_presets():
    """[(id, display name)] of renderer/presets/*.json (sonarsim.presets), sorted by id."""
    return sonarsim.presets.list_presets()


def load_preset(preset_id):
    with reported():
        return sonarsim.presets.load_preset(preset_id, FIELDS)
