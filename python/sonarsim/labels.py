"""Object labels (sonar-render --labels): the class catalogue, a frame's masks and labels JSON, COCO RLE, COCO files.

    catalogue = class_catalogue()        # {1: "barrel", 2: "cannon", ...}; 0 is "background"
    rle = encode(mask)                   # {"size": [h, w], "counts": "..."}: COCO compressed RLE
    mask = decode(rle)                   # (h, w) uint8, 0/1

The masks are 16-bit grey PNGs of the polar image's size (or the fan's):
instances_NNNNNN.png holds the instance id of each pixel, classes_NNNNNN.png
its category id and shadows_NNNNNN.png the id of the instance whose acoustic
shadow the pixel is in (0: background, no class, no shadow); fan_* the same in
the fan's geometry. labels_NNNNNN.json lists the instances with pixels in the
frame, with their pixel counts and boxes [x, y, w, h] (x the first column,
y the first row, inclusive extents + 1: COCO's convention) in each geometry.

The RLE is COCO's (pycocotools, maskApi.c): the mask is read column by
column (column-major: down the first column, then the next), the counts are
the lengths of alternating runs of 0s and 1s starting with 0s (so the first
count is 0 when the first pixel is set), and the string writes each count,
from the fourth on as its difference from the count two before, in
little-endian groups of 5 bits, one character (48 + group) a group, bit 0x20
saying that another group follows and bit 0x10 of the last group the sign.
"""
import pathlib
import re

import numpy as np

from .errors import DatasetError, read_json

BACKGROUND = "background"   # category id 0: the seabed and every object without a class
CLASS_NAME = re.compile(r"[a-z][a-z0-9_]*")
MAX_ID = 65535              # instance and category ids are 16-bit (the masks' PNGs)
MASKS = ("instances", "classes", "shadows")


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


def _fail(source, field, message):
    raise DatasetError(source, f"field {field}" if field else "", message)


# --- the class catalogue -------------------------------------------------------------------------------------------

def catalogue_paths():
    """Where class_catalogue() looks, in order (as sonarsim.presets finds the presets): the copy the add-on's zip
    carries beside this package (sonar_sim/classes.json), the checkout's renderer/classes/sonar_classes.json, and
    the installed PREFIX/share/sonarsim/classes.json (this package in PREFIX/lib/python3/dist-packages/sonarsim)."""
    package = pathlib.Path(__file__).resolve().parent
    paths = [package.parent / "classes.json", package.parent.parent / "renderer" / "classes" / "sonar_classes.json"]
    if len(package.parents) > 3:
        paths.append(package.parents[3] / "share" / "sonarsim" / "classes.json")
    return paths


def class_catalogue(path=None):
    """{category id: class name}, by id, of a class catalogue file ({"classes": [{"id": 1, "name": "barrel"}, ...]}):
    `path`, or the project's own (catalogue_paths()). Ids 1..65535 and names matching [a-z][a-z0-9_]*, each unique;
    id 0 is BACKGROUND, never listed."""
    if path is None:
        path = next((p for p in catalogue_paths() if p.is_file()), None)
        if path is None:
            raise DatasetError(catalogue_paths()[0], "", "no class catalogue here nor in "
                               + ", ".join(str(p) for p in catalogue_paths()[1:]))
    return parse_catalogue(read_json(path), path)


def parse_catalogue(data, source, field=""):
    """{id: name} of a catalogue's parsed JSON (the file's object, or its "classes" list as manifests carry it),
    checked; errors name `source` and the field under `field`."""
    prefix = f"{field}." if field else ""
    if isinstance(data, dict):
        data, prefix = data.get("classes"), f"{prefix}classes"
    else:
        prefix = field
    if not isinstance(data, list):
        _fail(source, prefix or "classes", "a list of classes ({\"id\": 1, \"name\": \"barrel\"}) is needed")
    out, names = {}, set()
    for k, entry in enumerate(data):
        where = f"{prefix}[{k}]"
        if not isinstance(entry, dict):
            _fail(source, where, "an object with id and name is needed")
        cid, name = entry.get("id"), entry.get("name")
        if not _is_int(cid) or not 1 <= cid <= MAX_ID:
            _fail(source, f"{where}.id", f"must be an integer from 1 to {MAX_ID}, got {cid!r}")
        if not isinstance(name, str) or not CLASS_NAME.fullmatch(name):
            _fail(source, f"{where}.name", f"must match {CLASS_NAME.pattern}, got {name!r}")
        if cid in out:
            _fail(source, f"{where}.id", f"{cid} is given twice")
        if name in names:
            _fail(source, f"{where}.name", f"'{name}' is given twice")
        out[cid] = name
        names.add(name)
    return dict(sorted(out.items()))


# --- masks and a frame's labels -------------------------------------------------------------------------------------

def read_mask(path, shape=None):
    """(height, width) uint16 array of a 16-bit grey PNG mask; `shape`, if given, is the size it must have."""
    from PIL import Image  # Debian: python3-pil

    try:
        with open(path, "rb") as f:
            header = f.read(26)
        # The PNG signature, then IHDR: width, height, bit depth (byte 24), colour type (byte 25, 0 = grey).
        if header[:8] != b"\x89PNG\r\n\x1a\n" or header[12:16] != b"IHDR":
            raise DatasetError(path, "", "not a PNG file")
        if header[24] != 16 or header[25] != 0:
            raise DatasetError(path, "", f"expected a 16-bit grey PNG, got {header[24]}-bit colour type {header[25]}")
        with Image.open(path) as image:
            mask = np.asarray(image).astype(np.uint16)
    except OSError as error:
        raise DatasetError(path, "", f"cannot read: {error}") from None
    if shape is not None and mask.shape != tuple(shape):
        raise DatasetError(path, "", f"is {mask.shape[0]} x {mask.shape[1]} pixels, expected {shape[0]} x {shape[1]}")
    return mask


def _check_box(source, where, geometry):
    if not isinstance(geometry, dict):
        _fail(source, where, "an object with pixels and bbox is needed")
    pixels, bbox = geometry.get("pixels"), geometry.get("bbox")
    if not _is_int(pixels) or pixels < 0:
        _fail(source, f"{where}.pixels", f"must be a non-negative integer, got {pixels!r}")
    if bbox is None and pixels == 0:   # an instance seen in the polar image and not in the fan
        return
    if not isinstance(bbox, list) or len(bbox) != 4 or not all(_is_int(v) and v >= 0 for v in bbox):
        _fail(source, f"{where}.bbox", f"must be [x, y, w, h], non-negative integers, got {bbox!r}")
    if (pixels > 0) != (bbox[2] > 0 and bbox[3] > 0) or pixels > bbox[2] * bbox[3]:
        _fail(source, f"{where}.bbox", f"a {bbox[2]} x {bbox[3]} box cannot hold {pixels} pixels")


def read_labels(path):
    """A frame's labels_NNNNNN.json, checked: {"frame": f, "instances": [{"id", "node", "name", "class",
    "category_id", "polar": {"pixels", "bbox"}, "fan": {...} (with --fan; "bbox": null without fan pixels)}]}."""
    data = read_json(path)
    if not isinstance(data, dict):
        _fail(path, "", "not a labels file (a JSON object is needed)")
    if not _is_int(data.get("frame")):
        _fail(path, "frame", f"must be an integer, got {data.get('frame')!r}")
    instances = data.get("instances")
    if not isinstance(instances, list):
        _fail(path, "instances", "a list of instances is needed")
    seen = set()
    for k, entry in enumerate(instances):
        where = f"instances[{k}]"
        if not isinstance(entry, dict):
            _fail(path, where, "an object is needed")
        for key, kind in (("id", int), ("node", int), ("category_id", int), ("name", str), ("class", str)):
            value = entry.get(key)
            if not (_is_int(value) if kind is int else isinstance(value, str)):
                _fail(path, f"{where}.{key}", f"must be {'an integer' if kind is int else 'a string'}, got {value!r}")
        for key in ("id", "category_id"):
            if not 1 <= entry[key] <= MAX_ID:
                _fail(path, f"{where}.{key}", f"must be from 1 to {MAX_ID}, got {entry[key]}")
        if entry["id"] in seen:
            _fail(path, f"{where}.id", f"instance {entry['id']} is listed twice")
        seen.add(entry["id"])
        _check_box(path, f"{where}.polar", entry.get("polar"))
        if "fan" in entry:
            _check_box(path, f"{where}.fan", entry["fan"])
    return data


def bbox_of(mask):
    """[x, y, w, h] of the set pixels of a 2-D mask (COCO's convention: x the first column, y the first row,
    inclusive extents + 1); [0, 0, 0, 0] for an empty mask."""
    mask = np.asarray(mask, bool)
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return [0, 0, 0, 0]
    return [int(cols[0]), int(rows[0]), int(cols[-1] - cols[0] + 1), int(rows[-1] - rows[0] + 1)]


# --- COCO RLE ------------------------------------------------------------------------------------------------------

def counts_of(mask):
    """The uncompressed RLE counts of a 2-D mask (any non-zero pixel is set), column-major, starting with 0s."""
    flat = np.asarray(mask).astype(bool).ravel(order="F")
    if flat.size == 0:
        return [0]
    edges = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    runs = np.diff(np.concatenate(([0], edges, [flat.size])))
    return ([0] if flat[0] else []) + runs.tolist()


def counts_to_string(counts):
    """COCO's compressed string of RLE counts (maskApi.c rleToString)."""
    out = []
    for i, count in enumerate(counts):
        x = int(count) - (int(counts[i - 2]) if i > 2 else 0)
        more = True
        while more:
            c = x & 0x1F
            x >>= 5  # arithmetic shift: a negative difference keeps its sign
            more = x != -1 if c & 0x10 else x != 0
            out.append(chr(48 + (c | 0x20 if more else c)))
    return "".join(out)


def string_to_counts(text, source="", field="counts"):
    """The RLE counts of COCO's compressed string (maskApi.c rleFrString); a DatasetError on a malformed one."""
    counts, x, k, more = [], 0, 0, False
    for p, char in enumerate(text):
        c = ord(char) - 48
        if not 0 <= c < 64:
            _fail(source, field, f"character {p} ({char!r}) is not of COCO's RLE alphabet ('0' to 'o')")
        x |= (c & 0x1F) << (5 * k)
        more = bool(c & 0x20)
        k += 1
        if not more:
            if c & 0x10:
                x |= -1 << (5 * k)
            if len(counts) > 2:
                x += counts[-2]
            if x < 0:
                _fail(source, field, f"count {len(counts)} is negative ({x})")
            counts.append(x)
            x, k = 0, 0
    if more:
        _fail(source, field, "ends inside a count (its last character says that another follows)")
    return counts


def encode(mask):
    """COCO compressed RLE of a 2-D mask: {"size": [h, w], "counts": str}, as pycocotools.mask.encode gives it."""
    mask = np.asarray(mask)
    if mask.ndim != 2:
        raise ValueError(f"a 2-D mask is needed, got shape {mask.shape}")
    return {"size": [int(mask.shape[0]), int(mask.shape[1])], "counts": counts_to_string(counts_of(mask))}


def decode(rle, source="", field="segmentation"):
    """(h, w) uint8 0/1 mask of a COCO RLE: {"size": [h, w], "counts": compressed string or list of counts}.
    Errors name `source` and `field`."""
    if not isinstance(rle, dict):
        _fail(source, field, "an RLE object {\"size\": [h, w], \"counts\": ...} is needed")
    size, counts = rle.get("size"), rle.get("counts")
    if not isinstance(size, list) or len(size) != 2 or not all(_is_int(v) and v >= 0 for v in size):
        _fail(source, f"{field}.size", f"must be [height, width], non-negative integers, got {size!r}")
    if isinstance(counts, str):
        counts = string_to_counts(counts, source, f"{field}.counts")
    elif isinstance(counts, list) and all(_is_int(v) and v >= 0 for v in counts):
        pass
    else:
        _fail(source, f"{field}.counts", "must be a compressed RLE string or a list of non-negative integers")
    h, w = size
    if sum(counts) != h * w:
        _fail(source, f"{field}.counts", f"the runs cover {sum(counts)} pixels, a {h} x {w} mask has {h * w}")
    values = np.arange(len(counts), dtype=np.int64) % 2
    return np.repeat(values.astype(np.uint8), counts).reshape((h, w), order="F")


def area(rle, source="", field="segmentation"):
    """The number of set pixels of a COCO RLE (pycocotools.mask.area)."""
    return int(decode(rle, source, field).sum())


# --- COCO files ----------------------------------------------------------------------------------------------------

def read_coco(path):
    """A COCO detection file (coco_polar.json, coco_fan.json), checked: images (id, file_name, width, height),
    categories (id, name), annotations (id, image_id, category_id, bbox, area, segmentation RLE of its image's size,
    iscrowd). The RLE strings are checked when decoded (decode(annotation["segmentation"], path, ...))."""
    data = read_json(path)
    if not isinstance(data, dict):
        _fail(path, "", "not a COCO file (a JSON object is needed)")
    for key in ("images", "categories", "annotations"):
        if not isinstance(data.get(key), list):
            _fail(path, key, "a list is needed")
    images = {}
    for k, image in enumerate(data["images"]):
        where = f"images[{k}]"
        if not isinstance(image, dict):
            _fail(path, where, "an object is needed")
        for key in ("id", "width", "height"):
            if not _is_int(image.get(key)) or image[key] < 0:
                _fail(path, f"{where}.{key}", f"must be a non-negative integer, got {image.get(key)!r}")
        if not isinstance(image.get("file_name"), str):
            _fail(path, f"{where}.file_name", "a file name is needed")
        if image["id"] in images:
            _fail(path, f"{where}.id", f"image {image['id']} is listed twice")
        images[image["id"]] = image
    categories = set()
    for k, category in enumerate(data["categories"]):
        if not isinstance(category, dict) or not _is_int(category.get("id")) \
                or not isinstance(category.get("name"), str):
            _fail(path, f"categories[{k}]", "an object with an integer id and a name is needed")
        if category["id"] in categories:
            _fail(path, f"categories[{k}].id", f"category {category['id']} is listed twice")
        categories.add(category["id"])
    ids = set()
    for k, ann in enumerate(data["annotations"]):
        where = f"annotations[{k}]"
        if not isinstance(ann, dict):
            _fail(path, where, "an object is needed")
        for key in ("id", "image_id", "category_id", "iscrowd"):
            if not _is_int(ann.get(key)):
                _fail(path, f"{where}.{key}", f"must be an integer, got {ann.get(key)!r}")
        if ann["id"] in ids:
            _fail(path, f"{where}.id", f"annotation {ann['id']} is listed twice")
        ids.add(ann["id"])
        if ann["image_id"] not in images:
            _fail(path, f"{where}.image_id", f"no image {ann['image_id']} in images")
        if ann["category_id"] not in categories:
            _fail(path, f"{where}.category_id", f"no category {ann['category_id']} in categories")
        bbox = ann.get("bbox")
        if not isinstance(bbox, list) or len(bbox) != 4 or not all(isinstance(v, (int, float)) and not
                                                                    isinstance(v, bool) and v >= 0 for v in bbox):
            _fail(path, f"{where}.bbox", f"must be [x, y, w, h], non-negative numbers, got {bbox!r}")
        if not isinstance(ann.get("area"), (int, float)) or isinstance(ann["area"], bool) or ann["area"] < 0:
            _fail(path, f"{where}.area", f"must be a non-negative number, got {ann.get('area')!r}")
        segmentation = ann.get("segmentation")
        if not isinstance(segmentation, dict) or "counts" not in segmentation:
            _fail(path, f"{where}.segmentation", "an RLE object {\"size\": [h, w], \"counts\": ...} is needed")
        image = images[ann["image_id"]]
        if segmentation.get("size") != [image["height"], image["width"]]:
            _fail(path, f"{where}.segmentation.size", f"is {segmentation.get('size')!r}, image {image['id']} is "
                                                      f"[{image['height']}, {image['width']}]")
    return data
