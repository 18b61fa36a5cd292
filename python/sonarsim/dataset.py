"""A dataset folder as sonar-render writes it (README, What a run writes).

    frame_NNNNNN.png    polar image, M x Nb uint8
    fan_NNNNNN.png      Cartesian fan (--fan)
    layers_NNNNNN.exr   parts "rays" (Nr x Nb*S) and "image" (M x Nb) (--exr); the image part
                        also holds the per-pixel ground truth with --ground-truth
    poses_gt.csv        every pose of the trajectory
    sonar.json          the resolved sonar description
    manifest.json       the run; manifest_frames_A-B.json for each run of a split one

The frames are those the folder's manifests list (several runs may have
written one folder). A Dataset is a sequence: dataset[i] is the i-th frame
(by frame number) with its pose, its polar image and, if asked for, its fan,
its layers and its per-pixel ground truth.
"""
from dataclasses import dataclass
import json
import pathlib
import re

from .errors import DatasetError
from .images import read_exr, read_png
from .poses import read_pose_csv
from .sonar import SonarGeometry, read_sonar_json

_MANIFEST = re.compile(r"manifest(_frames_-?\d*--?\d*)?\.json")


@dataclass
class Frame:
    frame: int            # the pose CSV's frame number
    time_s: float
    pose: object          # poses.Pose
    polar: object         # (M, Nb) uint8
    fan: object = None    # (H, W) uint8, when asked for
    layers: object = None  # {part: {channel: array}}, when asked for
    truth: object = None   # {channel: (M, Nb) or (M, Nb, 3) array} of the per-pixel ground truth, when asked for


def _read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as error:
        raise DatasetError(path, "", error.strerror) from None
    except json.JSONDecodeError as error:
        raise DatasetError(path, f"line {error.lineno}", f"not JSON: {error.msg}") from None


class Dataset:
    """The frames of a sonar-render output folder. `fan` and `layers` say what dataset[i] loads besides
    the polar image and the pose."""

    def __init__(self, folder, fan=False, layers=False, ground_truth=False):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise DatasetError(self.folder, "", "not a folder")
        self.load_fan, self.load_layers, self.load_truth = fan, layers, ground_truth
        self.sonar = read_sonar_json(self.folder / "sonar.json")
        self.geometry = SonarGeometry(self.sonar)
        self.manifests = {p.name: _read_json(p) for p in sorted(self.folder.iterdir()) if _MANIFEST.fullmatch(p.name)}
        if not self.manifests:
            raise DatasetError(self.folder, "", "no manifest.json (not a sonar-render output folder)")
        self._entries = {}
        for name, manifest in self.manifests.items():
            frames = manifest.get("frames") if isinstance(manifest, dict) else None
            if not isinstance(frames, list):
                raise DatasetError(self.folder / name, "field frames", "a list of frames is needed")
            for k, entry in enumerate(frames):
                if not isinstance(entry, dict) or isinstance(entry.get("frame"), bool) \
                        or not isinstance(entry.get("frame"), int) or not isinstance(entry.get("files"), list):
                    raise DatasetError(self.folder / name, f"field frames[{k}]", "needs an integer frame and files")
                self._entries[entry["frame"]] = entry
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

    @property
    def manifest(self):
        """The run's manifest (manifest.json, else the first manifest_frames_*.json)."""
        return self.manifests.get("manifest.json", next(iter(self.manifests.values())))

    def has(self, kind):
        """Whether every frame has a file of this kind: 'polar', 'fan' or 'layers'."""
        return all(any(f.startswith(self._prefix(kind)) for f in self._entries[n]["files"]) for n in self.frames)

    @staticmethod
    def _prefix(kind):
        return {"polar": "frame_", "fan": "fan_", "layers": "layers_"}[kind]

    def path(self, frame, kind):
        suffix = ".exr" if kind == "layers" else ".png"
        return self.folder / f"{self._prefix(kind)}{frame:06d}{suffix}"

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
        return self.geometry.fan(self.fan(self.frames[0]).shape[0])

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

    def __getitem__(self, index):
        frame = self.frames[index]
        layers = self.layers(frame) if self.load_layers or self.load_truth else None
        return Frame(frame, self._entries[frame].get("time_s", self.poses[frame].time_s), self.poses[frame],
                     self.polar(frame), self.fan(frame) if self.load_fan else None,
                     layers if self.load_layers else None,
                     self.truth(frame, layers) if self.load_truth else None)

    def torch(self, transform=None):
        """This dataset as a torch.utils.data.Dataset (needs PyTorch; see sonarsim.torch_adapter)."""
        from .torch_adapter import TorchDataset
        return TorchDataset(self, transform)
