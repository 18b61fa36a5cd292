"""The kinds of the object library: parameters (defaults with their sources, ranges), class names, acoustics.

Dimensions are metres. Each parameter has a valid range (generate() refuses values outside it) and,
for seeded random scenes, a narrower sampling range of plausible real objects (sample_params()).
Reflectivity is the renderer's C in [0, 1] (the red of the base colour; a sand seabed is about 0.5):
it follows the material's acoustic impedance contrast with water -- steel and concrete echo strongly,
glass and rock a little less, wood and rubber, whose impedance is close to water's, weakly.
"""
import math
from dataclasses import dataclass, field

from .. import sonarsim
from . import assemblies, hulls, lathed, misc

# The class catalogue's names for the library's kinds, when the catalogue file cannot be read (it is
# renderer/classes/sonar_classes.json in the repository; the add-on's zip may carry it as classes.json).
FALLBACK_CLASS_NAMES = ("barrel", "cannon", "boat", "wreck", "tyre", "bottle", "chain", "pipe", "anchor",
                        "rock", "concrete_block", "mine_cylinder", "mine_sphere", "box")


@dataclass
class Param:
    default: object
    lo: object = None
    hi: object = None
    sample: tuple = None  # (lo, hi) for numbers, the choices for a choice parameter; None: not sampled
    type: str = "float"   # float, int, choice, bool
    doc: str = ""
    choices: tuple = ()
    auto_zero: bool = False  # 0 means "chosen from the size" (segments)

    def check(self, kind, name, value):
        where = f"{kind}: parameter {name!r}"
        if self.type == "choice":
            if value not in self.choices:
                raise ValueError(f"{where} = {value!r}: not one of {', '.join(map(repr, self.choices))}")
            return value
        if self.type == "bool":
            if not isinstance(value, bool):
                raise ValueError(f"{where} = {value!r}: must be true or false")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where} = {value!r}: must be a number")
        if self.type == "int":
            if value != int(value):
                raise ValueError(f"{where} = {value!r}: must be a whole number")
            value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{where} = {value!r}: must be finite")
        if self.auto_zero and value == 0:
            return value
        if not self.lo <= value <= self.hi:
            raise ValueError(f"{where} = {value!r} is out of range [{self.lo}, {self.hi}]")
        return value

    def draw(self, rng):
        if self.type == "choice":
            return rng.choice(list(self.sample))
        if self.type == "bool":
            return rng.choice([False, True])
        if self.type == "int":
            return rng.randint(self.sample[0], self.sample[1])
        return rng.uniform(self.sample[0], self.sample[1])


@dataclass
class ObjectKind:
    name: str            # the class name (catalogue) and the generator's name
    label: str           # for menus
    description: str
    params: dict         # name -> Param
    reflectivity: float  # the renderer's C in [0, 1]
    build: object        # build(values, seed) -> Mesh in any frame (generate() moves it to the object frame)
    validate: object = None  # validate(values): ValueError naming a parameter for combinations that do not fit
    acoustic: dict = field(default_factory=dict)  # scattering parameters, when the renderer has them
    burial_range: tuple = (0.0, 0.3)  # the share of the height sample_placement() buries
    tilt_max: float = 0.1             # radians, about x and y, for sample_placement()
    source: str = ""

    @property
    def defaults(self):
        return {p: s.default for p, s in self.params.items()}


def _segments(doc="segments around the main circles; 0: the fewest with a chord error below 2.5 mm"):
    return Param(0, 6, 256, None, "int", doc, auto_zero=True)


def _f(default, lo, hi, sample, doc):
    return Param(default, lo, hi, sample, "float", doc)


def _i(default, lo, hi, sample, doc):
    return Param(default, lo, hi, sample, "int", doc)


def _choice(default, choices, doc):
    return Param(default, sample=tuple(choices), type="choice", doc=doc, choices=tuple(choices))


def _need(condition, kind, name, message):
    if not condition:
        raise ValueError(f"{kind}: parameter {name!r}: {message}")


def _validate_barrel(v):
    _need((v["hoops"] + 1) * v["hoop_width"] < v["height"], "barrel", "hoop_width",
          "(hoops + 1) x hoop_width must be below height")


def _validate_cannon(v):
    _need(v["muzzle_diameter"] < v["breech_diameter"], "cannon", "muzzle_diameter",
          "must be smaller than breech_diameter")
    _need(v["bore"] < 0.8 * v["muzzle_diameter"], "cannon", "bore", "must be below 0.8 x muzzle_diameter")
    _need(v["length"] > 3.0 * v["breech_diameter"], "cannon", "length", "must exceed 3 x breech_diameter")


def _validate_boat(v):
    _need(v["thickness"] < 0.2 * min(v["beam"], v["depth"]), "boat", "thickness", "must be below 0.2 x beam and depth")
    _need(v["beam"] < v["length"], "boat", "beam", "must be smaller than length")


def _validate_wreck(v):
    _need(v["thickness"] < 0.1 * min(v["beam"], v["depth"]), "wreck", "thickness",
          "must be below 0.1 x beam and depth")
    _need(v["frame_size"] < 0.3 * min(v["beam"], v["depth"]), "wreck", "frame_size",
          "must be below 0.3 x beam and depth")


def _validate_tyre(v):
    _need(v["rim_diameter"] < v["outer_diameter"] - 0.02, "tyre", "rim_diameter",
          "must be at least 0.02 m below outer_diameter")
    _need(v["tread_depth"] < 0.25 * (v["outer_diameter"] - v["rim_diameter"]), "tyre", "tread_depth",
          "must be below half the section height")


def _validate_bottle(v):
    _need(v["neck_diameter"] < v["diameter"], "bottle", "neck_diameter", "must be smaller than diameter")
    _need(v["neck_length"] + v["shoulder"] < 0.8 * v["height"], "bottle", "neck_length",
          "neck_length + shoulder must be below 0.8 x height")


def _validate_pipe(v):
    _need(v["wall"] < 0.45 * v["outer_diameter"], "pipe", "wall", "must be below 0.45 x outer_diameter")


def _validate_block(v):
    _need(2.0 * v["bevel"] < min(v["width"], v["depth"], v["height"]), "concrete_block", "bevel",
          "must be below half the smallest side")


def _validate_mine_cylinder(v):
    _need(v["end_radius"] <= 0.5 * v["diameter"], "mine_cylinder", "end_radius", "must be at most diameter / 2")
    _need(2.0 * v["end_radius"] < v["length"], "mine_cylinder", "end_radius", "must be below length / 2")


KINDS = {k.name: k for k in [
    ObjectKind(
        "barrel", "Barrel (200 l drum)", "A lathed drum or cask: straight or bulged side, rolling hoops.",
        {
            # ISO 15750 / UN 1A1 200 l tight-head steel drum: 571.5 mm inside, 880 mm high, two rolling
            # hoops standing out about 6.5 mm (585 mm over the hoops). A wooden cask: bulge 0.1-0.2.
            "diameter": _f(0.572, 0.05, 3.0, (0.35, 0.70), "diameter at the ends"),
            "height": _f(0.88, 0.05, 5.0, (0.50, 1.00), "height"),
            "bulge": _f(0.0, 0.0, 0.5, (0.0, 0.2), "extra radius at mid-height, a share of the end radius"),
            "hoops": _i(2, 0, 8, (0, 4), "rolling hoops, spread evenly over the height"),
            "hoop_width": _f(0.03, 0.002, 0.3, (0.02, 0.05), "width of a hoop along the axis"),
            "hoop_height": _f(0.0065, 0.0, 0.05, (0.004, 0.012), "how far a hoop stands out"),
            "segments": _segments(),
        }, 0.9, lathed.barrel, _validate_barrel, burial_range=(0.0, 0.5), tilt_max=0.2,
        source="steel: about 0.94 of an incident wave reflected at a steel/water face; 0.9 leaves room for rust"),
    ObjectKind(
        "cannon", "Cannon", "A muzzle-loading gun: tapered barrel, muzzle swell, cascabel, trunnions; on a naval "
        "truck carriage or lying on the bottom.",
        {
            # An 18th-century iron 12-pounder (Blomefield/Armstrong pattern, 9 ft): 2.7 m from base ring to
            # muzzle, bore 4.6 in (0.117 m), about 0.44 m across the base ring and 0.26 m at the muzzle neck.
            "length": _f(2.7, 0.3, 6.0, (1.5, 3.2), "base ring to muzzle face"),
            "breech_diameter": _f(0.44, 0.05, 1.5, (0.30, 0.50), "diameter at the base ring"),
            "muzzle_diameter": _f(0.26, 0.03, 1.0, (0.18, 0.29), "diameter at the muzzle neck"),
            "bore": _f(0.117, 0.01, 0.6, (0.07, 0.14), "calibre (bore diameter); trunnions are as wide"),
            "mount": _choice("lying", ("lying", "carriage"), "lying on the bottom or on a truck carriage"),
            "segments": _segments(),
        }, 0.85, assemblies.cannon, _validate_cannon, burial_range=(0.0, 0.6), tilt_max=0.08,
        source="cast iron with concretion: a little below clean steel"),
    ObjectKind(
        "boat", "Small open boat", "A small open boat: a lofted round-bilge hull with transom and sheer, a solid "
        "shell of the plank thickness, and thwarts.",
        {
            # A 15 ft clinker/GRP dinghy or skiff: 4.5 m x 1.6 m, 0.65 m deep amidships, 20 mm planking.
            "length": _f(4.5, 1.0, 15.0, (3.5, 6.0), "overall length"),
            "beam": _f(1.6, 0.4, 5.0, (1.3, 2.0), "greatest breadth"),
            "depth": _f(0.65, 0.15, 3.0, (0.5, 0.8), "keel to gunwale amidships"),
            "thickness": _f(0.02, 0.004, 0.15, (0.012, 0.03), "shell (plank) thickness"),
            "sheer": _f(0.12, 0.0, 0.6, (0.05, 0.2), "rise of the gunwale at the ends"),
            "transom": _f(0.55, 0.05, 0.95, (0.35, 0.75), "transom breadth, a share of the beam"),
            "thwarts": _i(3, 0, 6, (1, 4), "seats across"),
            "segments": _segments("segments around a half section; 0: chord error below 2.5 mm"),
        }, 0.35, hulls.boat, _validate_boat, burial_range=(0.0, 0.4), tilt_max=0.15,
        source="wood or GRP: impedance near water's, a weak echo"),
    ObjectKind(
        "wreck", "Wreck hull section", "A broken length of a larger hull: shell plating with thickness, frames "
        "inside, a deck edge, the upper sides torn away (seeded).",
        {
            # A midship length of a 25-30 m coaster or fishing vessel: 5 m beam, 2.5 m deep, frames 0.6 m apart.
            "length": _f(6.0, 1.0, 40.0, (3.0, 10.0), "length of the section"),
            "beam": _f(5.0, 1.0, 20.0, (3.0, 8.0), "breadth"),
            "depth": _f(2.5, 0.5, 10.0, (1.5, 3.5), "keel to deck edge"),
            "thickness": _f(0.08, 0.005, 0.5, (0.03, 0.12), "shell thickness (wooden planking; steel about 0.012)"),
            "frame_spacing": _f(0.6, 0.1, 5.0, (0.4, 1.0), "frames (ribs) apart"),
            "frame_size": _f(0.15, 0.0, 1.0, (0.08, 0.25), "frames' moulded depth inside the shell; 0: none"),
            "damage": _f(0.4, 0.0, 1.0, (0.0, 0.8), "how much of the sides is torn away (seeded)"),
            "segments": _segments("segments around a half section; 0: chord error below 2.5 mm"),
        }, 0.7, hulls.wreck, _validate_wreck, burial_range=(0.1, 0.5), tilt_max=0.2,
        source="steel or timber overgrown: between the two"),
    ObjectKind(
        "tyre", "Tyre", "A car tyre lying flat: a torus of elliptic section, optionally with tread blocks.",
        {
            # 205/55 R16: 205 mm wide, section 0.55 x 205 = 113 mm high, 16 in (406 mm) rim: 632 mm across.
            "outer_diameter": _f(0.632, 0.1, 4.0, (0.55, 0.80), "outside diameter"),
            "width": _f(0.205, 0.03, 1.5, (0.155, 0.30), "section width (the height of the lying tyre)"),
            "rim_diameter": _f(0.406, 0.05, 3.5, (0.33, 0.46), "inside diameter (the rim's)"),
            "tread_blocks": _i(0, 0, 200, (0, 48), "tread blocks around the tread; 0: a plain torus"),
            "tread_depth": _f(0.008, 0.001, 0.05, (0.005, 0.01), "how far the tread blocks stand out"),
            "segments": _segments(),
        }, 0.3, lathed.tyre, _validate_tyre, burial_range=(0.0, 0.6), tilt_max=0.15,
        source="rubber: impedance near water's"),
    ObjectKind(
        "bottle", "Bottle", "A glass bottle (0.75 l wine bottle), standing; a closed solid.",
        {
            # A 75 cl Bordeaux bottle: 300 mm high, 76 mm across, neck 30 mm across and about 90 mm long.
            "height": _f(0.30, 0.03, 1.5, (0.20, 0.35), "height"),
            "diameter": _f(0.076, 0.01, 0.5, (0.06, 0.10), "body diameter"),
            "neck_diameter": _f(0.030, 0.005, 0.3, (0.025, 0.035), "neck diameter"),
            "neck_length": _f(0.09, 0.005, 0.8, (0.06, 0.11), "neck length"),
            "shoulder": _f(0.05, 0.002, 0.5, (0.03, 0.07), "height of the shoulder from body to neck"),
            "segments": _segments(),
        }, 0.8, lathed.bottle, _validate_bottle, burial_range=(0.0, 0.5), tilt_max=0.0,
        source="glass: a strong echo, a little below steel"),
    ObjectKind(
        "chain", "Chain", "A stud-less chain of elongated links (6 d long, 3.6 d wide), each a closed tube; lying "
        "straight or along an arc, the links at 45 degrees either way.",
        {
            # Stud-less short-link chain: link 6 d x 3.6 d (ISO 1704 common link proportions); 38 mm wire
            # is a mooring chain of small craft buoys.
            "wire_diameter": _f(0.038, 0.004, 0.3, (0.016, 0.076), "nominal diameter d of the link's wire"),
            "links": _i(12, 1, 400, (5, 30), "number of links"),
            "curvature": _f(0.0, 0.0, 5.0, (0.0, 0.5), "1 / radius of the arc it lies along (1/m); 0: straight"),
            "segments": _segments("segments around the wire; 0: chord error below 2.5 mm"),
        }, 0.9, misc.chain, None, burial_range=(0.0, 0.5), tilt_max=0.0,
        source="steel"),
    ObjectKind(
        "pipe", "Pipe segment", "A hollow pipe: outer and inner walls and end rings, lying along x.",
        {
            # NPS 12 schedule-40 steel pipe: 323.9 mm outside, 9.5 mm wall; 2 m piece.
            "outer_diameter": _f(0.3239, 0.01, 5.0, (0.10, 0.60), "outside diameter"),
            "wall": _f(0.0095, 0.001, 0.5, (0.006, 0.03), "wall thickness"),
            "length": _f(2.0, 0.05, 50.0, (1.0, 4.0), "length"),
            "segments": _segments(),
        }, 0.9, lathed.pipe, _validate_pipe, burial_range=(0.0, 0.5), tilt_max=0.05,
        source="steel (a concrete-coated or plastic pipe would be lower)"),
    ObjectKind(
        "anchor", "Anchor", "A stockless anchor lying flat (shank, crown, two flukes, shackle ring) or an admiralty "
        "anchor (shank, curved arms with flukes, stock across).",
        {
            # Proportions of a stockless (Hall) anchor of about 300 kg: shank 1.2 m; admiralty anchors:
            # stock as long as the shank, arms spanning 0.6 of it.
            "shank_length": _f(1.2, 0.1, 8.0, (0.5, 2.0), "shank length; the rest in proportion"),
            "style": _choice("stockless", ("stockless", "admiralty"), "stockless or admiralty"),
            "segments": _segments(),
        }, 0.9, assemblies.anchor, None, burial_range=(0.0, 0.4), tilt_max=0.05,
        source="steel / cast iron"),
    ObjectKind(
        "rock", "Rock", "A boulder: an icosphere displaced by seeded lumps, flat fracture faces meeting in "
        "ridges and a ridged grain, flattened and elongated, resting on a face.",
        {
            # A boulder of 0.8 m, somewhat flattened (height 0.7 of its width) as boulders lie; a broken,
            # weathered block: some eighteen fracture faces, cut a tenth to three tenths of its radius deep.
            "diameter": _f(0.8, 0.02, 10.0, (0.3, 1.5), "width across y before displacement"),
            "flatness": _f(0.7, 0.1, 1.0, (0.4, 1.0), "height / width"),
            "elongation": _f(1.2, 1.0, 4.0, (1.0, 1.6), "length (x) / width (y)"),
            "roughness": _f(0.35, 0.0, 0.5, (0.2, 0.45), "displacement amplitude, a share of the radius"),
            "facets": _i(18, 0, 40, (8, 24), "flat fracture faces (the first one underneath); 0: none"),
            "subdivisions": Param(0, 1, 6, None, "int",
                                  "icosphere subdivisions; 0: 4 (resolves the grain), more if the 2.5 mm chord "
                                  "rule asks",
                                  auto_zero=True),
        }, 0.6, misc.rock, None, burial_range=(0.0, 0.4), tilt_max=0.3,
        source="granite/basalt has a high impedance, but a rough weathered face scatters less back"),
    ObjectKind(
        "concrete_block", "Concrete block",
        "A concrete block (mooring sinker, armour unit): a box with chamfered edges.",
        {
            # A 1.2 x 0.6 x 0.6 m block (about 1 t) with 20 mm chamfers, as cast for moorings and breakwaters.
            "width": _f(1.2, 0.02, 20.0, (0.4, 2.0), "size along x"),
            "depth": _f(0.6, 0.02, 20.0, (0.3, 1.2), "size along y"),
            "height": _f(0.6, 0.02, 20.0, (0.2, 1.0), "size along z"),
            "bevel": _f(0.02, 0.0, 2.0, (0.0, 0.05), "chamfer on every edge; 0: sharp"),
        }, 0.75, misc.concrete_block, _validate_block, burial_range=(0.0, 0.5), tilt_max=0.15,
        source="concrete: impedance about 8 MPa s/m, reflection coefficient about 0.7"),
    ObjectKind(
        "mine_cylinder", "Mine (cylindrical)", "A cylindrical ground mine lying along x, rounded end edges.",
        {
            # Ground mines laid from submarine tubes are 21 in (0.53 m) across; 2 m is a typical length.
            "length": _f(2.0, 0.2, 8.0, (1.0, 3.0), "length"),
            "diameter": _f(0.53, 0.05, 2.0, (0.40, 0.75), "diameter"),
            "end_radius": _f(0.08, 0.0, 1.0, (0.02, 0.20), "radius rounding the end edges; 0: sharp"),
            "segments": _segments(),
        }, 0.9, lathed.mine_cylinder, _validate_mine_cylinder, burial_range=(0.0, 0.6), tilt_max=0.05,
        source="steel or aluminium casing"),
    ObjectKind(
        "mine_sphere", "Mine (spherical)", "A spherical contact mine with optional Hertz horns, lying on the bottom.",
        {
            # WWI/WWII moored contact mines: about 1 m spheres with 5 or so horns 0.1 m long.
            "diameter": _f(1.0, 0.05, 4.0, (0.6, 1.2), "sphere diameter"),
            "horns": _i(5, 0, 12, (0, 8), "horns on the upper half; 0: a plain sphere"),
            "horn_length": _f(0.1, 0.005, 1.0, (0.06, 0.14), "how far a horn stands out"),
            "segments": _segments(),
        }, 0.9, lathed.mine_sphere, None, burial_range=(0.0, 0.5), tilt_max=0.3,
        source="steel casing"),
    ObjectKind(
        "box", "Box", "A plain box (a case, crate or container): a cuboid with sharp edges, as api.add_box "
        "makes it.",
        {
            # A steel case of 0.6 x 0.4 x 0.4 m (tool chests, ammunition and cargo cases are 0.3-1.2 m long).
            "width": _f(0.6, 0.02, 20.0, (0.25, 1.5), "size along x"),
            "depth": _f(0.4, 0.02, 20.0, (0.15, 1.0), "size along y"),
            "height": _f(0.4, 0.02, 20.0, (0.1, 0.8), "size along z"),
        }, 0.9, misc.box, None, burial_range=(0.0, 0.4), tilt_max=0.15,
        source="steel, as api.add_box's default (a wooden or plastic crate would be far lower)"),
]}


def catalogue_path():
    """The class catalogue file where sonarsim.labels looks for it (the installed add-on's copy, the checkout's
    renderer/classes/sonar_classes.json), or None."""
    return next((p for p in sonarsim.labels.catalogue_paths() if p.is_file()), None)


def class_names():
    """The class catalogue's names, by id (the file when there is one, else FALLBACK_CLASS_NAMES)."""
    path = catalogue_path()
    if path is None:
        return FALLBACK_CLASS_NAMES
    try:
        return tuple(sonarsim.labels.class_catalogue(path).values())
    except sonarsim.DatasetError as error:
        raise ValueError(f"{path}: classes: cannot read the class catalogue ({error})") from None


def check_class_names():
    names = set(class_names())
    missing = [k for k in KINDS if k not in names]
    if missing:
        raise ValueError(f"{catalogue_path()}: classes: no class for the object kinds {', '.join(missing)}")
