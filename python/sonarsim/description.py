"""The sonar description (the renderer's JSON: renderer/presets/*.json, a run's sonar.json) as plain data.

FIELDS lists every field with its default, limits and title, as the schema
sonar_description.schema.json gives them (the renderer's parser is tested
against that schema). parse() turns a loaded JSON object into a complete,
checked description (missing fields take their defaults), with the checks
between fields the renderer makes; dumps() writes one. Plain Python: no
numpy, so that the Blender add-on reads and writes descriptions through it.
"""
from dataclasses import dataclass
import json
import math
import pathlib

from .errors import DatasetError, read_json

SCHEMA = json.loads((pathlib.Path(__file__).with_name("sonar_description.schema.json")).read_text(encoding="utf-8"))
# The renderer's per-frame limits: beams * azimuth_samples * rays_per_beam rays, beams * range_bins pixels.
MAX_RAYS_PER_FRAME = SCHEMA["x-max-rays-per-frame"]
MAX_PIXELS_PER_FRAME = SCHEMA["x-max-pixels-per-frame"]


@dataclass(frozen=True)
class Field:
    path: tuple          # JSON path, e.g. ("noise", "gaussian_std")
    kind: str            # "string", "float", "int", "enum" or "floats" (a list of numbers)
    default: object
    label: str           # the schema's title
    minimum: float = None
    maximum: float = None
    items: tuple = ()    # enum values
    exclusive: bool = False  # minimum/maximum excluded

    @property
    def key(self):       # flat name (the add-on's Blender properties)
        return "_".join(self.path)

    @property
    def dotted(self):    # the renderer's name in its messages
        return ".".join(self.path)


_KINDS = {"string": "string", "number": "float", "integer": "int", "array": "floats"}


def _field(path, spec):
    exclusive = "exclusiveMinimum" in spec or "exclusiveMaximum" in spec
    low, high = ("exclusiveMinimum", "exclusiveMaximum") if exclusive else ("minimum", "maximum")
    kind = "enum" if "enum" in spec else _KINDS[spec["type"]]
    default = tuple(spec["default"]) if kind == "floats" else spec["default"]
    return Field(path, kind, default, spec["title"], spec.get(low), spec.get(high), tuple(spec.get("enum", ())),
                 exclusive)


def _leaves(properties, prefix=()):
    for key, spec in properties.items():
        if spec.get("type") == "object":
            yield from _leaves(spec["properties"], prefix + (key,))
        else:
            yield _field(prefix + (key,), spec)


FIELDS = tuple(_leaves(SCHEMA["properties"]))


def _fail(source, field, message):
    raise DatasetError(source, f"field {field}", message)


def check_value(field, value, source):
    """The value of one field, checked against its kind and limits (ints and floats as Python's)."""
    if field.kind == "string":
        if not isinstance(value, str):
            _fail(source, field.dotted, f"must be a string, got {value!r}")
        return value
    if field.kind == "floats":
        if not isinstance(value, (list, tuple)):
            _fail(source, field.dotted, f"must be an array of numbers, got {value!r}")
        for i, x in enumerate(value):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                _fail(source, f"{field.dotted}[{i}]", f"must be a number, got {x!r}")
            if not math.isfinite(x):
                _fail(source, f"{field.dotted}[{i}]", f"must be finite, got {x!r}")
        return [float(x) for x in value]
    if field.kind == "enum":
        if value not in field.items:
            _fail(source, field.dotted, f"must be one of {', '.join(field.items)}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(source, field.dotted, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        _fail(source, field.dotted, f"must be finite, got {value!r}")
    if field.kind == "int":
        if value != int(value):
            _fail(source, field.dotted, f"must be an integer, got {value!r}")
        value = int(value)
    else:
        value = float(value)
    low_bad = field.minimum is not None and (value <= field.minimum if field.exclusive else value < field.minimum)
    high_bad = field.maximum is not None and (value >= field.maximum if field.exclusive else value > field.maximum)
    if low_bad or high_bad:
        lo = "" if field.minimum is None else f"{'>' if field.exclusive else '>='} {field.minimum:g}"
        hi = "" if field.maximum is None else f"{'<' if field.exclusive else '<='} {field.maximum:g}"
        _fail(source, field.dotted, f"must be {' and '.join(p for p in (lo, hi) if p)}, got {value!r}")
    return value


def flatten(description, fields=FIELDS):
    """Nested description -> {flat key: value} for every field."""
    flat = {}
    for f in fields:
        node = description
        for part in f.path:
            node = node[part]
        flat[f.key] = node
    return flat


def unflatten(flat, fields=FIELDS):
    nested = {}
    for f in fields:
        node = nested
        for part in f.path[:-1]:
            node = node.setdefault(part, {})
        node[f.path[-1]] = flat[f.key]
    return nested


def defaults(fields=FIELDS):
    return unflatten({f.key: list(f.default) if f.kind == "floats" else f.default for f in fields}, fields)


def parse(data, source, fields=FIELDS):
    """A JSON object (as loaded) -> a complete, checked description; missing fields take defaults.
    `fields`: FIELDS, or a table with the same paths and stricter limits (the add-on's)."""
    if not isinstance(data, dict):
        raise DatasetError(source, "", "a sonar description must be a JSON object")
    known = {}
    for f in fields:
        known.setdefault(f.path[0], set()).add(f.path[1] if len(f.path) > 1 else None)
    flat = {}
    for top, value in data.items():
        if top not in known:
            _fail(source, top, f"unknown field (known: {', '.join(sorted(known))})")
        if None in known[top]:
            flat[top] = value
            continue
        if not isinstance(value, dict):
            _fail(source, top, "must be an object")
        for sub, subvalue in value.items():
            if sub not in known[top]:
                _fail(source, f"{top}.{sub}", f"unknown field (known: {', '.join(sorted(known[top]))})")
            flat[f"{top}_{sub}"] = subvalue
    complete = unflatten({f.key: check_value(f, flat.get(f.key, f.default), source) for f in fields}, fields)
    check(complete, source, fields)
    return complete


def check(description, source, fields=FIELDS):
    """Every field's limits and the checks between fields (as the renderer makes them) of a complete description."""
    for f, value in zip(fields, flatten(description, fields).values()):
        check_value(f, value, source)
    if not description["range_max_m"] > description["range_min_m"]:
        _fail(source, "range_max_m", f"must be > range_min_m ({description['range_min_m']:g})")
    bearings, half = description["beam_bearings_deg"], description["azimuth_aperture_deg"] / 2
    if bearings and len(bearings) != description["beams"]:
        _fail(source, "beam_bearings_deg", f"must list one bearing per beam ({description['beams']}), got {len(bearings)}")
    for i, x in enumerate(bearings):
        if not abs(x) <= half:
            _fail(source, f"beam_bearings_deg[{i}]", f"must be within +-azimuth_aperture_deg / 2 ({half:g}), got {x:g}")
        if i > 0 and not x > bearings[i - 1]:
            _fail(source, f"beam_bearings_deg[{i}]", f"must be greater than the bearing before it ({bearings[i - 1]:g})")
    rays = description["beams"] * description["azimuth_samples"] * description["rays_per_beam"]
    if rays > MAX_RAYS_PER_FRAME:
        _fail(source, "rays_per_beam", f"beams * azimuth_samples * rays_per_beam = {rays} rays a frame, more than "
                                       f"the limit of {MAX_RAYS_PER_FRAME}")
    pixels = description["beams"] * description["range_bins"]
    if pixels > MAX_PIXELS_PER_FRAME:
        _fail(source, "range_bins", f"beams * range_bins = {pixels} pixels a frame, more than the limit of "
                                    f"{MAX_PIXELS_PER_FRAME}")
    noise = description["noise"]
    if not noise["rayleigh_mode"] >= noise["rayleigh_offset"]:
        _fail(source, "noise.rayleigh_mode", f"must be >= noise.rayleigh_offset ({noise['rayleigh_offset']:g})")
    if noise["model"] == "speckle" and description["azimuth_pattern"] != "none" and noise["beam_width_deg"] > 0:
        _fail(source, "noise.beam_width_deg", "must be 0 with an azimuth_pattern (the pattern is the speckle's "
              f"point-spread function across beams), got {noise['beam_width_deg']:g}")
    propagation = description["propagation"]
    if propagation["absorption_db_per_m"] > 0 and propagation["frequency_khz"] > 0:
        _fail(source, "propagation.frequency_khz",
              "give either propagation.absorption_db_per_m or propagation.frequency_khz, not both")


def load(path, fields=FIELDS):
    """parse() of a JSON file (DatasetError naming the file, and the line or field)."""
    return parse(read_json(path), str(path), fields)


def dumps(description):
    return json.dumps(description, indent=2) + "\n"
