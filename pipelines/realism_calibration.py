"""Simulated images against the real Oculus pings of data/real_oculus (no Blender).

    /usr/bin/python3 pipelines/realism_calibration.py                      # prints the comparison
    /usr/bin/python3 pipelines/realism_calibration.py --docs docs/realism  # also writes its README and picture

Renders, with the oculus_m1200d_2mhz preset (or --sonar), a flat seabed seen as the real pings see theirs: the
seabed band at image rows 253-453 (range lines 250-450 of the pings, 0.71-1.28 m), water column nearer. The sonar
is 0.242 m above the seabed, pitched down 14 deg, so that the near edge of its 12 deg elevation fan meets the
seabed at 0.71 m and its centre at 1.0 m. Three frames at rest, then frames moved forward by fractions of a range
line. Both sets are measured with image_stats.py on the same rows; the moved frames' seabed band is correlated
with the first frame's.
"""
import argparse
import base64
import json
import math
import pathlib
import struct
import subprocess
import sys
import tempfile

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO, image_stats
import sonarsim

REAL = REPO / "data" / "real_oculus"
ROWS = {"seabed": (253, 453), "water": (523, 683)}   # image rows (farthest first) of the pings' lines 250-450, 20-180
ALTITUDE_M, TILT_DEG = 0.242, 14.0
REST_FRAMES = 3
MOVES_M = (0.0005, 0.001, 0.002, 0.004, 0.008)      # forward steps after the frames at rest
TARGETS = {("seabed", "std_over_mean"): (0.523, 0.05), ("seabed", "rho_range"): (0.68, 0.1),
           ("seabed", "rho_beam"): (0.85, 0.1), ("water", "std_over_mean"): (0.45, 0.1),
           ("water", "rho_frames"): (0.50, 0.1)}


def plane_gltf(size=20.0, reflectivity=0.5):
    """A square seabed in the world's z = 0 plane, glTF (Y up) with an embedded buffer."""
    h = size / 2
    positions = [(-h, 0.0, h), (h, 0.0, h), (h, 0.0, -h), (-h, 0.0, -h)]  # world (x, y, 0) -> glTF (x, 0, -y)
    blob = b"".join(struct.pack("<3f", *p) for p in positions) + struct.pack("<6H", 0, 1, 2, 0, 2, 3)
    return {"asset": {"version": "2.0", "generator": "sonarsim pipelines/realism_calibration.py"},
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "seabed", "mesh": 0}],
            "meshes": [{"name": "seabed", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
            "materials": [{"name": "sand", "pbrMetallicRoughness": {"baseColorFactor": [reflectivity, reflectivity,
                                                                                        reflectivity, 1]}}],
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
                            {"buffer": 0, "byteOffset": 48, "byteLength": 12, "target": 34963}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                           "min": [-h, 0.0, -h], "max": [h, 0.0, h]},
                          {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}]}


def poses():
    """Frames 0-2 at rest, then one frame per forward step of MOVES_M."""
    half = math.radians(TILT_DEG) / 2
    q = (math.cos(half), 0.0, math.sin(half), 0.0)  # pitched down: +tilt about body y
    return [sonarsim.Pose(f, f / 10, (x, 0.0, ALTITUDE_M), q) for f, x in enumerate([0.0] * REST_FRAMES + list(MOVES_M))]


def render(renderer, sonar, out):
    scene, poses_path = out / "scene.gltf", out / "poses.csv"
    scene.write_text(json.dumps(plane_gltf()))
    sonarsim.write_pose_csv(poses_path, poses())
    subprocess.run([str(renderer), "--scene", str(scene), "--poses", str(poses_path), "--sonar", sonar,
                    "--out", str(out / "images"), "--quiet", "--overwrite"], check=True)
    return out / "images"


def motion_correlations(folder):
    """[(step m, Pearson correlation of the seabed band with frame 0)]."""
    a, b = ROWS["seabed"]
    first = image_stats.read_png(folder / "frame_000000.png")[a:b].ravel()
    out = [(0.0, image_stats.pearson(first, image_stats.read_png(folder / "frame_000001.png")[a:b].ravel()))]
    for k, step in enumerate(MOVES_M):
        frame = image_stats.read_png(folder / f"frame_{REST_FRAMES + k:06d}.png")[a:b].ravel()
        out.append((step, image_stats.pearson(first, frame)))
    return out


def comparison(real, ours, motion, sonar):
    lines = [image_stats.format_table({"real (3 pings)": real, f"simulated ({sonar}, 3 frames at rest)": ours}), "",
             "| target | real | simulated | within |", "|---|---|---|---|"]
    for (region, key), (value, tolerance) in TARGETS.items():
        got = ours[region][key]
        lines.append(f"| {region} {key} {value} +- {tolerance} | {real[region][key]:.3f} | {got:.3f} | "
                     f"{'yes' if abs(got - value) <= tolerance else 'no'} |")
    rest = ours["seabed"]["rho_frames"]
    lines.append(f"| seabed frames at rest >= 0.95 | {real['seabed']['rho_frames']:.3f} | {rest:.3f} | "
                 f"{'yes' if rest >= 0.95 else 'no'} |")
    lines += ["", "| moved forward (mm) | " + " | ".join(f"{1000 * s:g}" for s, _ in motion) + " |",
              "|---|" + "---|" * len(motion),
              "| seabed band's correlation with frame 0 | " + " | ".join(f"{r:.3f}" for _, r in motion) + " |"]
    return "\n".join(lines)


def picture(real_image, our_image, path):
    """Real ping and simulated frame side by side (polar, farthest range at the top), 8-bit PNG."""
    from PIL import Image
    gap = np.full((real_image.shape[0], 8), 255, np.uint8)
    both = np.hstack([real_image.astype(np.uint8), gap, our_image.astype(np.uint8)])
    Image.fromarray(both, "L").save(path)


def main(argv=None):
    p = argparse.ArgumentParser(prog="realism_calibration.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--renderer", default=sonarsim.programs.find("sonar-render"),
                   help="sonar-render (default: $SONAR_RENDER, PATH, the newest build*/renderer/sonar-render)")
    p.add_argument("--sonar", default="oculus_m1200d_2mhz", help="preset id or description file")
    p.add_argument("--docs", help="write README.md's comparison and real_vs_simulated.png into this folder")
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    real_files = [REAL / f"ping_{k}.npy" for k in range(3)]
    real = image_stats.statistics(real_files, rows=ROWS, nearest_first=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = render(args.renderer, args.sonar, pathlib.Path(tmp))
        ours = image_stats.statistics([folder], rows=ROWS, frames=(0, REST_FRAMES))
        motion = motion_correlations(folder)
        text = comparison(real, ours, motion, args.sonar)
        if args.docs:
            docs = pathlib.Path(args.docs)
            docs.mkdir(parents=True, exist_ok=True)
            picture(image_stats.read_image(real_files[0], nearest_first=True),
                    image_stats.read_png(folder / "frame_000000.png"), docs / "real_vs_simulated.png")
            (docs / "comparison.md").write_text(text + "\n")
    print(json.dumps({"real": real, "simulated": ours, "motion": motion}, indent=2) if args.json else text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
