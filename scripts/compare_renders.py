"""Compares two sonar-render outputs of the same run made by different builds
(e.g. Embree 3 against Embree 4, or two CPUs): every frame's polar PNG and,
when both wrote them, the EXR's ray ranges. Fails (exit 1) beyond the
README's cross-ISA tolerance: ranges within --range-rtol relative, at most
--pixel-fraction of the pixels differing, by at most --max-grey levels.

    /usr/bin/python3 scripts/compare_renders.py DIR_A DIR_B
"""
import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from pipelines.seabed_stats import read_exr_rays, read_png  # noqa: E402


def compare(a, b, range_rtol, pixel_fraction, max_grey):
    names = sorted(p.name for p in a.glob("frame_*.png"))
    if not names or names != sorted(p.name for p in b.glob("frame_*.png")):
        return [f"the frames differ: {len(names)} in {a}, {len(list(b.glob('frame_*.png')))} in {b}"]
    problems, pixels, differing, worst_grey, worst_range = [], 0, 0, 0, 0.0
    for name in names:
        pa, pb = read_png(a / name), read_png(b / name)
        if pa.shape != pb.shape:
            problems.append(f"{name}: sizes {pa.shape} and {pb.shape}")
            continue
        d = np.abs(pa - pb)
        pixels += d.size
        differing += int(np.count_nonzero(d))
        worst_grey = max(worst_grey, int(d.max()) if d.size else 0)
        exr = name.replace("frame_", "layers_").replace(".png", ".exr")
        if (a / exr).is_file() and (b / exr).is_file():
            ra, rb = read_exr_rays(a / exr), read_exr_rays(b / exr)
            hit = (ra["hit"] > 0.5) & (rb["hit"] > 0.5)
            if not np.array_equal(ra["hit"] > 0.5, rb["hit"] > 0.5):
                problems.append(f"{exr}: {int(np.count_nonzero((ra['hit'] > 0.5) != (rb['hit'] > 0.5)))} rays hit in one only")
            if hit.any():
                worst_range = max(worst_range, float(np.max(np.abs(ra["range"][hit] - rb["range"][hit]) / rb["range"][hit])))
    print(f"{len(names)} frames: {differing} of {pixels} pixels differ (at most {worst_grey} grey levels), "
          f"ranges within {worst_range:.2g} relative")
    if differing > pixel_fraction * pixels:
        problems.append(f"{differing} of {pixels} pixels differ (more than {pixel_fraction:g})")
    if worst_grey > max_grey:
        problems.append(f"pixels differ by up to {worst_grey} grey levels (more than {max_grey})")
    if worst_range > range_rtol:
        problems.append(f"ranges differ by up to {worst_range:.3g} relative (more than {range_rtol:g})")
    return problems


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", type=pathlib.Path)
    p.add_argument("b", type=pathlib.Path)
    p.add_argument("--range-rtol", type=float, default=3e-7)
    p.add_argument("--pixel-fraction", type=float, default=1e-6)
    p.add_argument("--max-grey", type=int, default=1)
    args = p.parse_args(argv)
    problems = compare(args.a, args.b, args.range_rtol, args.pixel_fraction, args.max_grey)
    for problem in problems:
        print(f"compare_renders.py: error: {problem}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
