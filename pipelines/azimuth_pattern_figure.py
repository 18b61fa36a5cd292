"""A bright target seen without and with the beams' azimuth pattern (no Blender).

    /usr/bin/python3 pipelines/azimuth_pattern_figure.py                 # -> docs/realism/azimuth_pattern.png
    /usr/bin/python3 pipelines/azimuth_pattern_figure.py --out FILE.png --sonar didson300

Renders a dark seabed (reflectivity 0.15) with two bright boxes (reflectivity 1, faces towards the sonar) with the
preset (default didson300: 0.3 deg beams), once as it is (azimuth_pattern none: each beam sees its own column) and
once with the sinc^2 pattern of a uniform line array at the preset's azimuth_beam_width_deg, noise and seed
unchanged; writes the two Cartesian fans side by side (left: none, right: sinc2).
"""
import argparse
import base64
import json
import pathlib
import struct
import subprocess
import sys
import tempfile

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO
import sonarsim

ALTITUDE_M, TILT_DEG = 0.6, 10.0
BOXES = (((3.2, 0.25, 0.0), 0.12), ((2.6, -0.55, 0.0), 0.08))  # (centre x, y, z on the seabed), half size; metres


def box_triangles(centre, half):
    """12 triangles of an axis-aligned cube standing on the seabed, world coordinates (Z up)."""
    cx, cy, _ = centre
    lo, hi = (cx - half, cy - half, 0.0), (cx + half, cy + half, 2 * half)
    corners = [(hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]) for i in range(8)]
    faces = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5))
    return corners, [i for f in faces for i in (f[0], f[1], f[2], f[0], f[2], f[3])]


def scene_gltf():
    """The seabed (node 0, material 0) and the boxes (node 1, material 1), glTF (Y up) with an embedded buffer."""
    h = 20.0
    meshes = [([(-h, -h, 0.0), (h, -h, 0.0), (h, h, 0.0), (-h, h, 0.0)], [0, 1, 2, 0, 2, 3])]
    corners, indices = [], []
    for centre, half in BOXES:
        c, i = box_triangles(centre, half)
        indices += [k + len(corners) for k in i]
        corners += c
    meshes.append((corners, indices))
    blob, views, accessors, gltf_meshes = b"", [], [], []
    for m, (points, idx) in enumerate(meshes):
        gl = [(x, z, -y) for x, y, z in points]  # world (x, y, z) -> glTF (x, z, -y)
        pos = b"".join(struct.pack("<3f", *p) for p in gl)
        ind = struct.pack(f"<{len(idx)}H", *idx)
        ind += b"\0" * (-len(ind) % 4)
        views += [{"buffer": 0, "byteOffset": len(blob), "byteLength": len(pos), "target": 34962},
                  {"buffer": 0, "byteOffset": len(blob) + len(pos), "byteLength": 2 * len(idx), "target": 34963}]
        blob += pos + ind
        accessors += [{"bufferView": 2 * m, "componentType": 5126, "count": len(gl), "type": "VEC3",
                       "min": [min(p[k] for p in gl) for k in range(3)], "max": [max(p[k] for p in gl) for k in range(3)]},
                      {"bufferView": 2 * m + 1, "componentType": 5123, "count": len(idx), "type": "SCALAR"}]
        gltf_meshes.append({"primitives": [{"attributes": {"POSITION": 2 * m}, "indices": 2 * m + 1, "material": m}]})
    materials = [{"name": name, "pbrMetallicRoughness": {"baseColorFactor": [c, c, c, 1]}}
                 for name, c in (("mud", 0.15), ("steel", 1.0))]
    return {"asset": {"version": "2.0", "generator": "sonarsim pipelines/azimuth_pattern_figure.py"},
            "scene": 0, "scenes": [{"nodes": [0, 1]}],
            "nodes": [{"name": "seabed", "mesh": 0}, {"name": "targets", "mesh": 1}],
            "meshes": gltf_meshes, "materials": materials,
            "buffers": [{"byteLength": len(blob),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
            "bufferViews": views, "accessors": accessors}


def poses_csv():
    import math
    half = math.radians(TILT_DEG) / 2
    return ("frame,time_s,x,y,z,qw,qx,qy,qz\n"
            f"0,0,0,0,{ALTITUDE_M},{math.cos(half):.17g},0,{math.sin(half):.17g},0\n")


def render_fan(renderer, sonar, out):
    subprocess.run([str(renderer), "--scene", str(out.parent / "scene.gltf"), "--poses", str(out.parent / "poses.csv"),
                    "--sonar", str(sonar), "--out", str(out), "--fan", "--quiet", "--overwrite"], check=True)
    from PIL import Image
    return np.asarray(Image.open(out / "fan_000000.png"))


def main(argv=None):
    p = argparse.ArgumentParser(prog="azimuth_pattern_figure.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--renderer", default=sonarsim.programs.find("sonar-render"),
                   help="sonar-render (default: $SONAR_RENDER, PATH, the newest build*/renderer/sonar-render)")
    p.add_argument("--sonar", default="didson300", help="preset id")
    p.add_argument("--out", default=str(REPO / "docs/realism/azimuth_pattern.png"))
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    preset = json.loads(sonarsim.presets.preset_path(args.sonar).read_text())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        (tmp / "scene.gltf").write_text(json.dumps(scene_gltf()))
        (tmp / "poses.csv").write_text(poses_csv())
        fans = []
        for shape in ("none", "sinc2"):
            d = dict(preset, azimuth_pattern=shape)
            (tmp / f"{shape}.json").write_text(json.dumps(d))
            fans.append(render_fan(args.renderer, tmp / f"{shape}.json", tmp / shape))
    from PIL import Image
    gap = np.full((fans[0].shape[0], 8), 255, np.uint8)
    Image.fromarray(np.hstack([fans[0], gap, fans[1]]), "L").save(args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
