"""A PyTorch view of a Dataset, for learning; PyTorch is imported only here, when asked for.

Each item is a dict of tensors: "frame" (int), "polar" (M x Nb uint8),
"position" (3,) and "orientation" (4,: w, x, y, z) as float64, and, when the
Dataset loads them, "fan", "layers" ({part: {channel: tensor}}) and "truth"
({channel: tensor}, the per-pixel ground truth).
`transform`, if given, is applied to that dict.

DetectionDataset (Dataset.detection()) is the view for detection and instance
segmentation, as torchvision's detection models take it: each item is
(image, target), image a float32 (1, H, W) tensor in [0, 1] (the polar image,
or the fan), target {"boxes": float32 (N, 4) x0, y0, x1, y1 in pixels
(x1 = x + w, y1 = y + h of the labels' COCO boxes), "labels": int64 (N,)
category ids, "masks": uint8 (N, H, W), "image_id": the frame number,
"area": float32 (N,) pixel counts, "iscrowd": int64 (N,) zeros}, one row for
each instance with pixels in that geometry, in the labels file's order.
`transform`, if given, is applied to (image, target) and returns the pair.
"""
import numpy as np

from .errors import DatasetError


def _torch():
    try:
        import torch
    except ImportError:
        raise ImportError("the PyTorch adapter needs PyTorch (Debian: apt-get install python3-torch)") from None
    return torch


def item(sample, torch):
    """The dict of tensors for one sonarsim Frame."""
    out = {"frame": sample.frame,
           "polar": torch.from_numpy(np.ascontiguousarray(sample.polar)),
           "position": torch.from_numpy(np.asarray(sample.pose.position, np.float64)),
           "orientation": torch.from_numpy(np.asarray(sample.pose.orientation, np.float64))}
    if sample.fan is not None:
        out["fan"] = torch.from_numpy(np.ascontiguousarray(sample.fan))
    # torch has no uint32: ids become int64 (exact).
    def tensors(channels):
        return {name: torch.from_numpy(a.astype(np.int64) if a.dtype == np.uint32 else np.ascontiguousarray(a))
                for name, a in channels.items()}

    if sample.layers is not None:
        out["layers"] = {part: tensors(channels) for part, channels in sample.layers.items()}
    if getattr(sample, "truth", None) is not None:
        out["truth"] = tensors(sample.truth)
    return out


def TorchDataset(dataset, transform=None):
    """A torch.utils.data.Dataset over `dataset` (a sonarsim.Dataset)."""
    torch = _torch()

    class _TorchDataset(torch.utils.data.Dataset):
        def __len__(self):
            return len(dataset)

        def __getitem__(self, index):
            out = item(dataset[index], torch)
            return transform(out) if transform else out

    return _TorchDataset()


def detection_item(frame, image, boxes, instances, torch):
    """(image, target) of one frame: `image` its (H, W) uint8 picture, `boxes` Dataset.boxes() of that geometry,
    `instances` its (H, W) instance mask."""
    n = len(boxes)
    xywh = np.array([b["bbox"] for b in boxes], np.float32).reshape(n, 4)
    corners = np.concatenate([xywh[:, :2], xywh[:, :2] + xywh[:, 2:]], axis=1)
    ids = np.array([b["id"] for b in boxes], np.int64).reshape(n, 1, 1)
    target = {"boxes": torch.from_numpy(corners),
              "labels": torch.from_numpy(np.array([b["category_id"] for b in boxes], np.int64)),
              "masks": torch.from_numpy((np.asarray(instances)[None, :, :] == ids).astype(np.uint8)),
              "image_id": int(frame),
              "area": torch.from_numpy(np.array([b["pixels"] for b in boxes], np.float32)),
              "iscrowd": torch.from_numpy(np.zeros(n, np.int64))}
    picture = torch.from_numpy((np.asarray(image, np.float32) / np.float32(255))[None, :, :])
    return picture, target


def DetectionDataset(dataset, fan=False, transform=None):
    """A torch.utils.data.Dataset of (image, target) over `dataset` (a sonarsim.Dataset of a run with labels),
    in the polar images' geometry or, with fan=True, the fans'."""
    torch = _torch()
    if not all(dataset.has(kind) for kind in (("labels", "fan", "fan_instances") if fan else ("labels", "instances"))):
        raise DatasetError(dataset.folder, "", "no fan labels (render with --labels --fan)" if fan
                           else "no labels (render with --labels)")

    class _DetectionDataset(torch.utils.data.Dataset):
        def __len__(self):
            return len(dataset)

        def __getitem__(self, index):
            frame = dataset.frames[index]
            image = dataset.fan(frame) if fan else dataset.polar(frame)
            out = detection_item(frame, image, dataset.boxes(frame, fan), dataset.instances(frame, fan), torch)
            return transform(*out) if transform else out

    return _DetectionDataset()
