"""A PyTorch view of a Dataset, for learning; PyTorch is imported only here, when asked for.

Each item is a dict of tensors: "frame" (int), "polar" (M x Nb uint8),
"position" (3,) and "orientation" (4,: w, x, y, z) as float64, and, when the
Dataset loads them, "fan", "layers" ({part: {channel: tensor}}) and "truth"
({channel: tensor}, the per-pixel ground truth).
`transform`, if given, is applied to that dict.
"""
import numpy as np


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
