"""A dataset folder as sonar-render writes it (README, What a run writes).

    frame_NNNNNN.png    polar image, M x Nb uint8
    fan_NNNNNN.png      Cartesian fan (--fan)
    layers_NNNNNN.exr   parts "rays" (Nr x Nb*S) and "image" (M x Nb) (--exr); the image part
                        also holds the per-pixel ground truth with --ground-truth
    poses_gt.csv        every pose of the trajectory
    sonar.json          the resolved sonar description
    manifest.json       the run; manifest_frames_A-B.json for each run of a split one
    labels_NNNNNN.json  with --labels: the frame's instances, classes and boxes, and its masks
                        instances_, classes_, shadows_NNNNNN.png (fan_* with --fan) (labels.py)
    coco_polar.json     with --labels: the COCO detection file of the polar images (coco_fan.json: the fans')

The frames are those the folder's manifests list (several runs may have
written one folder), and a frame's files those its manifest entry lists: a
file is found by the name the renderer gave it (product_NNNNNN.ext, the
polar image's product being "frame"), never by a name made again here. A
Dataset is a sequence: dataset[i] is the i-th frame (by frame number) with its
pose, its polar image and, if asked for, its fan, its layers, its per-pixel
ground truth and its labels.
"""
from dataclasses import dataclass
import pathlib
import re

from . import labels as _labels
from .errors import DatasetError, read_json
from .images import read_exr, read_png
from .poses import read_pose_csv
from .sonar import SonarGeometry, read_sonar_json

_MANIFEST = re.compile(r"manifest(_frames_-?\d*--?\d*)?\.json")
_FRAME_FILE = re.compile(r"(?P<product>[a-z][a-z_]*)_(?P<frame>-?\d+)\.[a-z]+")


@dataclass
class Frame:
    frame: int            # the pose CSV's frame number
    time_s: float
    pose: object          # poses.Pose
    polar: object         # (M, Nb) uint8
    fan: object = None    # (H, W) uint8, when asked for
    layers: object = None  # {part: {channel: array}}, when asked for
    truth: object = None   # {channel: (M, Nb) or (M, Nb, 3) array} of the per-pixel ground truth, when asked for
    labels: object = None  # {"instances", "classes", "shadows": uint16 masks, "boxes": list}, fan_* too with the fan


class Dataset:
    """The frames of a sonar-render output folder. `fan`, `layers`, `ground_truth` and `labels` say what dataset[i]
    loads besides the polar image and the pose."""

    def __init__(self, folder, fan=False, layers=False, ground_truth=False, labels=False):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise DatasetError(self.folder, "", "not a folder")
        self.load_fan, self.load_layers, self.load_truth, self.load_labels = fan, layers, ground_truth, labels
        self.sonar = read_sonar_json(self.folder / "sonar.json")
        self.geometry = SonarGeometry(self.sonar)
        self.manifests = {p.name: read_json(p) for p in sorted(self.folder.iterdir()) if _MANIFEST.fullmatch(p.name)}
        if not self.manifests:
            raise DatasetError(self.folder, "", "no manifest.json (not a sonar-render output folder)")
        self._entries, self._files, self._listed_in = {}, {}, {}
        self._fan_shape = self._categories = None
        for name, manifest in self.manifests.items():
            frames = manifest.get("frames") if isinstance(manifest, dict) else None
            if not isinstance(frames, list):
                raise DatasetError(self.folder / name, "field frames", "a list of frames is needed")
            for k, entry in enumerate(frames):
                if not isinstance(entry, dict) or isinstance(entry.get("frame"), bool) \
                        or not isinstance(entry.get("frame"), int) or not isinstance(entry.get("files"), list):
                    raise DatasetError(self.folder / name, f"field frames[{k}]", "needs an integer frame and files")
                f = entry["frame"]
                self._entries[f] = entry
                self._listed_in[f] = (self.folder / name, f"field frames[{k}].files")
                self._files[f] = {}
                for file in entry["files"]:
                    match = _FRAME_FILE.fullmatch(file) if isinstance(file, str) else None
                    if match and int(match["frame"]) == f:
                        self._files[f][match["product"]] = file
        self.frames = sorted(self._entries)
        poses_path = self.folder / "poses_gt.csv"
        self.poses = {p.frame: p for p in read_pose_csv(poses_path)}
        for f in self.frames:
            if f not in self.poses:
                raise DatasetError(poses_path, "", f"no pose for frame {f}, which the manifest lists")
        if fan and not self.has("fan"):
            raise DatasetError(self.folder, "", "no fan images (render with --fan)")
        if layers and not self.has("layers"):
            raise DatasetError(self.folder, "", "no EXR layers (render with --exr)")
        if ground_truth and not (self.has("layers") and self.truth_channels()):
            raise DatasetError(self.folder, "", "no per-pixel ground truth (render with --ground-truth)")
        if labels and not all(self.has(kind) for kind in ("labels",) + _labels.MASKS):
            raise DatasetError(self.folder, "", "no labels (render with --labels)")
        if labels and fan and not all(self.has(f"fan_{kind}") for kind in _labels.MASKS):
            raise DatasetError(self.folder, "", "no fan labels (render with --labels --fan)")

    @property
    def manifest(self):
        """The run's manifest (manifest.json, else the first manifest_frames_*.json)."""
        return self.manifests.get("manifest.json", next(iter(self.manifests.values())))

    @staticmethod
    def _product(kind):
        """The product name a kind's files carry: 'frame' for the polar image, else the kind itself."""
        return "frame" if kind == "polar" else kind

    def has(self, kind):
        """Whether every frame has a file of this kind: 'polar', 'fan', 'layers', 'labels', 'instances', 'classes',
        'shadows', 'fan_instances', ... (the name before _NNNNNN in the file names the manifests list)."""
        return all(self._product(kind) in self._files[f] for f in self.frames)

    def files(self, frame):
        """The names of a frame's files, as its manifest entry lists them."""
        return list(self._entries[frame]["files"])

    def path(self, frame, kind):
        """The frame's file of this kind (see has()), as its manifest entry names it."""
        if frame not in self._files:
            raise KeyError(f"no frame {frame} in {self.folder}")
        name = self._files[frame].get(self._product(kind))
        if name is None:
            source, field = self._listed_in[frame]
            raise DatasetError(source, field, f"frame {frame} lists no {self._product(kind)}_ file")
        return self.folder / name

    def _image(self, frame, kind, shape):
        path = self.path(frame, kind)
        image = read_png(path)
        if shape is not None and image.shape != shape:
            raise DatasetError(path, "", f"is {image.shape[0]} x {image.shape[1]} pixels, sonar.json gives "
                                         f"{shape[0]} x {shape[1]}")
        return image

    def polar(self, frame):
        """(M, Nb) uint8: the final polar image of a frame (by frame number)."""
        return self._image(frame, "polar", (self.geometry.rows, self.geometry.cols))

    def fan(self, frame):
        """(H, W) uint8: the frame's fan image."""
        return self._image(frame, "fan", None)

    def fan_geometry(self):
        """The FanGeometry of the folder's fan images (their height from the first one)."""
        return self.geometry.fan(self.fan_shape()[0])

    def fan_shape(self):
        """(height, width) of the folder's fan images (the first one's)."""
        if self._fan_shape is None:
            from PIL import Image  # reads the header only

            path = self.path(self.frames[0], "fan")
            try:
                with Image.open(path) as image:
                    self._fan_shape = (image.height, image.width)
            except OSError as error:
                raise DatasetError(path, "", f"cannot read: {error}") from None
        return self._fan_shape

    # --- labels (sonar-render --labels; sonarsim.labels) ---

    def _mask(self, frame, kind, fan):
        shape = self.fan_shape() if fan else (self.geometry.rows, self.geometry.cols)
        return _labels.read_mask(self.path(frame, f"fan_{kind}" if fan else kind), shape)

    def instances(self, frame, fan=False):
        """(M, Nb) uint16 (the fan's (H, W) with fan=True): each pixel's instance id, 0 for background."""
        return self._mask(frame, "instances", fan)

    def classes(self, frame, fan=False):
        """uint16 mask of each pixel's category id (categories), 0 for background."""
        return self._mask(frame, "classes", fan)

    def shadows(self, frame, fan=False):
        """uint16 mask: the id of the instance whose acoustic shadow each pixel is in, 0 elsewhere."""
        return self._mask(frame, "shadows", fan)

    def labels(self, frame):
        """The frame's labels_NNNNNN.json, checked (sonarsim.labels.read_labels)."""
        path = self.path(frame, "labels")
        data = _labels.read_labels(path)
        if data["frame"] != frame:
            raise DatasetError(path, "field frame", f"is {data['frame']}, the manifest lists it as frame {frame}")
        return data

    def boxes(self, frame, fan=False):
        """The frame's instances with pixels in that geometry: [{"id", "node", "name", "class", "category_id",
        "pixels", "bbox": [x, y, w, h]}] (x the first column, y the first row, w and h in pixels: COCO's convention)."""
        return self._boxes(frame, self.labels(frame), fan)

    def _boxes(self, frame, labels, fan):
        """boxes() of the frame's labels already read (`labels`: labels(frame))."""
        geometry = "fan" if fan else "polar"
        path = self.path(frame, "labels")
        out = []
        for k, entry in enumerate(labels["instances"]):
            if geometry not in entry:
                raise DatasetError(path, f"field instances[{k}].fan", "missing (render with --labels --fan)")
            if entry[geometry]["pixels"] > 0:
                out.append({key: entry[key] for key in ("id", "node", "name", "class", "category_id")}
                           | {"pixels": entry[geometry]["pixels"], "bbox": list(entry[geometry]["bbox"])})
        return out

    @property
    def categories(self):
        """{category id: class name} of the run's class catalogue (the manifest's labels.classes)."""
        if self._categories is None:
            name = next(n for n, m in self.manifests.items() if m is self.manifest)
            labels = self.manifest.get("labels")
            if not isinstance(labels, dict) or "classes" not in labels:
                raise DatasetError(self.folder / name, "field labels.classes", "missing (render with --labels)")
            self._categories = _labels.parse_catalogue(labels["classes"], self.folder / name, "labels.classes")
        return self._categories

    def coco(self, fan=False):
        """The folder's COCO detection file, coco_polar.json (coco_fan.json with fan=True), parsed and checked
        (sonarsim.labels.read_coco)."""
        path = self.folder / f"coco_{'fan' if fan else 'polar'}.json"
        if not path.is_file() and any(self.folder.glob(f"{path.stem}_frames_*.json")):
            raise DatasetError(path, "", "missing: the folder holds shards' files (sonar-render --merge-shards)")
        return _labels.read_coco(path)

    def layers(self, frame):
        """{part: {channel: array}} of the frame's EXR: 'rays' (Nr x Nb*S) and 'image' (M x Nb)."""
        path = self.path(frame, "layers")
        parts = read_exr(path)
        g = self.geometry
        for part, shape in (("rays", (g.rays_per_beam, g.cols * g.azimuth_samples)), ("image", (g.rows, g.cols))):
            if part not in parts:
                raise DatasetError(path, f"part {part}", "missing")
            got = next(iter(parts[part].values())).shape[:2]
            if got != shape:
                raise DatasetError(path, f"part {part}", f"is {got[0]} x {got[1]}, sonar.json gives "
                                                         f"{shape[0]} x {shape[1]}")
        return parts

    def truth_channels(self):
        """The per-pixel ground truth's channels every manifest of the folder lists (layers.image.ground_truth)."""
        lists = []
        for name, manifest in self.manifests.items():
            channels = manifest.get("layers", {}).get("image", {}).get("ground_truth", [])
            if not isinstance(channels, list) or not all(isinstance(c, str) for c in channels):
                raise DatasetError(self.folder / name, "field layers.image.ground_truth", "a list of channel names is needed")
            lists.append(channels)
        return [c for c in lists[0] if all(c in other for other in lists)] if lists else []

    def truth(self, frame, layers=None):
        """{channel: array} of the frame's per-pixel ground truth (M x Nb; points (M, Nb, 3)): elevation and
        elevation_spread (rad), point_world and point_sonar (m), object_id (uint32, see surface_ids()),
        object_share, shadow (bool). `layers`: the frame's layers if already read."""
        parts = layers if layers is not None else self.layers(frame)
        image = parts["image"]
        truth = {}
        for channel in self.truth_channels():
            if channel not in image:
                raise DatasetError(self.path(frame, "layers"), f"part image, channel {channel}",
                                   "missing (the manifest lists it)")
            truth[channel] = image[channel]
        for vector in {c[:-2] for c in truth if c.endswith(".X")}:
            truth[vector] = image[vector]
        if "shadow" in truth:
            truth["shadow"] = truth["shadow"] > 0.5
        return truth

    def pose(self, frame):
        return self.poses[frame]

    def surface_ids(self):
        """{surface_id: glTF node name} of the objects the layers' surface_id channel names (0: no hit)."""
        entries = self.manifest.get("surface_ids", [])
        return {e["id"]: e["name"] for e in entries}

    def __len__(self):
        return len(self.frames)

    def frame_labels(self, frame, fan=False):
        """{"instances", "classes", "shadows": masks, "boxes": boxes()}, and the same as fan_* with fan=True."""
        out, labels = {}, self.labels(frame)  # one read of the labels file for both geometries
        for prefix, in_fan in (("", False), ("fan_", True)) if fan else (("", False),):
            for kind in _labels.MASKS:
                out[prefix + kind] = self._mask(frame, kind, in_fan)
            out[prefix + "boxes"] = self._boxes(frame, labels, in_fan)
        return out

    def __getitem__(self, index):
        frame = self.frames[index]
        layers = self.layers(frame) if self.load_layers or self.load_truth else None
        return Frame(frame, self._entries[frame].get("time_s", self.poses[frame].time_s), self.poses[frame],
                     self.polar(frame), self.fan(frame) if self.load_fan else None,
                     layers if self.load_layers else None,
                     self.truth(frame, layers) if self.load_truth else None,
                     self.frame_labels(frame, self.load_fan) if self.load_labels else None)

    def torch(self, transform=None):
        """This dataset as a torch.utils.data.Dataset (needs PyTorch; see sonarsim.torch_adapter)."""
        from .torch_adapter import TorchDataset
        return TorchDataset(self, transform)

    def detection(self, fan=False, transform=None):
        """A torch.utils.data.Dataset for detection: items (image, target) with target's boxes, labels and masks
        (needs PyTorch and labels; see sonarsim.torch_adapter.DetectionDataset)."""
        from .torch_adapter import DetectionDataset
        return DetectionDataset(self, fan, transform)
