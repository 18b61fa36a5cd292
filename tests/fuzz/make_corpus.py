#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpus (tests/fuzz/corpus/): small valid and
near-valid glTF/GLB scenes, pose CSVs and sonar descriptions, each near-valid
one (near_*) with the error it must get in NAME.expect (replay_main.cpp).
Deterministic: running it again gives the same files.

    /usr/bin/python3 tests/fuzz/make_corpus.py

A glTF seed may carry the files it names after it, each introduced by a line
"==> NAME <==" (see gltf_scene_fuzz.cpp)."""
import base64
import io
import json
import struct
from pathlib import Path

from PIL import Image

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CORPUS = HERE / "corpus"


def png(width, height, mode="L", seed=1):
    img = Image.new(mode, (width, height))
    channels = len(mode)
    img.putdata([tuple((x * 37 + y * 91 + c * 53 + seed) % 256 for c in range(channels)) if channels > 1
                 else (x * 37 + y * 91 + seed) % 256 for y in range(height) for x in range(width)])
    out = io.BytesIO()
    img.save(out, format="PNG")
    return out.getvalue()


class Gltf:
    """A glTF document with one binary buffer built up as accessors are added."""

    def __init__(self):
        self.doc = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": [],
                    "meshes": [], "nodes": []}
        self.bin = bytearray()

    def view(self, data, target=None, stride=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            v["target"] = target
        if stride:
            v["byteStride"] = stride
        self.bin += data
        self.doc["bufferViews"].append(v)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, component=5126, target=None, normalized=False):
        fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B", 5120: "b", 5122: "h"}[component]
        flat = [c for v in values for c in (v if isinstance(v, (list, tuple)) else [v])]
        view = self.view(struct.pack("<%d%s" % (len(flat), fmt), *flat), target)
        a = {"bufferView": view, "componentType": component, "count": len(values), "type": kind}
        if normalized:
            a["normalized"] = True
        if kind == "VEC3" and component == 5126:
            a["min"] = [min(v[i] for v in values) for i in range(3)]
            a["max"] = [max(v[i] for v in values) for i in range(3)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def mesh(self, primitives, name=None):
        m = {"primitives": primitives}
        if name:
            m["name"] = name
        self.doc["meshes"].append(m)
        return len(self.doc["meshes"]) - 1

    def node(self, **fields):
        self.doc["nodes"].append(fields)
        return len(self.doc["nodes"]) - 1

    def image(self, data, embed=True, uri=None, mime="image/png"):
        self.doc.setdefault("images", [])
        if embed == "view":
            self.doc["images"].append({"bufferView": self.view(data), "mimeType": mime})
        elif embed:
            self.doc["images"].append({"uri": "data:%s;base64,%s" % (mime, base64.b64encode(data).decode())})
        else:
            self.doc["images"].append({"uri": uri})
        return len(self.doc["images"]) - 1

    def texture(self, image, sampler=None):
        self.doc.setdefault("textures", [])
        t = {"source": image}
        if sampler is not None:
            t["sampler"] = sampler
        self.doc["textures"].append(t)
        return len(self.doc["textures"]) - 1

    def finish_embedded(self):
        self.doc["buffers"] = [{"byteLength": len(self.bin),
                                "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        return json.dumps(self.doc, separators=(",", ":")).encode()

    def finish_external(self, name):
        self.doc["buffers"] = [{"byteLength": len(self.bin), "uri": name}]
        return json.dumps(self.doc, separators=(",", ":")).encode() + b"\n==> " + name.encode() + b" <==\n" + bytes(self.bin)

    def finish_glb(self):
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        js = json.dumps(self.doc, separators=(",", ":")).encode()
        js += b" " * (-len(js) % 4)
        binary = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        chunks = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binary), 0x004E4942) + binary
        return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


QUAD = [(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)]
QUAD_UV = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]
QUAD_IDX = [0, 2, 1, 0, 3, 2]


def triangle():
    g = Gltf()
    pos = g.accessor([(0.0, -1.0, 0.0), (1.0, -1.0, 0.0), (0.0, -1.0, 1.0)], "VEC3", target=34962)
    g.node(mesh=g.mesh([{"attributes": {"POSITION": pos}}]))
    g.doc["scenes"] = [{"nodes": [0]}]
    g.doc["scene"] = 0
    return g


def quad(g, index_component=5123, material=None, normals=True, uv=True, tangents=False):
    attrs = {"POSITION": g.accessor(QUAD, "VEC3", target=34962)}
    if normals:
        attrs["NORMAL"] = g.accessor([(0.0, 1.0, 0.0)] * 4, "VEC3")
    if uv:
        attrs["TEXCOORD_0"] = g.accessor(QUAD_UV, "VEC2")
    if tangents:
        attrs["TANGENT"] = g.accessor([(1.0, 0.0, 0.0, 1.0)] * 4, "VEC4")
    prim = {"attributes": attrs, "indices": g.accessor(QUAD_IDX, "SCALAR", index_component, target=34963)}
    if material is not None:
        prim["material"] = material
    return g.mesh([prim], "quad")


def hierarchy():
    """Nodes: a root scaled and translated, children by TRS and by matrix, one mesh instanced thrice."""
    g = Gltf()
    m = quad(g)
    child_a = g.node(mesh=m, translation=[3.0, 0.0, 0.0], rotation=[0.0, 0.3826834, 0.0, 0.9238795])
    child_b = g.node(mesh=m, matrix=[2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2, 0, 0, -1, 0, 1], name="by_matrix")
    leaf = g.node(mesh=m, scale=[0.5, 0.5, 0.5])
    g.doc["nodes"][child_b]["children"] = [leaf]
    root = g.node(children=[child_a, child_b], translation=[0.0, -2.0, 0.0], scale=[1.0, 1.0, 1.0], name="root")
    g.doc["scenes"] = [{"nodes": [root]}, {"nodes": [child_a]}]
    g.doc["scene"] = 0
    return g


def textured(embed=True, normal_map=False, transform=False):
    g = Gltf()
    g.doc["samplers"] = [{"wrapS": 33071, "wrapT": 33648, "magFilter": 9729, "minFilter": 9987}]
    base = g.texture(g.image(png(4, 4), embed, "sand.png"), 0)
    mat = {"name": "sand", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.5, 0.4, 1.0],
                                                    "baseColorTexture": {"index": base, "texCoord": 0}}}
    if transform:
        mat["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
            "KHR_texture_transform": {"offset": [0.5, 0.25], "rotation": 0.3, "scale": [2.0, 3.0]}}
        g.doc["extensionsUsed"] = ["KHR_texture_transform"]
    if normal_map:
        nt = g.texture(g.image(png(2, 2, "RGB", 7), "view"))
        mat["normalTexture"] = {"index": nt, "scale": 0.5}
    g.doc["materials"] = [mat]
    g.node(mesh=quad(g, material=0, tangents=normal_map))
    return g


def sparse():
    """POSITION with a sparse substitution, and an accessor of zeros (no bufferView) made by sparse alone."""
    g = Gltf()
    pos = g.accessor(QUAD, "VEC3", target=34962)
    idx_view = g.view(struct.pack("<2H", 1, 3))
    val_view = g.view(struct.pack("<6f", 1.5, 0.0, -1.5, -1.5, 0.5, 1.5))
    g.doc["accessors"][pos]["sparse"] = {"count": 2, "indices": {"bufferView": idx_view, "componentType": 5123},
                                         "values": {"bufferView": val_view}}
    g.doc["accessors"][pos].pop("min")
    g.doc["accessors"][pos].pop("max")
    norm_idx = g.view(struct.pack("<B", 2))
    norm_val = g.view(struct.pack("<3f", 0.0, 1.0, 0.0))
    g.doc["accessors"].append({"componentType": 5126, "count": 4, "type": "VEC3", "sparse": {
        "count": 1, "indices": {"bufferView": norm_idx, "componentType": 5121}, "values": {"bufferView": norm_val}}})
    normals = len(g.doc["accessors"]) - 1
    idx = g.accessor(QUAD_IDX, "SCALAR", 5121, target=34963)
    g.node(mesh=g.mesh([{"attributes": {"POSITION": pos, "NORMAL": normals}, "indices": idx}]))
    return g


def interleaved_modes():
    """An interleaved position + texcoord view (byteStride), normalised unsigned-byte texcoords,
    strip and fan primitives, a LINES primitive (skipped with a warning), no scene (root nodes)."""
    g = Gltf()
    data = b"".join(struct.pack("<3f2f", *p, *uv) for p, uv in zip(QUAD, QUAD_UV))
    view = g.view(data, 34962, stride=20)
    g.doc["accessors"].append({"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC3",
                               "min": [-1.0, 0.0, -1.0], "max": [1.0, 0.0, 1.0]})
    pos = len(g.doc["accessors"]) - 1
    uv8 = g.accessor([(0, 0), (255, 0), (255, 255), (0, 255)], "VEC2", 5121, normalized=True)
    strip = g.accessor([0, 1, 3, 2], "SCALAR", 5125, target=34963)
    g.mesh([{"attributes": {"POSITION": pos, "TEXCOORD_0": uv8}, "indices": strip, "mode": 5},
            {"attributes": {"POSITION": pos}, "mode": 6},
            {"attributes": {"POSITION": pos}, "mode": 1}])
    g.node(mesh=0, translation=[0.0, -1.0, 0.0])
    return g


def write(name, data):
    (CORPUS / "gltf_scene" / name).write_bytes(data)


def gltf_seeds():
    write("triangle_embedded.gltf", triangle().finish_embedded())
    write("triangle.glb", triangle().finish_glb())
    write("hierarchy_external.gltf", hierarchy().finish_external("hierarchy.bin"))
    write("hierarchy.glb", hierarchy().finish_glb())
    write("textured_data_uri.gltf", textured(transform=True).finish_embedded())
    write("textured_external_image.gltf",
          textured(embed=False).finish_external("scene.bin") + b"\n==> sand.png <==\n" + png(4, 4))
    write("normal_map.glb", textured(normal_map=True).finish_glb())
    write("sparse.gltf", sparse().finish_embedded())
    write("sparse.glb", sparse().finish_glb())
    write("interleaved_modes.gltf", interleaved_modes().finish_embedded())
    # Near-valid: what the loader must refuse with a located error.
    g = triangle()
    g.doc["accessors"][0]["count"] = 1000
    write("near_count_past_view.gltf", g.finish_embedded())
    g = triangle()
    g.doc["buffers"] = [{"byteLength": 36, "uri": "missing.bin"}]
    write("near_missing_buffer.gltf", json.dumps(g.doc).encode())
    write("near_truncated.glb", triangle().finish_glb()[:-7])
    write("near_deep.gltf", b'{"asset":{"version":"2.0"},"extras":' + b"[" * 300 + b"]" * 300 + b"}")


def pose_seeds():
    d = CORPUS / "pose_csv"
    header = "frame,time_s,x,y,z,qw,qx,qy,qz\n"
    example = (ROOT / "examples/default/poses.csv").read_text().splitlines()
    (d / "example_head.csv").write_text("\n".join(example[:6]) + "\n")
    (d / "unnormalised.csv").write_text(header + "0,0,1,2,3,2,0,0,0\n1,0.5,1e3,-2.5e-3,0,1,1,1,1\n")
    (d / "reordered_extra.csv").write_text("qz,qy,qx,qw,z,y,x,time_s,frame,note\n0,0,0,1,0,0,0,0,7,start\n0,0,0.1,1,1,2,3,1,9,\"a, b\"\n")
    (d / "quoted_crlf_bom.csv").write_bytes(b"\xef\xbb\xbf" + header.replace("\n", "\r\n").encode() +
                                            b'"0", 0.0 ,"1.5",2,3,1,0,0,0\r\n1,1,2,3,4,1,0,0,0\r\n\r\n')
    (d / "near_word.csv").write_text(header + "0,0,0,0,0,1,0,0,0\n1,0,0,0,0,1,abc,0,0\n")
    (d / "near_decreasing.csv").write_text(header + "5,0,0,0,0,1,0,0,0\n4,0,0,0,0,1,0,0,0\n")
    (d / "near_far.csv").write_text(header + "0,0,1e9,0,0,1,0,0,0\n")
    (d / "near_bad_quote.csv").write_text(header + '0,0,"1,0,0,1,0,0,0\n')


def sonar_seeds():
    d = CORPUS / "sonar_description"
    for preset in sorted((ROOT / "renderer/presets").glob("*.json")):
        text = preset.read_text()
        (d / preset.name).write_text(text)
        j = json.loads(text)
        # The same sonar small enough for the fuzzer's memory budget, so that
        # its frame is rendered too.
        j["rays_per_beam"] = min(j.get("rays_per_beam", 700), 16)
        j["range_bins"] = min(j.get("range_bins", 512), 128)
        j.pop("description", None)
        j.pop("source", None)
        (d / ("small_" + preset.name)).write_text(json.dumps(j, separators=(",", ":")))
    small = {"beams": 16, "rays_per_beam": 16, "range_bins": 64, "range_max_m": 8.0}
    variants = {
        "stratified_multiply.json": {"elevation_scheme": "stratified",
                                     "noise": {"model": "paper", "combine": "multiply", "rayleigh_mode": 90}},
        "bearings_sinc.json": {"beams": 4, "beam_bearings_deg": [-10, -3, 2.5, 14], "beam_pattern": "sinc",
                               "elevation_beam_width_deg": 8, "azimuth_samples": 3},
        "speckle_point.json": {"texture_filter": "point", "intensity": {"mode": "normalized", "gain": 20, "gamma": 0.5},
                               "noise": {"model": "speckle", "receiver_noise": 0.5, "range_resolution_m": 0.02}},
        "azimuth_sinc2_bearings.json": {"beams": 4, "beam_bearings_deg": [-10, -3, 2.5, 14], "azimuth_pattern": "sinc2",
                                        "azimuth_beam_width_deg": 6, "azimuth_sidelobe_floor_db": 50,
                                        "noise": {"model": "paper", "frame_correlation": 0.5}},
        "speckle_hann.json": {"azimuth_pattern": "hann", "intensity": {"mode": "normalized", "gain": 20, "gamma": 0.5},
                              "noise": {"model": "speckle", "receiver_noise": 0.5, "frame_correlation": 0.3}},
        "defaults.json": {},
        "near_unknown_field.json": {"beamz": 3},
        "near_zero_beams.json": {"beams": 0},
        "near_tiny_max.json": {"intensity": {"max": 1e-40}},
        "near_huge_seed.json": {"seed": 18446744073709551616},
    }
    for name, fields in variants.items():
        j = dict(small) if name != "defaults.json" else {}
        j.update(fields)
        (d / name).write_text(json.dumps(j))
    (d / "near_duplicate_field.json").write_text('{"beams": 8, "beams": 9}')
    (d / "near_syntax.json").write_text('{"beams": 8,, }')


# What the readers must say of the near-valid seeds.
EXPECTED = {
    "gltf_scene": {"near_count_past_view.gltf": "accessors[0]: 1000 elements of 12 bytes",
                   "near_deep.gltf": "JSON nested deeper than 256 levels",
                   "near_missing_buffer.gltf": "buffers[0] (missing.bin): cannot open the buffer file",
                   "near_truncated.glb": "GLB header: header says 428 bytes but the file has 421"},
    "pose_csv": {"near_bad_quote.csv": "line 2: a quoted field that starts on this line is never closed",
                 "near_decreasing.csv": "line 3, column frame: frame 4 does not follow frame 5",
                 "near_far.csv": "line 2: position (1e+09, 0, 0)",
                 "near_word.csv": "line 3, column qx: 'abc' is not a number"},
    "sonar_description": {"near_duplicate_field.json": "field beams: appears twice",
                          "near_huge_seed.json": "field seed: must be an unsigned 64-bit integer",
                          "near_syntax.json": "line 1, column 13: invalid JSON",
                          "near_tiny_max.json": "field intensity.max: must be at least 7.5e-37",
                          "near_unknown_field.json": "field beamz: unknown field",
                          "near_zero_beams.json": "field beams: must be between 1 and 65536, got 0"},
}


def main():
    for sub in ("gltf_scene", "pose_csv", "sonar_description"):
        (CORPUS / sub).mkdir(parents=True, exist_ok=True)
    gltf_seeds()
    pose_seeds()
    sonar_seeds()
    for sub, expected in EXPECTED.items():
        for name, text in expected.items():
            (CORPUS / sub / (name + ".expect")).write_text(text + "\n")


if __name__ == "__main__":
    main()
