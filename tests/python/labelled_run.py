"""A run folder with labels as sonar-render --labels --fan writes it (README, Labels), made here with numpy and
Pillow from shapes drawn in the polar image, so that sonarsim's readers are tested without the renderer.

Three frames (10, 11, 12) of a 100-bin, 60-beam sonar; four instances drawn as pixel shapes: a rectangle
(barrel), an ellipse (cannon), an L (rock, absent from frame 12) and one pixel (bottle, too small for the
fan: its labels say "bbox": null there), each with its acoustic shadow
(the same beams, farther bins, up to the top row or another object). The fans' masks take each fan
pixel's nearest polar pixel; the COCO files' RLE comes from sonarsim.labels.encode, whose strings the
tests check against hand-counted ones.
"""
import json
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "python"))
import sonarsim  # noqa: E402
from sonarsim import labels  # noqa: E402

SONAR = {"name": "t", "azimuth_aperture_deg": 30.0, "elevation_aperture_deg": 12.0, "beams": 60,
         "rays_per_beam": 4, "azimuth_samples": 1, "range_bins": 100, "range_min_m": 1.0, "range_max_m": 6.0,
         "elevation_scheme": "paper", "seed": 3}
FAN_HEIGHT = 200
FRAMES = (10, 11, 12)
CATALOGUE = [{"id": 1, "name": "barrel"}, {"id": 2, "name": "cannon"}, {"id": 3, "name": "boat"},
             {"id": 6, "name": "bottle"}, {"id": 10, "name": "rock"}]
# id, glTF node, node name, class, category id
INSTANCES = [(1, 2, "Barrel", "barrel", 1), (2, 3, "Cannon", "cannon", 2), (3, 5, "Rock", "rock", 10),
             (4, 6, "Boat", "boat", 3),    # the boat is never in view: in the manifest, in no frame's labels
             (5, 7, "Bottle", "bottle", 6)]   # one polar pixel in the nearest bin, which no fan pixel takes


def shapes(frame):
    """{instance id: (100, 60) bool} of a frame: the objects move down 2 rows (nearer) a frame."""
    rows, cols = np.mgrid[0:100, 0:60]
    d = 2 * (frame - FRAMES[0])
    out = {1: (rows >= 30 + d) & (rows < 38 + d) & (cols >= 10) & (cols < 18),
           2: ((rows - 55 - d) / 6.0) ** 2 + ((cols - 35) / 9.0) ** 2 <= 1.0}
    out[5] = (rows == 99) & (cols == 29)
    if frame != FRAMES[-1]:
        out[3] = ((rows >= 75) & (rows < 86) & (cols >= 45) & (cols < 48)) | \
                 ((rows >= 83) & (rows < 86) & (cols >= 45) & (cols < 56))
    return out


def masks(frame):
    """(instances, classes, shadows) uint16 (100, 60) masks of a frame."""
    category = {i: c for i, _, _, _, c in INSTANCES}
    instances = np.zeros((100, 60), np.uint16)
    for i, shape in shapes(frame).items():
        instances[shape] = i
    classes = np.zeros_like(instances)
    for i in category:
        classes[instances == i] = category[i]
    shadows = np.zeros_like(instances)
    for i, shape in shapes(frame).items():
        for col in np.flatnonzero(shape.any(axis=0)):
            top = np.flatnonzero(shape[:, col])[0]   # the object's farthest bin in this beam
            for row in range(top - 1, -1, -1):
                if instances[row, col]:
                    break
                shadows[row, col] = i
    return instances, classes, shadows


def polar_image(frame, instances, shadows):
    rng = np.random.default_rng(frame)
    image = 45 + 25 * rng.random((100, 60))
    image[instances > 0] = 200 + 55 * rng.random(int((instances > 0).sum()))
    image[shadows > 0] = 0
    return np.clip(image, 0, 255).astype(np.uint8)


def fan_of(geometry, mask, height=FAN_HEIGHT):
    """The fan's mask (`height` rows): each fan pixel's nearest polar pixel, 0 outside the fan."""
    return geometry.fan(height).nearest(mask)


def save_png(path, array):
    from PIL import Image

    Image.fromarray(array).save(path)   # uint16 -> a 16-bit grey PNG, uint8 -> 8-bit


def write_run(folder, frames=FRAMES, fan=True):
    """The run in `folder`; returns {frame: {"instances", "classes", "shadows", "fan_instances", ...}}."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sonar.json").write_text(json.dumps(SONAR))
    geometry = sonarsim.SonarGeometry(sonarsim.read_sonar_json(folder / "sonar.json"))
    sonarsim.write_pose_csv(folder / "poses_gt.csv", [sonarsim.Pose(f, 0.1 * f, (0.1 * f, 0.0, 1.0),
                                                                    (1.0, 0.0, 0.0, 0.0)) for f in frames])
    truth, entries = {}, []
    coco = {geometry_name: {"images": [], "annotations": []} for geometry_name in ("polar", "fan")}
    for f in frames:
        instances, classes, shadows = masks(f)
        polar = polar_image(f, instances, shadows)
        products = {"instances": instances, "classes": classes, "shadows": shadows}
        files = [f"frame_{f:06d}.png"]
        save_png(folder / files[0], polar)
        if fan:
            files.append(f"fan_{f:06d}.png")
            save_png(folder / files[-1], geometry.fan(FAN_HEIGHT).from_polar(polar))
            products.update({f"fan_{k}": fan_of(geometry, v) for k, v in list(products.items())})
        for kind, mask in products.items():
            files.append(f"{kind}_{f:06d}.png")
            save_png(folder / files[-1], mask)
        listed = []
        for i, node, name, cls, category in INSTANCES:
            entry = {"id": i, "node": node, "name": name, "class": cls, "category_id": category}
            for g in ("polar", "fan") if fan else ("polar",):
                m = products["instances" if g == "polar" else "fan_instances"] == i
                entry[g] = {"pixels": int(m.sum()), "bbox": labels.bbox_of(m) if m.any() else None}
            if entry["polar"]["pixels"]:   # the instances with polar pixels
                listed.append(entry)
        files.append(f"labels_{f:06d}.json")
        (folder / files[-1]).write_text(json.dumps({"frame": f, "instances": listed}, indent=1))
        for g in ("polar", "fan") if fan else ("polar",):
            mask = products["instances" if g == "polar" else "fan_instances"]
            coco[g]["images"].append({"id": f, "file_name": f"{'frame' if g == 'polar' else 'fan'}_{f:06d}.png",
                                      "width": mask.shape[1], "height": mask.shape[0]})
            for entry in listed:
                if entry[g]["pixels"]:
                    coco[g]["annotations"].append(
                        {"id": f * 65536 + entry["id"], "image_id": f, "category_id": entry["category_id"],
                         "bbox": [float(v) for v in entry[g]["bbox"]], "area": entry[g]["pixels"],
                         "segmentation": labels.encode(mask == entry["id"]), "iscrowd": 0})
        entries.append({"frame": f, "time_s": 0.1 * f, "files": files,
                        "bytes": [(folder / name).stat().st_size for name in files]})
        truth[f] = products
    categories = [dict(c, supercategory="object") for c in CATALOGUE]
    for g in ("polar", "fan") if fan else ("polar",):
        (folder / f"coco_{g}.json").write_text(json.dumps({"info": {"description": "test"}, **coco[g],
                                                           "categories": categories}))
    manifest = {"frames": entries,
                "outputs": {"polar_png": True, "fan_png": fan, "fan_height": FAN_HEIGHT if fan else 0},
                "labels": {"classes": CATALOGUE,
                           "instances": [{"id": i, "node": n, "name": name, "class": c, "category_id": k}
                                         for i, n, name, c, k in INSTANCES]}}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return truth
