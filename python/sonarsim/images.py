"""Frame files: the 8-bit PNGs (Pillow) and the multi-part EXR of layers (OpenImageIO)."""
import numpy as np

from .errors import DatasetError


def read_png(path):
    """(height, width) uint8 array of a grey PNG."""
    from PIL import Image  # Debian: python3-pil

    try:
        with Image.open(path) as image:
            if image.mode != "L":
                raise DatasetError(path, "", f"expected an 8-bit grey image, got mode {image.mode}")
            return np.asarray(image, dtype=np.uint8).copy()
    except OSError as error:
        raise DatasetError(path, "", f"cannot read: {error}") from None


def read_exr(path):
    """{part name: {channel: (height, width) array}} of every part and channel of a layer file.

    Channels are float32, those the file stores as unsigned integers (ids, exact past 2^24)
    uint32; vectors stored as name.X/.Y/.Z (normal, point_world, point_sonar) are also given together
    as `name`, (height, width, 3).
    """
    try:
        import OpenImageIO as oiio  # Debian: python3-openimageio
    except ImportError:
        raise ImportError("reading EXR layers needs OpenImageIO's Python module "
                          "(Debian: apt-get install python3-openimageio)") from None
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise DatasetError(path, "", f"cannot read: {oiio.geterror()}")
    parts = {}
    try:
        index = 0
        while image.seek_subimage(index, 0):
            spec = image.spec()
            name = spec.getattribute("name") or f"part{index}"
            channels = {}
            for k, channel in enumerate(spec.channelnames):
                stored = spec.channelformat(k)
                kind = oiio.UINT32 if stored.basetype == oiio.UINT32 else oiio.FLOAT
                pixels = image.read_image(index, 0, k, k + 1, kind)
                if pixels is None:
                    raise DatasetError(path, f"part {name}, channel {channel}", f"cannot read: {image.geterror()}")
                channels[channel] = np.asarray(pixels).reshape(spec.height, spec.width)
            for vector in sorted({c[:-2] for c in channels if c.endswith(".X")}):
                if all(f"{vector}.{a}" in channels for a in "XYZ"):
                    channels[vector] = np.stack([channels[f"{vector}.{a}"] for a in "XYZ"], axis=-1)
            parts[name] = channels
            index += 1
    finally:
        image.close()
    if not parts:
        raise DatasetError(path, "", "no image parts")
    return parts
