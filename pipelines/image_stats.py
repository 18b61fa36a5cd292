"""Statistics of sonar images by region, real or simulated (no Blender).

    /usr/bin/python3 pipelines/image_stats.py OUT/images                               # regions from the EXR layers
    /usr/bin/python3 pipelines/image_stats.py OUT/images --seabed 253:453 --water 523:683
    /usr/bin/python3 pipelines/image_stats.py data/real_oculus/ping_*.npy --nearest-first \\
        --seabed 253:453 --water 523:683 --json

Images: the frames of a renderer output folder (frame_NNNNNN.png, 8-bit polar images: rows = range bins, far at
the top; columns = beams), or image files given one by one (PNG, or .npy arrays such as the real pings in
data/real_oculus/). Rows are counted as the renderer writes them, farthest at the top; `--nearest-first` flips
images stored nearest range first (the real pings) on reading.

Regions: `--seabed`, `--water`, `--shadow A:B` (image rows A <= row < B, every column), else per frame from the
EXR ray layers (layers_NNNNNN.exr beside the frames): a pixel whose bin a ray of its beam hits is an echo (the
seabed when the hit is on the surface hit most often, by its surface_id when the layers have one); a pixel with
no hit is water column when it is nearer than the beam's nearest hit, else shadow.

Per region, pooled over the frames:
- mean, std, std/mean of the pixel values;
- histogram: the fraction of pixels in 16 equal bins of 0-255;
- rho_range, rho_beam: lag-1 autocorrelation, the Pearson correlation of the pairs of neighbours both in the
  region, along range (rows r and r + 1 of a column) and across beams (columns c and c + 1 of a row);
- rho_frames: the Pearson correlation of the region's pixels between consecutive frames (mean over the pairs);
and the seabed/water contrast: the seabed's mean over the water column's.
"""
import argparse
import json
import math
import pathlib
import re
import sys

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import pipelines  # noqa: F401  (the checkout's sonarsim)
import sonarsim

FRAME_PNG = re.compile(r"^frame_(\d+)\.png$")
REGIONS = ("water", "seabed", "shadow")
HISTOGRAM_BINS = 16


def parse_range(text, name):
    """'A:B' -> (A, B) with A < B (A or B may be left out: None)."""
    match = re.fullmatch(r"\s*(-?\d*)\s*:\s*(-?\d*)\s*", text or "")
    if not match:
        raise ValueError(f"{name}: expected A:B, got {text!r}")
    a, b = (int(g) if g else None for g in match.groups())
    if a is not None and b is not None and not a < b:
        raise ValueError(f"{name}: expected A < B, got {text!r}")
    return a, b


def frame_files(folder, frames=None):
    """{frame number: PNG path} of the folder's frame_NNNNNN.png, within frames=(A, B) if given."""
    found = {}
    for path in pathlib.Path(folder).iterdir():
        match = FRAME_PNG.match(path.name)
        if match:
            n = int(match.group(1))
            if frames is None or ((frames[0] is None or n >= frames[0]) and (frames[1] is None or n < frames[1])):
                found[n] = path
    if not found:
        raise ValueError(f"{folder}: no frame_NNNNNN.png" + (" in that frame range" if frames else ""))
    return dict(sorted(found.items()))


def read_png(path):
    from PIL import Image  # Debian: python3-pil

    with Image.open(path) as image:
        if image.mode not in ("L", "I;16", "I"):
            raise ValueError(f"{path}: expected a grey sonar image, got mode {image.mode}")
        return np.asarray(image, dtype=np.float64)


def read_image(path, nearest_first=False):
    """A 2-D image (PNG or .npy) as float64, rows farthest first."""
    path = pathlib.Path(path)
    if path.suffix == ".npy":
        image = np.load(path, allow_pickle=False)
        if image.ndim != 2:
            raise ValueError(f"{path}: expected a 2-D array, got shape {image.shape}")
        image = image.astype(np.float64)
    else:
        image = read_png(path)
    return image[::-1] if nearest_first else image


def read_exr_rays(path):
    """{channel: H x W array} of the EXR's 'rays' part."""
    parts = sonarsim.read_exr(path)
    if "rays" not in parts:
        raise ValueError(f"{path}: no 'rays' part (not a sonar-render EXR)")
    return parts["rays"]


def seabed_hits(rays, sonar):
    """(rows, hit): per ray its image row (NaN where it hit nothing in the window) and whether it hit the seabed
    (the surface hit most often)."""
    for needed in ("hit", "range"):
        if needed not in rays:
            raise ValueError(f"the EXR's rays part has no '{needed}' layer")
    geometry = sonarsim.SonarGeometry(sonar)
    beams, samples = geometry.cols, geometry.azimuth_samples
    hit = rays["hit"] > 0.5
    if hit.shape[1] != beams * samples:
        raise ValueError(f"the EXR has {hit.shape[1]} ray columns, sonar.json says {beams} x {samples}")
    seabed = hit.copy()
    if "surface_id" in rays and hit.any():
        ids, counts = np.unique(rays["surface_id"][hit], return_counts=True)
        seabed &= rays["surface_id"] == ids[np.argmax(counts)]
    row = geometry.bin_row(rays["range"])
    inside = hit & (row >= 0)
    return np.where(inside, row, np.nan), seabed & inside


def regions_from_rays(rays, sonar):
    """{region: boolean M x Nb mask} from one frame's ray layers (see the module's text)."""
    rows, seabed = seabed_hits(rays, sonar)
    bins, beams = sonar["range_bins"], sonar["beams"]
    echo = np.zeros((bins, beams), bool)
    on_seabed = np.zeros((bins, beams), bool)
    beam_of = np.broadcast_to(np.arange(rows.shape[1]) // sonar.get("azimuth_samples", 1), rows.shape)
    found = ~np.isnan(rows)
    echo[rows[found].astype(int), beam_of[found]] = True
    on_seabed[rows[seabed].astype(int), beam_of[seabed]] = True
    # The nearest hit of each beam is its lowest echo row; rows below it (nearer) are water.
    row_index = np.arange(bins)[:, None]
    nearest = np.where(echo.any(axis=0), bins - 1 - np.argmax(echo[::-1], axis=0), -1)
    water = ~echo & (row_index > nearest[None, :])
    return {"water": water, "seabed": on_seabed, "shadow": ~echo & ~water}


def regions_from_rows(shape, rows):
    """{region: mask} from {region: (A, B)} image rows."""
    masks = {}
    for name, (a, b) in rows.items():
        height = shape[0]
        a, b = (0 if a is None else a), (height if b is None else b)
        if not 0 <= a < b <= height:
            raise ValueError(f"--{name} {a}:{b} is not a band of the image's {height} rows")
        mask = np.zeros(shape, bool)
        mask[a:b] = True
        masks[name] = mask
    return masks


def pearson(a, b):
    """Pearson correlation of two equally long samples (NaN when either is constant or empty)."""
    if a.size < 2:
        return math.nan
    a, b = a - a.mean(), b - b.mean()
    den = math.sqrt(float(np.sum(a * a)) * float(np.sum(b * b)))
    return float(np.sum(a * b)) / den if den > 0 else math.nan


def neighbour_correlation(images, masks, axis):
    """Lag-1 Pearson correlation of the pairs of neighbours along an axis (0: range, 1: beams) both in the
    region, pooled over the frames."""
    first, second = [], []
    for image, mask in zip(images, masks):
        lo = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        hi = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        both = mask[lo] & mask[hi]
        first.append(image[lo][both])
        second.append(image[hi][both])
    return pearson(np.concatenate(first), np.concatenate(second))


def region_statistics(images, masks):
    """Statistics of one region over frames: images and masks are lists of 2-D arrays of one shape."""
    values = np.concatenate([image[mask] for image, mask in zip(images, masks)])
    if values.size == 0:
        return {"pixels": 0}
    mean, std = float(values.mean()), float(values.std())
    histogram, _ = np.histogram(values, bins=HISTOGRAM_BINS, range=(0.0, 256.0))
    pairs = [pearson(a[m & n], b[m & n]) for a, b, m, n in zip(images, images[1:], masks, masks[1:])]
    pairs = [p for p in pairs if not math.isnan(p)]
    return {"pixels": int(values.size), "mean": mean, "std": std,
            "std_over_mean": std / mean if mean > 0 else math.nan,
            "histogram": [float(h) for h in histogram / values.size],
            "rho_range": neighbour_correlation(images, masks, 0),
            "rho_beam": neighbour_correlation(images, masks, 1),
            "rho_frames": float(np.mean(pairs)) if pairs else math.nan}


def image_statistics(images, masks_per_frame):
    """{region: statistics, 'frames': n, 'contrast': seabed mean / water mean} of a list of images, with per
    frame {region: mask}."""
    stats = {"frames": len(images)}
    for name in REGIONS:
        if all(name in masks for masks in masks_per_frame):
            stats[name] = region_statistics(images, [masks[name] for masks in masks_per_frame])
    water, seabed = stats.get("water", {}), stats.get("seabed", {})
    if water.get("mean") and "mean" in seabed:
        stats["contrast"] = seabed["mean"] / water["mean"]
    return stats


def load_images(inputs, frames=None, nearest_first=False):
    """(images, folder or None): a renderer output folder's frames, or image files."""
    paths = [pathlib.Path(p) for p in inputs]
    if len(paths) == 1 and paths[0].is_dir():
        files = frame_files(paths[0], frames)
        return [read_image(p, nearest_first) for p in files.values()], paths[0], list(files)
    for p in paths:
        if not p.is_file():
            raise ValueError(f"{p}: no such image file")
    return [read_image(p, nearest_first) for p in paths], None, None


def statistics(inputs, rows=None, frames=None, nearest_first=False):
    """Statistics of images (see the module's text); rows = {region: (A, B)} or None (from the EXR layers)."""
    images, folder, numbers = load_images(inputs, frames, nearest_first)
    if any(image.shape != images[0].shape for image in images):
        raise ValueError("the images are not all of one size")
    if rows:
        masks = [regions_from_rows(images[0].shape, rows)] * len(images)
    else:
        if folder is None or not (folder / "sonar.json").is_file():
            raise ValueError("regions need the EXR layers and sonar.json of a renderer output folder, "
                             "or --seabed/--water/--shadow rows")
        sonar = sonarsim.read_sonar_json(folder / "sonar.json")
        masks = []
        for n in numbers:
            exr = folder / f"layers_{n:06d}.exr"
            if not exr.is_file():
                raise ValueError(f"{exr.name}: no EXR layers for frame {n} (render with --exr) and no rows given")
            masks.append(regions_from_rays(read_exr_rays(exr), sonar))
    return image_statistics(images, masks)


def format_table(columns):
    """A Markdown table comparing {label: statistics} side by side."""
    labels = list(columns)
    lines = ["| region | measure | " + " | ".join(labels) + " |", "|---|---|" + "---|" * len(labels)]
    for region in REGIONS:
        if not any(region in columns[label] for label in labels):
            continue
        for key in ("mean", "std_over_mean", "rho_range", "rho_beam", "rho_frames"):
            cells = []
            for label in labels:
                value = columns[label].get(region, {}).get(key)
                cells.append("" if value is None or math.isnan(value) else f"{value:.3f}")
            lines.append(f"| {region} | {key} | " + " | ".join(cells) + " |")
    cells = [f"{columns[label]['contrast']:.2f}" if "contrast" in columns[label] else "" for label in labels]
    lines.append("| seabed/water | contrast | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_command(prog, compute, text, as_json=False):
    """The command line's end: prints compute()'s statistics as JSON or as text(statistics); a bad input is one
    line on stderr naming the program, and exit code 1."""
    try:
        stats = compute()
    except (ValueError, OSError) as error:
        print(f"{prog}: {error}", file=sys.stderr)
        return 1
    print(json.dumps(stats, indent=2) if as_json else text(stats))
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(prog="image_stats.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", help="a renderer output folder, or image files (PNG, .npy)")
    for name in REGIONS:
        p.add_argument(f"--{name}", help=f"the {name} region: image rows A <= row < B")
    p.add_argument("--frames", help="frame numbers A <= f < B of a folder (default: every frame)")
    p.add_argument("--nearest-first", action="store_true", help="the images' first row is the nearest range")
    p.add_argument("--json", action="store_true", help="print JSON")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    return run_command("image_stats", as_json=args.json, compute=lambda: statistics(
        args.inputs, {name: parse_range(getattr(args, name), f"--{name}") for name in REGIONS
                      if getattr(args, name)} or None,
        parse_range(args.frames, "--frames") if args.frames else None, args.nearest_first),
        text=lambda stats: f"{stats['frames']} frames\n" + format_table({"images": stats}))

if __name__ == "__main__":
    sys.exit(main())
