"""The sonar description (the renderer's JSON, renderer/presets/*.json) as plain data.

One table, FIELDS, lists every field with its default and limits, as the
schema python/sonarsim/sonar_description.schema.json gives them (the renderer's
parser is tested against that schema, and this table too, in
tests/addon/test_core.py); the Blender properties are built from it, so a
field is declared once on this side.
"""
from dataclasses import dataclass
import json
import math
import pathlib

from . import SonarError
from .resources import preset_dir


@dataclass(frozen=True)
class Field:
    path: tuple          # JSON path, e.g. ("noise", "gaussian_std")
    kind: str            # "string", "float", "int", "enum" or "floats" (a list of numbers)
    default: object
    label: str
    minimum: float = None
    maximum: float = None
    items: tuple = ()    # enum values
    exclusive: bool = False  # minimum/maximum excluded

    @property
    def key(self):       # flat name, used for Blender properties
        return "_".join(self.path)

    @property
    def dotted(self):    # the renderer's name in its messages
        return ".".join(self.path)


INT32_MAX = 2**31 - 1  # Blender's IntProperty limit
# The renderer's per-frame limits: beams * azimuth_samples * rays_per_beam rays, beams * range_bins pixels.
MAX_RAYS_PER_FRAME = 2**28
MAX_PIXELS_PER_FRAME = 2**28

FIELDS = (
    Field(("name",), "string", "Sonar", "Name"),
    Field(("description",), "string", "", "Description"),
    Field(("source",), "string", "", "Source"),
    Field(("azimuth_aperture_deg",), "float", 29.0, "Azimuth aperture (deg)", 0.0, 360.0, exclusive=True),
    Field(("elevation_aperture_deg",), "float", 14.0, "Elevation aperture (deg)", 0.0, 180.0, exclusive=True),
    Field(("beams",), "int", 96, "Beams", 1, 65536),
    Field(("beam_bearings_deg",), "floats", (), "Beam bearings (deg)"),
    Field(("rays_per_beam",), "int", 700, "Rays per beam", 1, 1048576),
    Field(("azimuth_samples",), "int", 1, "Azimuth samples", 1, 1024),
    Field(("range_bins",), "int", 512, "Range bins", 1, 1048576),
    Field(("range_min_m",), "float", 0.0, "Range min (m)", 0.0),
    Field(("range_max_m",), "float", 5.0, "Range max (m)", 0.0, exclusive=True),
    Field(("intensity", "mode"), "enum", "paper", "Intensity", items=("paper", "normalized")),
    Field(("intensity", "gain"), "float", 1.0, "Gain", 0.0, exclusive=True),
    Field(("intensity", "max"), "float", 255.0, "Max intensity", 0.0, exclusive=True),
    Field(("intensity", "gamma"), "float", 1.0, "Gamma of the 8-bit image", 0.1, 1.0),
    Field(("elevation_scheme",), "enum", "paper", "Elevation rays", items=("paper", "stratified", "footprint")),
    Field(("edge_subdivisions",), "int", 1, "Edge subdivisions", 1, 1024),
    Field(("beam_pattern",), "enum", "uniform", "Beam pattern", items=("uniform", "sinc")),
    Field(("elevation_beam_width_deg",), "float", 0.0, "Elevation beam width (deg)", 0.0, 180.0),
    Field(("texture_filter",), "enum", "footprint", "Texture filter", items=("footprint", "point")),
    Field(("noise", "model"), "enum", "paper", "Noise", items=("paper", "none", "speckle")),
    Field(("noise", "gaussian_mean"), "float", 35.0, "Gaussian mean"),
    Field(("noise", "gaussian_std"), "float", 8.0, "Gaussian std", 0.0),
    Field(("noise", "rayleigh_offset"), "float", 50.0, "Rayleigh offset"),
    Field(("noise", "rayleigh_mode"), "float", 70.0, "Rayleigh mode"),
    Field(("noise", "combine"), "enum", "add", "Noise combine", items=("add", "multiply")),
    Field(("noise", "range_resolution_m"), "float", 0.0, "Speckle range resolution (m)", 0.0),
    Field(("noise", "beam_width_deg"), "float", 0.0, "Speckle beam width (deg)", 0.0),
    Field(("noise", "scatterer_spacing_m"), "float", 0.0, "Scatterer spacing (m)", 0.0),
    Field(("noise", "receiver_noise"), "float", 0.0, "Receiver noise power", 0.0),
    Field(("noise", "looks"), "float", 1.0, "Speckle looks", 1.0, 64.0),
    Field(("propagation", "spreading_exponent"), "float", 0.0, "Spreading exponent (one way)", 0.0, 4.0),
    Field(("propagation", "absorption_db_per_m"), "float", 0.0, "Absorption (dB/m, one way)", 0.0, 1000.0),
    Field(("propagation", "frequency_khz"), "float", 0.0, "Frequency for absorption (kHz)", 0.0, 10000.0),
    Field(("propagation", "temperature_c"), "float", 10.0, "Water temperature (deg C)", -2.0, 40.0),
    Field(("propagation", "salinity_ppt"), "float", 35.0, "Salinity (ppt)", 0.0, 45.0),
    Field(("propagation", "depth_m"), "float", 10.0, "Depth (m)", 0.0, 12000.0),
    Field(("propagation", "ph"), "float", 8.0, "pH", 6.0, 9.0),
    Field(("tvg", "spreading_db_per_decade"), "float", 0.0, "TVG spreading (dB per decade)", 0.0, 80.0),
    Field(("tvg", "absorption_db_per_m"), "float", 0.0, "TVG absorption (dB/m)", 0.0, 1000.0),
    Field(("seed",), "int", 1, "Seed", 0, INT32_MAX),
)
FIELDS_BY_KEY = {f.key: f for f in FIELDS}


def _fail(source, field, message):
    raise SonarError(f"{source}: field {field}: {message}")


def _check_value(field, value, source):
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


def defaults():
    return unflatten({f.key: f.default for f in FIELDS})


def flatten(description):
    """Nested description -> {flat key: value} for every field."""
    flat = {}
    for f in FIELDS:
        node = description
        for part in f.path:
            node = node[part]
        flat[f.key] = node
    return flat


def unflatten(flat):
    nested = {}
    for f in FIELDS:
        node = nested
        for part in f.path[:-1]:
            node = node.setdefault(part, {})
        node[f.path[-1]] = flat[f.key]
    return nested


def parse(data, source):
    """A JSON object (as loaded) -> a complete, checked description; missing fields take defaults."""
    if not isinstance(data, dict):
        raise SonarError(f"{source}: a sonar description must be a JSON object")
    known = {}
    for f in FIELDS:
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
    complete = {f.key: _check_value(f, flat.get(f.key, f.default), source) for f in FIELDS}
    check(unflatten(complete), source)
    return unflatten(complete)


def check(description, source):
    """Checks between fields and every field's limits (as the renderer does)."""
    for f, value in zip(FIELDS, flatten(description).values()):
        _check_value(f, value, source)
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
    propagation = description["propagation"]
    if propagation["absorption_db_per_m"] > 0 and propagation["frequency_khz"] > 0:
        _fail(source, "propagation.frequency_khz",
              "give either propagation.absorption_db_per_m or propagation.frequency_khz, not both")


def dumps(description):
    return json.dumps(description, indent=2) + "\n"


def load_file(path):
    path = pathlib.Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise SonarError(f"{path}: cannot read: {error.strerror}") from None
    except ValueError as error:
        raise SonarError(f"{path}: not JSON: {error}") from None
    return parse(data, str(path))


def list_presets():
    """[(id, display name)] of renderer/presets/*.json, sorted by id; unreadable files are skipped."""
    presets = []
    for path in sorted(preset_dir().glob("*.json")):
        try:
            name = json.loads(path.read_text(encoding="utf-8")).get("name", path.stem)
        except (OSError, ValueError, AttributeError):
            continue
        presets.append((path.stem, str(name)))
    return presets


def load_preset(preset_id):
    path = preset_dir() / f"{preset_id}.json"
    if not path.is_file():
        ids = ", ".join(i for i, _ in list_presets()) or "none found"
        raise SonarError(f"unknown sonar preset {preset_id!r} (presets in {preset_dir()}: {ids})")
    return load_file(path)
