"""Statistics of the seabed in a dataset's sonar images (no Blender).

    /usr/bin/python3 pipelines/seabed_stats.py OUT/images                  # band rows from the EXR layers
    /usr/bin/python3 pipelines/seabed_stats.py OUT/images --rows 60:280    # band rows given
    /usr/bin/python3 pipelines/seabed_stats.py OUT/images --frames 1:11 --json

For the frames of a renderer output folder (frame_NNNNNN.png, 8-bit polar images: rows = range bins, far at
the top; columns = beams), on the seabed band (image rows A <= row < B):

- mean: the mean pixel value;
- std: the standard deviation about each row's mean (each frame's row mean is subtracted first: the
  brightness falls with range, and that trend is the same for every seabed);
- rho_range, rho_beam: lag-1 autocorrelation of those row-centred values along range (between rows r and
  r + 1 of a column) and across beams (between columns c and c + 1 of a row), pooled over the band and the
  frames: sum of products of neighbours / sum of squares;
- saturated: the fraction of band pixels at 255 (clamped: they show nothing of the seabed).

The band: --rows A:B, else found per frame from the EXR ray layers (layers_NNNNNN.exr, `--exr` in
make_dataset.py or sonar-render): each hit ray's range R falls in bin m = ceil((R - Rmin) / (Rmax - Rmin) * M),
image row M - m (sonar.json of the folder gives Rmin, Rmax, M); only the rays on the surface hit most often
(the seabed, by its surface_id when the layers have one) count. In each beam the seabed spans the rows from its
nearest to its farthest hit; the band is the rows every beam spans, less --margin rows at each end (the bins at
the edges of the elevation fan are only partly filled); over several frames, the rows all their bands share.
Objects lying inside the band stay in it: measure a
pose that sees only the seabed (seabed_gallery.py does).
"""
import argparse
import math
import pathlib
import sys

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines.image_stats import frame_files, parse_range, read_exr_rays, read_png, run_command, seabed_hits  # noqa: F401
import sonarsim

DEFAULT_MARGIN = 4


def band_from_rays(rays, sonar, margin=DEFAULT_MARGIN):
    """(A, B): the image rows A <= row < B that every beam's seabed hits span, less margin rows at each end."""
    rows, seabed = seabed_hits(rays, sonar)
    if not (rays["hit"] > 0.5).any():
        raise ValueError("no ray hit anything: no seabed band")
    beams = sonar["beams"]
    rows = np.where(seabed, rows, np.nan)
    per_beam = rows.T.reshape(beams, -1)  # every ray of a beam (its azimuth samples too)
    if np.isnan(per_beam).all(axis=1).any():
        raise ValueError("some beams do not see the seabed: give --rows")
    first = int(np.nanmax(np.nanmin(per_beam, axis=1))) + margin   # the nearest-to-the-top row all beams reach
    last = int(np.nanmin(np.nanmax(per_beam, axis=1))) - margin    # the lowest row all beams reach
    if last < first + 1:
        raise ValueError("the seabed band is less than two rows high after the margin: give --rows")
    return first, last + 1


def lag1(centred, axis):
    """Pooled lag-1 autocorrelation of row-centred values along an axis of a (frames, rows, columns) array."""
    a = np.moveaxis(centred, axis, -1)
    return float(np.sum(a[..., 1:] * a[..., :-1]) / np.sum(a * a)) if np.any(a) else math.nan


def band_statistics(images, bands):
    """Statistics over a list of 2-D images on their seabed bands [(A, B)]: the rows all the bands share."""
    first, last = max(a for a, _ in bands), min(b for _, b in bands)
    if last - first < 2:
        raise ValueError("the frames' seabed bands share fewer than two rows: give --rows")
    stack = np.stack([image[first:last] for image in images])
    centred = stack - stack.mean(axis=2, keepdims=True)  # each frame's row means out
    return {"frames": len(images), "rows": [int(first), int(last)], "pixels": int(stack.size),
            "mean": float(stack.mean()), "std": float(np.sqrt(np.mean(centred ** 2))),
            "rho_range": lag1(centred, 1), "rho_beam": lag1(centred, 2), "saturated": float(np.mean(stack >= 255))}


def dataset_statistics(folder, rows=None, frames=None, margin=DEFAULT_MARGIN):
    """Statistics of a renderer output folder (see the module's text); rows=(A, B) or from the EXR."""
    folder = pathlib.Path(folder)
    files = frame_files(folder, frames)
    images = [read_png(p) for p in files.values()]
    if rows is not None:
        a, b = rows
        height = images[0].shape[0]
        a, b = (0 if a is None else a), (height if b is None else b)
        if not 0 <= a < b <= height or b - a < 2:
            raise ValueError(f"--rows {a}:{b} is not a band of at least two of the image's {height} rows")
        bands = [(a, b)] * len(images)
    else:
        sonar_path = folder / "sonar.json"
        if not sonar_path.is_file():
            raise ValueError(f"{folder}: no sonar.json: give --rows")
        sonar = sonarsim.read_sonar_json(sonar_path)
        bands = []
        for n in files:
            exr = folder / f"layers_{n:06d}.exr"
            if not exr.is_file():
                raise ValueError(f"{exr.name}: no EXR layers for frame {n} (render with --exr) and no --rows")
            bands.append(band_from_rays(read_exr_rays(exr), sonar, margin))
    return band_statistics(images, bands)


def main(argv=None):
    p = argparse.ArgumentParser(prog="seabed_stats.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", help="a renderer output folder (OUT/images of make_dataset.py)")
    p.add_argument("--rows", help="the seabed band: image rows A <= row < B (default: from the EXR layers)")
    p.add_argument("--frames", help="frame numbers A <= f < B (default: every frame of the folder)")
    p.add_argument("--margin", type=int, default=DEFAULT_MARGIN,
                   help=f"rows left out at each end of a band found from the EXR (default {DEFAULT_MARGIN})")
    p.add_argument("--json", action="store_true", help="print JSON")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    return run_command("seabed_stats", as_json=args.json, compute=lambda: dataset_statistics(
        args.folder, parse_range(args.rows, "--rows") if args.rows else None,
        parse_range(args.frames, "--frames") if args.frames else None, args.margin),
        text=lambda stats: f"{stats['frames']} frames, rows {stats['rows'][0]}:{stats['rows'][1]}: "
                           f"mean {stats['mean']:.2f}, std {stats['std']:.2f}, rho_range {stats['rho_range']:.3f}, "
                           f"rho_beam {stats['rho_beam']:.3f}, saturated {100 * stats['saturated']:.2f} %")

if __name__ == "__main__":
    sys.exit(main())
