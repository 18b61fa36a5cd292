"""Draws a labelled run's instance masks, boxes and class names over its frames, tiled into one contact sheet.

    python3 -m sonarsim.vis out/run --out sheet.png [--fan] [--frames A:B] [--columns N] [--shadows]

Each tile is one frame (the polar image, or the fan with --fan) with each
instance's pixels tinted in its colour (one colour per instance id, the same
in every tile), its box (Dataset.boxes: the labels' COCO box, drawn around the
pixels it covers) and its class name and id; with --shadows the instance's
shadow pixels are tinted too, fainter. A tile's caption is "frame N (k)", k the
number of instances in view. Polar images are scaled up by whole
pixels (and their beams widened so that a tile is at most twice as tall as
wide), fans by whole pixels, so that a tile's longer side is about 320 pixels
(--scale N sets the factor). The sheet is written under a temporary name and
renamed, and an existing file is kept unless --overwrite is given.

Layout: a header band of HEADER pixels, then rows of `columns` tiles, each
tile a CAPTION-pixel caption over the scaled image, PAD pixels around and
between tiles: width PAD + columns (tile width + PAD), height HEADER + PAD +
rows (CAPTION + tile height + PAD).
"""
import argparse
import colorsys
import io
import math
import pathlib
import sys

import numpy as np

from .atomic import write_atomically
from .dataset import Dataset
from .errors import DatasetError

HEADER, CAPTION, PAD = 22, 18, 4
TARGET = 320           # about this many pixels on a tile's longer side
ALPHA, SHADOW_ALPHA = 0.45, 0.25
BACKGROUND_RGB = (24, 24, 24)
MAX_FRAMES = 64        # by default; evenly spaced over the frames chosen


def colour(instance_id):
    """The RGB colour of an instance id: hues a golden-ratio step apart, so that neighbouring ids differ."""
    r, g, b = colorsys.hsv_to_rgb((instance_id * 0.618033988749895) % 1.0, 0.85, 1.0)
    return int(round(r * 255)), int(round(g * 255)), int(round(b * 255))


def _font():
    from PIL import ImageFont

    try:
        return ImageFont.truetype("DejaVuSans.ttf", 12)
    except OSError:
        return ImageFont.load_default()


def scales(shape, fan, scale=None):
    """(row factor, column factor) by which a tile's image of `shape` is enlarged."""
    h, w = shape
    widen = 1 if fan else max(1, math.ceil(h / (2 * w)))  # a polar tile's beams: at most about twice as tall as wide
    s = scale or max(1, round(TARGET / max(h, w * widen)))
    return s, s * widen


def tile(image, instances, boxes, shadows=None, scale=(1, 1), font=None, caption=""):
    """The RGB PIL image of one frame: `image` (H, W) uint8, `instances` its instance mask, `boxes` its
    Dataset.boxes(), `shadows` its shadow mask (or None), enlarged by `scale` (rows, columns), under a caption."""
    from PIL import Image, ImageDraw

    font = font or _font()
    rgb = np.repeat(np.asarray(image, np.float32)[:, :, None], 3, axis=2)
    layers = [(instances, ALPHA)] + ([(shadows, SHADOW_ALPHA)] if shadows is not None else [])
    for mask, alpha in layers:
        for box in boxes:
            where = mask == box["id"]
            rgb[where] = (1 - alpha) * rgb[where] + alpha * np.array(colour(box["id"]), np.float32)
    sy, sx = scale
    rgb = np.repeat(np.repeat(np.clip(rgb + 0.5, 0, 255).astype(np.uint8), sy, axis=0), sx, axis=1)
    picture = Image.new("RGB", (rgb.shape[1], rgb.shape[0] + CAPTION), BACKGROUND_RGB)
    picture.paste(Image.fromarray(rgb, "RGB"), (0, CAPTION))
    draw = ImageDraw.Draw(picture)
    draw.text((2, 2), caption, fill=(230, 230, 230), font=font)
    for box in boxes:
        x, y, w, h = box["bbox"]
        # The box's lines just outside the pixels it holds (x, y) to (x + w - 1, y + h - 1).
        line = 2 if min(sx, sy) > 1 else 1
        x0, y0 = x * sx - line, CAPTION + y * sy - line
        x1, y1 = (x + w) * sx - 1 + line, CAPTION + (y + h) * sy - 1 + line
        draw.rectangle((x0, y0, x1, y1), outline=colour(box["id"]), width=line)
        text = f"{box['class']} {box['id']}"
        left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
        tx = min(max(0, x0), max(0, picture.width - (right - left) - 2))
        ty = y0 - (bottom - top) - 4 if y0 - (bottom - top) - 4 >= CAPTION else y1 + 2
        if ty + (bottom - top) + 3 > picture.height:
            ty = y0 + 2
        draw.rectangle((tx, ty, tx + right - left + 3, ty + bottom - top + 3), fill=(0, 0, 0))
        draw.text((tx + 2 - left, ty + 2 - top), text, fill=colour(box["id"]), font=font)
    return picture


def choose_frames(frames, selection=None, limit=MAX_FRAMES):
    """The frame numbers A <= f < B of `selection` ("A:B", "A:", ":B"; None: all), at most `limit` of them,
    evenly spaced."""
    if selection:
        first, sep, last = selection.partition(":")
        try:
            low = int(first) if first else None
            high = int(last) if last else None
        except ValueError:
            raise ValueError(f"--frames: '{selection}' is not A:B (whole frame numbers, A <= f < B)") from None
        if not sep:
            raise ValueError(f"--frames: '{selection}' is not A:B (whole frame numbers, A <= f < B)")
        frames = [f for f in frames if (low is None or f >= low) and (high is None or f < high)]
    if len(frames) > limit:
        frames = [frames[int(round(i))] for i in np.linspace(0, len(frames) - 1, limit)]
    return frames


def contact_sheet(dataset, fan=False, frames=None, columns=None, shadows=False, scale=None, title=""):
    """The PIL image of the sheet of `frames` (frame numbers; default all) of a Dataset with labels."""
    from PIL import Image, ImageDraw

    frames = list(dataset.frames if frames is None else frames)
    if not frames:
        raise ValueError("no frames to draw")
    font = _font()
    shape = dataset.fan_shape() if fan else (dataset.geometry.rows, dataset.geometry.cols)
    sy, sx = scales(shape, fan, scale)
    tw, th = shape[1] * sx, shape[0] * sy + CAPTION
    if columns is None:
        columns = max(1, min(len(frames), round(math.sqrt(len(frames) * th / tw))))
    rows = math.ceil(len(frames) / columns)
    sheet = Image.new("RGB", (PAD + columns * (tw + PAD), HEADER + PAD + rows * (th + PAD)), BACKGROUND_RGB)
    ImageDraw.Draw(sheet).text((PAD, 4), title, fill=(240, 240, 240), font=font)
    for k, frame in enumerate(frames):
        boxes = dataset.boxes(frame, fan)
        image = dataset.fan(frame) if fan else dataset.polar(frame)
        picture = tile(image, dataset.instances(frame, fan), boxes, dataset.shadows(frame, fan) if shadows else None,
                       (sy, sx), font, f"frame {frame} ({len(boxes)})")
        row, col = divmod(k, columns)
        sheet.paste(picture, (PAD + col * (tw + PAD), HEADER + PAD + row * (th + PAD)))
    return sheet


def write_png(image, out, overwrite=False):
    """Saves a PIL image as a PNG at `out` atomically (sonarsim.atomic); an existing file is an error
    (FileExistsError) unless `overwrite`."""
    data = io.BytesIO()
    image.save(data, format="PNG")
    return write_atomically(out, data.getvalue(), overwrite=overwrite, parents=False)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m sonarsim.vis", description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", help="a run's folder (sonar-render --labels)")
    parser.add_argument("--out", required=True, help="the contact sheet to write (PNG)")
    parser.add_argument("--fan", action="store_true", help="draw the fans (--labels --fan) instead of the polar images")
    parser.add_argument("--frames", help="frame numbers A <= f < B (A:B, A: or :B), as sonar-render's --frames")
    parser.add_argument("--columns", type=int, help="tiles a row (default: about a square sheet)")
    parser.add_argument("--limit", type=int, default=MAX_FRAMES,
                        help=f"at most this many frames, evenly spaced (default {MAX_FRAMES})")
    parser.add_argument("--scale", type=int, help="enlarge each image by this whole factor (default: about "
                                                  f"{TARGET} pixels a tile)")
    parser.add_argument("--shadows", action="store_true", help="tint the instances' shadows too")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    for name in ("columns", "limit", "scale"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name} must be at least 1, got {value}")
    out = pathlib.Path(args.out)
    try:
        if out.exists() and not args.overwrite:
            raise FileExistsError(f"{out}: exists (give --overwrite to replace it)")
        if not out.parent.is_dir():
            raise FileNotFoundError(f"{out}: no folder {out.parent}")
        dataset = Dataset(args.folder, fan=args.fan, labels=True)
        frames = choose_frames(dataset.frames, args.frames, args.limit)
        if not frames:
            raise ValueError(f"--frames {args.frames}: no frame of {args.folder} is in that range")
        picked = "" if len(frames) == len(dataset.frames) else f", {len(frames)} of {len(dataset.frames)} frames"
        title = f"{dataset.folder.name}: {'fan' if args.fan else 'polar'}{picked}"
        write_png(contact_sheet(dataset, args.fan, frames, args.columns, args.shadows, args.scale, title), out,
                  args.overwrite)
    except FileExistsError as error:
        message = str(error) if str(error).startswith(str(out)) else f"{out}: exists (give --overwrite to replace it)"
        print(f"sonarsim.vis: {message}", file=sys.stderr)
        return 1
    except (DatasetError, ValueError, OSError) as error:
        print(f"sonarsim.vis: {error}", file=sys.stderr)
        return 1
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
