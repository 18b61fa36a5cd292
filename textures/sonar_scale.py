"""Texture scale from the sonar's resolution cell (see README.md, "Textures at the sonar's scale").

At a range r on the seabed, an imaging sonar resolves a cell of

    range bin   dR = (Rmax - Rmin) / M
    beam step   dB = r * A / Nb          (A, the azimuth aperture, in radians)

(DIDSON 300 at 2.92 m: dR = 9.8 mm, dB = 15.4 mm). The rules:

- generated textures get texels of the finer side, min(dR, dB): the texture
  then holds every detail the image's sampling (one pixel per bin and per beam)
  can show, and the renderer's footprint filter, which averages the texture over
  each bin, leaves a white-noise seabed most of its contrast; finer texels are
  averaged away (at half a bin the Gaussian seabed's own std in the image,
  noise taken out, falls from 15 to 6 grey levels) and cost memory;
- the Perlin "low" and "high" correlation lengths are 2 and 10 times the
  coarser side, max(dR, dB): correlated over 2 pixels along both image axes
  against 10, plainly different in the images;
- a photograph's pixel spans 2 coarser sides, so that its finest structure,
  about one pixel, is still sampled at the Nyquist rate.

A sonar description is the renderer's JSON (a dict, as loaded); missing fields
take the renderer's defaults. Files are read, defaults filled in and fields
checked by sonarsim (python/sonarsim), the project's one Python reader of
the format.
"""
from dataclasses import dataclass
import functools
import math
import pathlib
import sys

from .generators import PRESETS

TEXEL_CELLS = 1.0                                      # generated texel = 1 x the finer side
CORRELATION_CELLS = {"perlin_low": 2.0, "perlin_high": 10.0}  # x the coarser side
PHOTO_TEXEL_CELLS = 2.0                                # photo pixel = 2 x the coarser side
# Sizes without a sonar to scale to: the rules' values for the DIDSON 300 at 3 m, rounded.
DEFAULT_TEXEL_M = 0.01
DEFAULT_PHOTO_TEXEL_M = 0.03

_PACKAGE = pathlib.Path(__file__).resolve().parent


@functools.lru_cache(maxsize=None)
def _sonarsim():
    """sonarsim: the add-on's zip and an install carry it beside this package; a checkout has it in python/."""
    try:
        from .. import sonarsim  # the add-on's zip: sonar_sim/textures beside sonar_sim/sonarsim
    except ImportError:
        checkout = _PACKAGE.parent / "python"
        if (checkout / "sonarsim").is_dir() and str(checkout) not in sys.path:
            sys.path.insert(0, str(checkout))
        import sonarsim
    return sonarsim


@dataclass(frozen=True)
class ResolutionCell:
    range_bin_m: float   # dR, along range (image rows)
    beam_m: float        # dB, across beams (image columns) at the range asked

    @property
    def finer_m(self):
        return min(self.range_bin_m, self.beam_m)

    @property
    def coarser_m(self):
        return max(self.range_bin_m, self.beam_m)


def _field(sonar, name):
    value = sonar[name] if name in sonar else _sonarsim().description.defaults()[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"sonar description: field {name} must be a finite number, got {value!r}")
    return float(value)


def resolution_cell(sonar, range_m):
    """The ResolutionCell of a sonar description at range_m metres (on the seabed)."""
    aperture, beams = _field(sonar, "azimuth_aperture_deg"), _field(sonar, "beams")
    bins, r_min, r_max = _field(sonar, "range_bins"), _field(sonar, "range_min_m"), _field(sonar, "range_max_m")
    if aperture <= 0 or beams < 1 or bins < 1 or not r_max > r_min:
        raise ValueError("sonar description: needs azimuth_aperture_deg > 0, beams >= 1, range_bins >= 1 "
                         "and range_max_m > range_min_m")
    if not (math.isfinite(range_m) and range_m > 0):
        raise ValueError(f"the seabed's range must be positive, got {range_m!r}")
    return ResolutionCell((r_max - r_min) / bins, range_m * math.radians(aperture) / beams)


def texel_size(sonar, range_m):
    """Metres per texel of a generated texture: the finer side of the resolution cell."""
    return resolution_cell(sonar, range_m).finer_m * TEXEL_CELLS


def photo_texel_size(sonar, range_m):
    """Metres per pixel of a photograph: PHOTO_TEXEL_CELLS coarser sides of the resolution cell."""
    return resolution_cell(sonar, range_m).coarser_m * PHOTO_TEXEL_CELLS


def correlation_length(texture, sonar, range_m):
    """Correlation length (m) of perlin_low / perlin_high for this sonar at this range."""
    if texture not in CORRELATION_CELLS:
        raise ValueError(f"{texture!r} has no correlation length rule ({', '.join(CORRELATION_CELLS)})")
    return CORRELATION_CELLS[texture] * resolution_cell(sonar, range_m).coarser_m


def sonar_spec(texture, sonar, range_m):
    """The preset TextureSpec of a generated seabed, its correlation length set by the rule."""
    spec = PRESETS[texture]
    if texture in CORRELATION_CELLS:
        spec = spec.with_(correlation_length_m=correlation_length(texture, sonar, range_m))
    return spec


def boresight_range(altitude_m, depression_deg):
    """Range (m) at which the boresight of a sonar at that altitude, pitched down by that angle, meets the seabed."""
    if not (altitude_m > 0 and 0 < depression_deg <= 90):
        raise ValueError("the sonar must be above the seabed (altitude > 0) and look down at it (0 < pitch <= 90 deg)")
    return altitude_m / math.sin(math.radians(depression_deg))


def scale_summary(sonar, range_m):
    """The numbers of the rules for this sonar at this range, as a dict (what `python3 -m textures scale` prints)."""
    cell = resolution_cell(sonar, range_m)
    return {"range_m": range_m, "range_bin_m": cell.range_bin_m, "beam_m": cell.beam_m,
            "texel_m": texel_size(sonar, range_m), "photo_texel_m": photo_texel_size(sonar, range_m),
            **{f"{t}_correlation_m": correlation_length(t, sonar, range_m) for t in CORRELATION_CELLS}}


def load_sonar(name_or_path):
    """A sonar description from a JSON file, or from a preset id (renderer/presets/<id>.json)."""
    path = pathlib.Path(name_or_path)
    if not path.is_file():
        # The repository's presets, the copies the add-on's zip carries beside this package, or the
        # installed ones (PREFIX/lib/python3/dist-packages/textures -> PREFIX/share/sonarsim/presets).
        for presets in (_PACKAGE.parent / "renderer" / "presets", _PACKAGE.parent / "presets",
                        _PACKAGE.parent.parent.parent.parent / "share" / "sonarsim" / "presets"):
            if (presets / f"{name_or_path}.json").is_file():
                path = presets / f"{name_or_path}.json"
                break
        else:
            raise ValueError(f"{name_or_path}: no such sonar description file or preset")
    try:
        return _sonarsim().read_sonar_json(path)
    except _sonarsim().DatasetError as error:
        raise ValueError(str(error)) from None
