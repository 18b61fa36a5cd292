"""Builds the installable add-on zip (Blender: Edit > Preferences > Add-ons > Install).

    /usr/bin/python3 blender_addon/build_zip.py [--out dist/sonar_sim.zip]

The zip holds the package as sonar_sim/, with copies of what it reads from
the rest of the repository: the sonarsim package (python/sonarsim, as
sonar_sim/sonarsim: the pose CSV and sonar description readers and writers),
the sonar presets (renderer/presets/*.json), the class catalogue
(renderer/classes/sonar_classes.json, as sonar_sim/classes.json: the object
library's and the Sonar class menu's names) and the seabed texture package
with its photographs (textures/). With
--renderer PATH (an installed sonar-render, as `cmake --install` places it),
the zip records that path in sonar_sim/installed.json, and the add-on runs
that renderer without being configured.
"""
import argparse
import json
import os
import pathlib
import sys
import tempfile
import zipfile

ADDON_DIR = pathlib.Path(__file__).resolve().parent
REPO = ADDON_DIR.parent
PACKAGE = "sonar_sim"


def _files(root):
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
            yield path


def contents():
    """(path inside the zip, file on disk) pairs."""
    for path in _files(ADDON_DIR):
        if path.name != "build_zip.py":
            yield f"{PACKAGE}/{path.relative_to(ADDON_DIR).as_posix()}", path
    for path in _files(REPO / "python" / "sonarsim"):
        yield f"{PACKAGE}/sonarsim/{path.relative_to(REPO / 'python' / 'sonarsim').as_posix()}", path
    for path in sorted((REPO / "renderer" / "presets").glob("*.json")):
        yield f"{PACKAGE}/presets/{path.name}", path
    yield f"{PACKAGE}/classes.json", REPO / "renderer" / "classes" / "sonar_classes.json"
    for path in _files(REPO / "textures"):
        yield f"{PACKAGE}/textures/{path.relative_to(REPO / 'textures').as_posix()}", path


def build(out, renderer=None):
    out = pathlib.Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
    os.fchmod(fd, 0o644)  # mkstemp makes it 0600; the zip is read by others (an installed package)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            def add(name, data):
                # A fixed timestamp: the same sources give the same zip.
                info = zipfile.ZipInfo(name, date_time=(2024, 1, 1, 0, 0, 0))
                info.external_attr = 0o644 << 16
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, data)
            for name, path in contents():
                add(name, path.read_bytes())
            if renderer:
                add(f"{PACKAGE}/installed.json", json.dumps({"sonar_render": renderer}) + "\n")
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(REPO / "dist" / f"{PACKAGE}.zip"))
    parser.add_argument("--renderer", help="the installed sonar-render, recorded for the add-on to find")
    args = parser.parse_args(argv)
    print(build(args.out, args.renderer))
    return 0


if __name__ == "__main__":
    sys.exit(main())
