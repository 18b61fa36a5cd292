"""The six seabeds of the paper (Fig. 6) seen by the sonar at one pose: a picture and their statistics.

    /usr/bin/python3 pipelines/seabed_gallery.py                 # -> docs/seabeds/seabeds.png, docs/seabeds/README.md
    /usr/bin/python3 pipelines/seabed_gallery.py --trajectory rotation --limit 5 --docs out/gallery

For each of the six seabeds, make_dataset.py renders the first --limit frames (default 1) of one trajectory
(default xy, whose first pose sees only the seabed) with the EXR layers, into --work/<seabed>. Then one
PNG puts the six fan images of the first frame side by side, labelled, and a Markdown page gives each
seabed's statistics on its band (seabed_stats.py) and the pairwise fractions of identical pixels of the
six polar images (the whole image, and the seabed band the six share).
"""
import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys

import numpy as np

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO, seabed_stats
from pipelines.paper_datasets import SEABED_LABELS, SEABED_TEXTURES, TRAJECTORIES
import sonarsim
from blender_addon.core import SonarError, textures_choice

HERE = REPO / "pipelines"

FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"  # Debian: fonts-dejavu-core
GAP, LABEL_HEIGHT = 8, 40


def render(texture, args, out):
    command = [sys.executable, str(HERE / "make_dataset.py"), "--texture", texture, "--trajectory", args.trajectory,
               "--limit", str(args.limit), "--exr", "--fan", "--out", str(out), "--overwrite"]
    for flag, value in (("--renderer", args.renderer), ("--threads", args.threads), ("--blender", args.blender),
                        ("--noise-seed", args.noise_seed)):
        if value is not None:
            command += [flag, str(value)]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SonarError(f"{texture}: make_dataset.py failed: {(done.stderr or done.stdout).strip()[-2000:]}")


def texture_scale(dataset):
    """(texture scale at the first pose, noise seed) of a rendered dataset, from what it exported."""
    sonar = sonarsim.read_sonar_json(dataset / "images" / "sonar.json")
    first = sonarsim.read_pose_csv(dataset / "export" / "poses.csv")[0]
    boresight = tuple(first.rotation()[:, 0])  # body x in the world
    scale = textures_choice.SeabedScale.at_pose(sonar, first.position, boresight)
    return scale, sonar["seed"]


def identical_fractions(images, rows):
    """{(i, j): (fraction of equal pixels over the whole image, over rows A:B)} for i < j."""
    a, b = rows
    out = {}
    for i in range(len(images)):
        for j in range(i + 1, len(images)):
            same = images[i] == images[j]
            out[(i, j)] = (float(same.mean()), float(same[a:b].mean()))
    return out


def identical_unclamped(images, clamp=255):
    """The largest fraction, over the pairs, of pixels equal in both images and not clamped at `clamp` in both."""
    return max(float(np.mean((a == b) & (a < clamp))) for k, a in enumerate(images) for b in images[k + 1:])


def font(size):
    from PIL import ImageFont
    try:
        return ImageFont.truetype(FONT, size)
    except OSError:
        return ImageFont.load_default()


def picture(fans, labels, path):
    """The fan images side by side on black, each under its label; written as an 8-bit grey PNG."""
    from PIL import Image, ImageDraw
    width = sum(f.width for f in fans) + GAP * (len(fans) + 1)
    height = max(f.height for f in fans) + LABEL_HEIGHT + GAP
    canvas = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(canvas)
    x = GAP
    for fan, label in zip(fans, labels):
        canvas.paste(fan, (x, LABEL_HEIGHT))
        for line, text in enumerate(label.split("\n")):
            box = draw.textbbox((0, 0), text, font=font(14))
            draw.text((x + (fan.width - (box[2] - box[0])) // 2, 4 + 17 * line), text, fill=255, font=font(14))
        x += fan.width + GAP
    path.parent.mkdir(parents=True, exist_ok=True)
    canvas.save(path, optimize=True)


def machine():
    model = platform.processor() or platform.machine()
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def markdown(args, rows, stats, scales, seeds, fractions, unclamped, manifest, picture_name):
    names = [SEABED_LABELS[t] for t in SEABED_TEXTURES]
    lines = [
        "# The six seabeds, seen by the sonar",
        "",
        f"Written by `pipelines/seabed_gallery.py --trajectory {args.trajectory} --limit {args.limit}`: "
        f"the {'first frame' if args.limit == 1 else f'first {args.limit} frames'} of trajectory "
        f"`{args.trajectory}` of the Fig. 5 scene (`make_dataset.py`), one dataset per seabed, "
        f"{manifest['program']} {manifest['version']} ({manifest['sonar']['name']}), on {machine()}. "
        "Fan images of the first frame (sonar at the bottom, far at the top, port on the left):",
        "",
        f"![the six seabeds]({picture_name})",
        "",
        "Statistics on each image's seabed band (`pipelines/seabed_stats.py`: the rows every beam's seabed "
        "hits span, from the EXR layers, less 4 rows at each end): mean pixel value; std about each row's mean "
        "(the fall of brightness with range taken out); lag-1 autocorrelation of the row-centred values along "
        "range (rows) and across beams (columns); the fraction of band pixels clamped at 255. Texel: metres "
        "per texel of the texture (per pixel for a photograph) and, for Perlin noise, the correlation length, "
        "from the sonar's resolution cell at the range where its boresight meets the seabed "
        "(`textures/README.md`).",
        "",
        "| seabed | texel | noise seed | band rows | mean | std | ρ range | ρ beam | at 255 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for t, name in zip(SEABED_TEXTURES, names):
        s, scale = stats[t], scales[t]
        texel = f"{scale.metres_per_texel(t) * 1000:.2f} mm"
        if t.startswith("perlin"):
            texel += f", corr. {scale.spec(t).correlation_length_m * 100:.1f} cm"
        lines.append(f"| {name} | {texel} | {seeds[t]} | {s['rows'][0]}–{s['rows'][1] - 1} | {s['mean']:.1f} | "
                     f"{s['std']:.1f} | {s['rho_range']:.3f} | {s['rho_beam']:.3f} | {100 * s['saturated']:.1f} % |")
    lines += ["", f"Pairwise fraction of identical pixels: whole polar image (512 x 96) / the seabed band all six "
                  f"share (rows {rows[0]}–{rows[1] - 1}).", "",
              "| | " + " | ".join(names[1:]) + " |", "|---|" + "---|" * (len(names) - 1)]
    for i, name in enumerate(names[:-1]):
        cells = ["" if j <= i else f"{fractions[(i, j)][0]:.3f} / {fractions[(i, j)][1]:.3f}"
                 for j in range(1, len(names))]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if len(set(seeds.values())) == len(seeds):
        why = ("about what independent noise gives by chance (two draws of the water column's N(35, 8) agree on "
               "1/(2√π·8) ≈ 3.5 % of pixels)")
    else:
        why = "most of them in the water column, where datasets of one noise seed share their draws"
    lines += ["", "Pixels clamped at 255 in both images are equal whatever the seabeds; without them, at most "
                  f"{unclamped:.3f} of a pair's pixels are equal, {why}."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="seabed_gallery.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trajectory", choices=TRAJECTORIES, default="xy")
    p.add_argument("--limit", type=int, default=1, help="frames rendered and measured per seabed (default 1)")
    p.add_argument("--work", default=str(REPO / "out" / "seabed_gallery"), help="where the six datasets go")
    p.add_argument("--docs", default=str(REPO / "docs" / "seabeds"), help="where the picture and the page go")
    p.add_argument("--reuse", action="store_true", help="measure the datasets already in --work, render nothing")
    p.add_argument("--renderer", help="path of sonar-render")
    p.add_argument("--blender")
    p.add_argument("--threads", type=int)
    p.add_argument("--noise-seed", type=int,
                   help="one noise seed for the six (default: each dataset its own, as make_dataset.py gives)")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    if args.limit < 1:
        p.error("--limit must be at least 1")
    from PIL import Image
    work, docs = pathlib.Path(args.work).resolve(), pathlib.Path(args.docs).resolve()
    try:
        stats, scales, seeds, polar, fans = {}, {}, {}, [], []
        for texture in SEABED_TEXTURES:
            dataset = work / texture
            if not args.reuse:
                print(f"rendering {texture}...")
                render(texture, args, dataset)
            images = dataset / "images"
            stats[texture] = seabed_stats.dataset_statistics(images)
            scales[texture], seeds[texture] = texture_scale(dataset)
            first = min(seabed_stats.frame_files(images))
            polar.append(seabed_stats.read_png(images / f"frame_{first:06d}.png"))
            with Image.open(images / f"fan_{first:06d}.png") as fan:
                fans.append(fan.convert("L"))
        manifest = json.loads(next((work / SEABED_TEXTURES[0] / "images").glob("manifest*.json")).read_text())
        rows = (max(s["rows"][0] for s in stats.values()), min(s["rows"][1] for s in stats.values()))
        fractions = identical_fractions(polar, rows)
        picture_path = docs / "seabeds.png"
        picture(fans, [SEABED_LABELS[t].replace(" (", "\n(").replace(" low", "\nlow").replace(" high", "\nhigh")
                       for t in SEABED_TEXTURES], picture_path)
        page = markdown(args, rows, stats, scales, seeds, fractions, identical_unclamped(polar), manifest,
                        picture_path.name)
        (docs / "README.md").write_text(page)
    except (SonarError, ValueError, OSError) as error:
        print(f"seabed_gallery: {error}", file=sys.stderr)
        return 1
    print(page)
    print(f"seabed_gallery: {picture_path} ({picture_path.stat().st_size // 1024} KB), {docs / 'README.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
