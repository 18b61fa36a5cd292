"""The paper's section III in one command: its 18 datasets registered, Tables I-III beside the paper's.

    /usr/bin/python3 pipelines/reproduce_paper.py                 # -> out/paper/<seabed>_<trajectory>/, docs/paper/
    /usr/bin/python3 pipelines/reproduce_paper.py --overwrite     # again, e.g. after a change to the renderer
    /usr/bin/python3 pipelines/reproduce_paper.py --reuse --overwrite   # the pages again from what out/paper holds

Each dataset (six seabeds x trajectories 1-3, make_dataset.py: Blender exports the Fig. 5 scene, sonar-render
renders it) is registered with sonar-register. One Blender start per seabed exports its three trajectories;
two seabeds are worked on at a time (--jobs), each process on one thread. docs/paper/ gets README.md (the tables side by side with the paper's, the findings, the choices),
results.csv (every dataset's RMSE and mean error), the Fig. 7 and Fig. 9 equivalents, and timing.md (where
the run's time went: the only file that differs between two runs). Then the paper's Fig. 4 (fig4.py in
Blender: a cannon, a barrel and a boat seen from A, B and C) into docs/fig4/ (--fig4 DIR, --no-fig4).
"""
import argparse
import concurrent.futures
import csv
import math
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import threading
import time

if not __package__:  # run as a file, not with -m: the checkout's packages (pipelines/__init__.py)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from pipelines import REPO, fig4, fig5, make_dataset  # fig4, fig5: Blender-free at import (the scenes' constants)
from pipelines.paper_datasets import SEABED_LABELS, SEABED_TEXTURES, TRAJECTORIES
import sonarsim
from sonarsim.atomic import write_atomically
from blender_addon.core import SonarError
from blender_addon.core.sonar_description import load_preset

# The paper's Tables I-III: RMSE (x-trans mm, y-trans mm, z-rot deg) per seabed and trajectory (section III).
PAPER_RMSE = {
    "alternating": {"gaussian": (0.95, 4.40, 0.01), "perlin_high": (3.33, 11.86, 0.06),
                    "perlin_low": (2.45, 9.03, 0.04), "photo_mud": (3.93, 12.29, 0.05),
                    "photo_gravel": (4.83, 15.98, 0.05), "photo_rock": (3.95, 13.78, 0.05)},
    "xy": {"gaussian": (0.86, 2.27, 0.03), "perlin_high": (1.70, 6.19, 0.08), "perlin_low": (1.28, 4.29, 0.06),
           "photo_mud": (2.49, 5.93, 0.07), "photo_gravel": (4.69, 12.59, 0.10), "photo_rock": (4.24, 11.56, 0.09)},
    "rotation": {"gaussian": (2.88, 10.63, 0.31), "perlin_high": (1.13, 13.06, 0.41),
                 "perlin_low": (1.17, 13.39, 0.38), "photo_mud": (0.55, 11.00, 0.39),
                 "photo_gravel": (0.71, 7.55, 0.41), "photo_rock": (0.78, 7.44, 0.41)},
}
TABLES = {"alternating": ("I", "alternation between x translation and y translation (trajectory 1)"),
          "xy": ("II", "xy translation (trajectory 2)"),
          "rotation": ("III", "rotation around the z axis (trajectory 3)")}
# The paper's row order (Perlin high before low).
TABLE_ORDER = ("gaussian", "perlin_high", "perlin_low", "photo_mud", "photo_gravel", "photo_rock")
AXES = ("x", "y", "yaw")
PAIRS_COLUMNS = {"x": "x_err_mm", "y": "y_err_mm", "yaw": "yaw_err_deg"}
TRUTH_COLUMNS = {"x": "x_true_m", "y": "y_true_m", "yaw": "yaw_true_deg"}

# The range window: "truncated in the range to zoom into the objects ... the area in front of the sonar
# where the objects are" (paper III). The objects lie on the seabed, which the DIDSON 300 (14 deg of
# elevation, pitched 15 deg down at 1 m) first meets at 1 / sin(22 deg) = 2.67 m; the window starts a little
# short of it (the fan's inner edge is tapered by the registration) and ends at the preset's 5 m, beyond
# which the seabed's echoes fade (I ~ sin^3 of the depression).
RANGE_WINDOW_M = (2.5, 5.0)
# The figures copied to the pages: (name, dataset, sonar-register's file). The paper's Fig. 7 and 9 are of
# the Gaussian seabed and trajectory 2; trajectory 3's errors show its pattern.
FIGURES = (("fig7_errors", ("gaussian", "xy"), "errors.png"), ("fig9_mosaic", ("gaussian", "xy"), "mosaic.png"),
           ("fig7_errors", ("gaussian", "rotation"), "errors.png"))
FIGURE_DATASETS = {key for _name, key, _file in FIGURES}


class PipelineError(Exception):
    pass


def near_seabed_range(altitude_m, pitch_deg, elevation_aperture_deg):
    """Slant range (m) at which the fan's lower elevation edge meets a flat seabed."""
    return altitude_m / math.sin(math.radians(pitch_deg + elevation_aperture_deg / 2))


def body_yaw_deg(heading_deg, pitch_deg):
    """The turn about body z (frame j's boresight in frame i's x-y plane) of a sonar pitched down by
    pitch_deg that turns by heading_deg about the world vertical: world z in body axes is
    a = (sin p, 0, cos p), and body x turned about a by d is (cos d + (1 - cos d) sin^2 p, sin d cos p, ...)."""
    d, p = math.radians(heading_deg), math.radians(pitch_deg)
    return math.degrees(math.atan2(math.sin(d) * math.cos(p), math.cos(d) + (1 - math.cos(d)) * math.sin(p) ** 2))


def read_pairs(path):
    """sonar-register's pairs.csv -> {column: [float per pair]} for the error and truth columns."""
    wanted = list(PAIRS_COLUMNS.values()) + list(TRUTH_COLUMNS.values())
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            missing = [c for c in wanted if c not in (reader.fieldnames or [])]
            if missing:
                raise PipelineError(f"{path}: no column {missing[0]}")
            columns = {c: [] for c in wanted}
            for row in reader:
                for c in wanted:
                    try:
                        value = float(row[c])
                    except (TypeError, ValueError):
                        raise PipelineError(f"{path}: line {reader.line_num}, column {c}: "
                                            f"{row[c]!r} is not a number") from None
                    if not math.isfinite(value):
                        raise PipelineError(f"{path}: line {reader.line_num}, column {c}: {row[c]!r} is not finite")
                    columns[c].append(value)
    except OSError as error:
        raise PipelineError(f"{path}: {error.strerror}") from None
    if not columns[wanted[0]]:
        raise PipelineError(f"{path}: no pairs")
    return columns


def rmse(values):
    return math.sqrt(sum(v * v for v in values) / len(values))


def mean(values):
    return sum(values) / len(values)


def summarise(columns):
    """{"pairs": n, "rmse": {axis}, "bias": {axis}, "step": {axis}}: RMSE and mean of the errors (mm, mm, deg),
    and the mean absolute true motion per pair (mm, mm, deg)."""
    scale = {"x": 1000.0, "y": 1000.0, "yaw": 1.0}
    return {"pairs": len(columns[PAIRS_COLUMNS["x"]]),
            "rmse": {a: rmse(columns[PAIRS_COLUMNS[a]]) for a in AXES},
            "bias": {a: mean(columns[PAIRS_COLUMNS[a]]) for a in AXES},
            "step": {a: scale[a] * mean([abs(v) for v in columns[TRUTH_COLUMNS[a]]]) for a in AXES}}


def check_against_tool(summary, rmse_csv):
    """The RMSE from pairs.csv must be sonar-register's own (rmse.csv), to its 9 significant digits."""
    try:
        with open(rmse_csv, newline="", encoding="utf-8") as f:
            row = next(csv.DictReader(f))
        tool = {"x": float(row["x_trans_mm"]), "y": float(row["y_trans_mm"]), "yaw": float(row["z_rot_deg"])}
    except (OSError, StopIteration, KeyError, TypeError, ValueError) as error:
        raise PipelineError(f"{rmse_csv}: not a readable rmse.csv ({error})") from None
    for a, column in zip(AXES, ("x_trans_mm", "y_trans_mm", "z_rot_deg")):
        if not math.isclose(summary["rmse"][a], tool[a], rel_tol=1e-6, abs_tol=1e-9):
            raise PipelineError(f"{rmse_csv}: field {column}: {tool[a]:.9g} but pairs.csv gives "
                                f"{summary['rmse'][a]:.9g}")


def dataset_name(texture, trajectory):
    return f"{texture}_{trajectory}"


def table_markdown(trajectory, summaries):
    """One of Tables I-III: per seabed our RMSE beside the paper's ("—" where a dataset was not run)."""
    number, title = TABLES[trajectory]
    lines = [f"### Table {number}: {title}", "",
             "| Seabed texture | x-trans (mm), ours | paper | y-trans (mm), ours | paper | z-rot (deg), ours | paper |",
             "|---|---|---|---|---|---|---|"]
    for texture in TABLE_ORDER:
        paper = PAPER_RMSE[trajectory][texture]
        ours = summaries.get((texture, trajectory))
        cells = []
        for k, (axis, digits) in enumerate(zip(AXES, (2, 2, 3))):
            cells.append("—" if ours is None else f"{ours['rmse'][axis]:.{digits}f}")
            cells.append(f"{paper[k]:.2f}")
        lines.append(f"| {SEABED_LABELS[texture]} | " + " | ".join(cells) + " |")
    steps = [s["step"] for (t, j), s in sorted(summaries.items()) if j == trajectory]
    if steps:
        s = steps[0]
        lines += ["", f"True motion per pair, mean of its absolute value: x {s['x']:.2f} mm, y {s['y']:.2f} mm, "
                      f"z-rot {s['yaw']:.4f} deg."]
    return "\n".join(lines)


def ranking(values):
    """Seabeds from the smallest value to the largest."""
    return sorted(values, key=lambda t: (values[t], t))


def concordant(a, b):
    """How many of the pairs of items two rankings (lists of the same items) put in the same order, of how many."""
    where = {t: k for k, t in enumerate(b)}
    pairs = [(s, t) for k, s in enumerate(a) for t in a[k + 1:]]
    return sum(where[s] < where[t] for s, t in pairs), len(pairs)


def findings(summaries):
    """The paper's findings against ours, as rows (finding, paper, ours, reproduced: True/False/None)."""
    rows = []
    paper = {(t, j): dict(zip(AXES, PAPER_RMSE[j][t])) for j in TRAJECTORIES for t in SEABED_TEXTURES}
    ours = {k: s["rmse"] for k, s in summaries.items()}

    def label(ts):
        return ", ".join(SEABED_LABELS[t].split(" (")[0] for t in ts)

    for trajectory in ("alternating", "xy"):
        have = [t for t in SEABED_TEXTURES if (t, trajectory) in ours]
        if len(have) < 2:
            continue
        number = TABLES[trajectory][0]
        for axis, name in (("x", "x-trans"), ("y", "y-trans")):
            p = ranking({t: paper[(t, trajectory)][axis] for t in have})
            o = ranking({t: ours[(t, trajectory)][axis] for t in have})
            same, of = concordant(p, o)
            rows.append((f"Table {number}, {name}: seabeds from best to worst", label(p),
                         f"{label(o)} ({same} of {of} pairs of seabeds in the paper's order)", p == o))
        best = {t: ours[(t, trajectory)]["y"] for t in have}
        rows.append((f"Table {number}: the Gaussian seabed (independent pixels) registers best (y-trans)",
                     "yes", "yes" if ranking(best)[0] == "gaussian" else f"no: {label(ranking(best)[:1])}",
                     ranking(best)[0] == "gaussian" if "gaussian" in have else None))
    both = sorted(k for k in ours)
    if both:
        y_above = [k for k in both if ours[k]["y"] > ours[k]["x"]]
        paper_above = [k for k in both if paper[k]["y"] > paper[k]["x"]]
        rows.append(("y-trans error above x-trans error (datasets)", f"{len(paper_above)} of {len(both)}",
                     f"{len(y_above)} of {len(both)}", len(y_above) == len(paper_above)))
    rot = [t for t in SEABED_TEXTURES if (t, "rotation") in ours]
    if rot:
        rows.append(("Table III (turning in place): y-trans error above x-trans error (seabeds)",
                     f"{sum(paper[(t, 'rotation')]['y'] > paper[(t, 'rotation')]['x'] for t in rot)} of {len(rot)}",
                     f"{sum(ours[(t, 'rotation')]['y'] > ours[(t, 'rotation')]['x'] for t in rot)} of {len(rot)}",
                     all(ours[(t, 'rotation')]['y'] > ours[(t, 'rotation')]['x'] for t in rot)))
        others = [t for t in rot if all((t, j) in ours for j in ("alternating", "xy"))]
        if others:
            def worst(table, t):
                return table[(t, "rotation")]["yaw"] > max(table[(t, j)]["yaw"] for j in ("alternating", "xy"))
            rows.append(("Table III: z-rot error above that of Tables I and II (seabeds)",
                         f"{sum(worst(paper, t) for t in others)} of {len(others)}",
                         f"{sum(worst(ours, t) for t in others)} of {len(others)}",
                         all(worst(ours, t) for t in others)))
        p = ranking({t: paper[(t, "rotation")]["x"] for t in rot})
        o = ranking({t: ours[(t, "rotation")]["x"] for t in rot})
        rows.append(("Table III, x-trans: the Gaussian seabed is the worst", "yes",
                     "yes" if o[-1] == "gaussian" else f"no: {label(o[-1:])}",
                     o[-1] == "gaussian" if "gaussian" in rot and p[-1] == "gaussian" else None))
    return rows


def findings_markdown(rows):
    lines = ["| finding of the paper | paper | ours | reproduced |", "|---|---|---|---|"]
    for finding, paper, ours, same in rows:
        lines.append(f"| {finding} | {paper} | {ours} | {'—' if same is None else ('yes' if same else 'no')} |")
    return "\n".join(lines)


def results_csv(summaries):
    lines = ["seabed,trajectory,pairs,x_rmse_mm,y_rmse_mm,yaw_rmse_deg,x_mean_err_mm,y_mean_err_mm,yaw_mean_err_deg,"
             "paper_x_rmse_mm,paper_y_rmse_mm,paper_yaw_rmse_deg"]
    for trajectory in TRAJECTORIES:
        for texture in TABLE_ORDER:
            s = summaries.get((texture, trajectory))
            if s is None:
                continue
            values = [s["rmse"][a] for a in AXES] + [s["bias"][a] for a in AXES]
            lines.append(",".join([texture, trajectory, str(s["pairs"])] + [f"{v:.6g}" for v in values]
                                  + [f"{v:g}" for v in PAPER_RMSE[trajectory][texture]]))
    return "\n".join(lines) + "\n"


def find_register(explicit):
    """--register, $SONAR_REGISTER, PATH, then the newest of the project's build*/registration/sonar-register."""
    try:
        return sonarsim.programs.require("sonar-register", explicit or "")
    except sonarsim.programs.ProgramError as error:
        raise PipelineError(str(error)) from None


def register(executable, images, out, height, threads, figures):
    """sonar-register on one dataset; returns its wall-clock seconds."""
    command = [executable, "--input", str(images), "--out", str(out), "--threads", str(threads), "--overwrite", "-q"]
    if height:
        command += ["--fan-height", str(height)]
    if not figures:
        command.append("--no-figures")
    started = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise PipelineError(f"cannot run {executable}: {error.strerror or error}") from None
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        raise PipelineError(lines[-1] if lines else f"sonar-register failed (exit {done.returncode})")
    return time.monotonic() - started


class Run:
    """The datasets of one reproduction: per seabed, one Blender start exports its trajectories, which are then
    rendered and registered one after the other; `jobs` seabeds at a time."""

    def __init__(self, args):
        self.args = args
        self.work = pathlib.Path(args.work).resolve()
        self.lock = threading.Lock()
        self.export_times = {}  # texture -> wall seconds of its Blender export (all its trajectories)
        self.times = {}  # (texture, trajectory) -> {"render", "register"} wall seconds
        self.frames = {}
        self.fig4_seconds = None  # wall seconds of the Fig. 4 step, when it ran

    def log(self, text):
        with self.lock:
            print(text, flush=True)

    def folder(self, key):
        return self.work / dataset_name(*key)

    def dataset_args(self, key):
        texture, trajectory = key
        argv = ["--texture", texture, "--trajectory", trajectory, "--out", str(self.folder(key)),
                "--range", f"{RANGE_WINDOW_M[0]!r}:{RANGE_WINDOW_M[1]!r}", "--threads", str(self.args.threads)]
        for flag, value in (("--renderer", self.args.renderer), ("--blender", self.args.blender),
                            ("--limit", self.args.limit)):
            if value is not None:
                argv += [flag, str(value)]
        if self.args.overwrite:
            argv.append("--overwrite")
        return make_dataset.parse_args(argv)

    def build_seabed(self, texture, trajectories, register_exe):
        keys = [(texture, j) for j in trajectories]
        datasets = [self.dataset_args(key) for key in keys]
        if self.args.overwrite:
            for key in keys:  # a shorter run must not leave a longer one's frames behind
                for stale in ("images", "registration"):
                    shutil.rmtree(self.folder(key) / stale, ignore_errors=True)
        started = time.monotonic()
        try:
            make_dataset.export_with_blender(datasets[0], datasets[0].out / "export",
                                             also=[(d.trajectory, d.out / "export") for d in datasets[1:]])
        except SonarError as error:
            raise PipelineError(f"{texture}: {error}") from None
        self.export_times[texture] = time.monotonic() - started
        self.log(f"{texture}: {len(keys)} scenes exported in {self.export_times[texture]:.1f} s")
        for key, dataset in zip(keys, datasets):
            try:
                frames, seconds = make_dataset.build_dataset(dataset, log=lambda _text: None, exported=True)
            except SonarError as error:
                raise PipelineError(f"{dataset_name(*key)}: {error}") from None
            seconds["register"] = register(register_exe, dataset.out / "images", dataset.out / "registration",
                                           self.args.fan_height, self.args.threads, key in FIGURE_DATASETS)
            self.log(f"{dataset_name(*key)}: {frames} frames rendered in {seconds['render']:.1f} s, "
                     f"{frames - 1} pairs registered in {seconds['register']:.1f} s")
            with self.lock:
                self.times[key], self.frames[key] = seconds, frames

    def build_all(self, keys):
        register_exe = find_register(self.args.register)
        textures = [t for t in TABLE_ORDER if any(k[0] == t for k in keys)]
        with concurrent.futures.ThreadPoolExecutor(max_workers=self.args.jobs) as pool:
            futures = [pool.submit(self.build_seabed, t, [j for j in TRAJECTORIES if (t, j) in keys], register_exe)
                       for t in textures]
            for future in concurrent.futures.as_completed(futures):
                error = future.exception()
                if error is not None:
                    for f in futures:
                        f.cancel()
                    raise error

    def summaries(self, keys):
        out = {}
        for key in keys:
            reg = self.folder(key) / "registration"
            summary = summarise(read_pairs(reg / "pairs.csv"))
            check_against_tool(summary, reg / "rmse.csv")
            out[key] = summary
        return out


def paper_markdown(summaries, figures, settings):
    """docs/paper/README.md: the same bytes for the same datasets and registrations."""
    rot = summaries.get(("gaussian", "rotation")) or next((s for (t, j), s in summaries.items() if j == "rotation"),
                                                          None)
    heading = 120.0 / 299
    body = body_yaw_deg(heading, fig5.SONAR_PITCH_DEG)
    lines = [
        "# The paper's section III, reproduced",
        "",
        "Written by `pipelines/reproduce_paper.py` (one command: `/usr/bin/python3 pipelines/reproduce_paper.py "
        "--overwrite`): the 18 datasets of section III — the six seabeds of Fig. 6 × trajectories 1–3 — built "
        "with `pipelines/make_dataset.py` (the Fig. 5 scene in Blender, rendered by `sonar-render`), each "
        "registered with `sonar-register` (Fourier-based registration of consecutive frames, the method of the "
        "paper's reference [26]), and the RMSE of the estimates against the ground truth tabulated beside the "
        "paper's Tables I–III. `results.csv` holds every number of the tables, with the mean errors; "
        "`timing.md` where the run's time went.",
        "",
        "## Settings",
        "",
        f"- Sonar: {settings['sonar']} (`didson300` preset: 96 beams, 512 range bins, 29° × 14°, the paper's noise), "
        f"{fig5.SONAR_ALTITUDE:g} m above the seabed, pitched {fig5.SONAR_PITCH_DEG:g}° down "
        "(`pipelines/fig5.py`; the paper gives neither).",
        f"- Range window {RANGE_WINDOW_M[0]:g}–{RANGE_WINDOW_M[1]:g} m. The paper truncates the range \"to zoom "
        "into the objects\", to \"the area in front of the sonar where the objects are\", without giving its "
        "bounds. The objects lie on the seabed, which the fan's lower edge meets at "
        f"{settings['near_m']:.2f} m (altitude / sin(pitch + 7°)); the window starts a little short of it (the "
        "registration tapers the fan's inner edge) and ends at the preset's 5 m: beyond, the seabed's echoes "
        "fade (a flat seabed's bin brightness goes as sin³ of the depression, about 3 times dimmer at 7 m). "
        f"Range bins are then {settings['bin_mm']:.2f} mm. The seabed's textures are those of `docs/seabeds/` "
        "(scaled to the preset's 0–5 m resolution cell): the window zooms the image, not the seabed.",
        f"- Registration: `sonar-register` with Cartesian fans {settings['fan_height']} pixels high, "
        f"{settings['fan_mm']:.2f} mm per pixel (range_max / height: the pixel of the 0–5 m image and of the "
        f"Gaussian seabed's texel; the range bins, {settings['bin_mm']:.2f} mm, are finer, the beams coarser: "
        "14–26 mm across at 2.7–5 m). `--fan-height 1024` registers at the range bin, at three times the cost.",
        "- Trajectories as section III gives them (`blender_addon/core/trajectory.py`); trajectories 1 and 2 "
        "start at (−4, −2.5, 1), trajectory 3 turns from −60° to +60° at (−3, 0, 1) (ours). Each dataset has its "
        "own noise seed (`pipelines/README.md`).",
        "- Estimates and truth are frame j's pose in frame i's body axes, in the sonar's x–y plane (README, "
        "*Registration*): x forward, y to port, z-rot the turn about body z.",
        "",
        "**Trajectory 3 turns about the world vertical while the sonar is pitched down**, so its turn per "
        "frame is not a turn about the sonar's own z axis. The heading changes by 120°/299 = "
        f"{heading:.4f}° a frame; the turn about body z (frame j's boresight in frame i's x–y plane) is "
        f"atan2(sin δ cos p, cos δ + (1 − cos δ) sin² p) = {body:.4f}° for δ = {heading:.4f}° and p = "
        f"{fig5.SONAR_PITCH_DEG:g}° (≈ δ cos p), and the rest of the turn is about body x (a roll of "
        f"δ sin p ≈ {heading * math.sin(math.radians(fig5.SONAR_PITCH_DEG)):.4f}° a frame), which the 2-D "
        "registration does not estimate. The ground truth and the tables use the body-frame turn"
        + (f" (mean over the pairs: {rot['step']['yaw']:.4f}°)." if rot else "."),
        "",
        "## Tables I–III: RMSE of the motion estimates, ours beside the paper's",
        "",
        "Consecutive frames (pairs i, i + 1); the paper's \"Photograph 1–3\" are our mud, gravel and rock "
        "(which is which is ours).",
        "",
    ]
    for trajectory in TRAJECTORIES:
        lines += [table_markdown(trajectory, summaries), ""]
    lines += ["## Figures", ""]
    captions = {
        "fig7_errors_gaussian_xy": "Absolute error of the motion estimates between consecutive frames (the "
                                   "paper's Fig. 7: Gaussian seabed, trajectory 2).",
        "fig9_mosaic_gaussian_xy": "Mosaic of the 300 frames at the estimated poses, estimated trajectory red, "
                                   "true green, attitude dark blue / cyan (the paper's Fig. 9: Gaussian seabed, "
                                   "trajectory 2).",
        "fig7_errors_gaussian_rotation": "Absolute errors of trajectory 3 (turning in place), Gaussian seabed.",
    }
    for _name, file in figures:
        caption = captions[file[:-len(".png")]]
        lines += [f"![{caption}]({file})", "", caption, ""]
    lines += ["## What we reproduce, and what not", "", findings_markdown(findings(summaries)), ""]
    rotation = [summaries[(t, "rotation")] for t in TABLE_ORDER if (t, "rotation") in summaries]
    if rotation:
        paper = [PAPER_RMSE["rotation"][t][2] for t in TABLE_ORDER]
        ours = [s["rmse"]["yaw"] for s in rotation]
        lines += [
            "Trajectory 3's z-rot errors: the paper's Table III gives "
            f"{min(paper):.2f}–{max(paper):.2f}°, about the turn per frame itself ({heading:.2f}° of heading, "
            f"{rotation[0]['step']['yaw']:.2f}° about body z): an estimate of no turn at all would score that. "
            f"Ours are {min(ours):.3f}–{max(ours):.3f}°, {100 * min(ours) / rotation[0]['step']['yaw']:.0f}–"
            f"{100 * max(ours) / rotation[0]['step']['yaw']:.0f} % of the turn. We reproduce the pattern of the "
            "paper's Table III across axes (small x errors, y errors several times larger), not the size of "
            "its z-rot errors.", ""]
    lines += [DISCUSSION, ""]
    return "\n".join(lines)


DISCUSSION = """\
Why the numbers differ from the paper's — the paper does not give what sets them, so these are our choices:

- **Altitude, tilt and range window.** The paper gives none of them. Ours (1 m, 15° down, 2.5–5 m) put the
  seabed over nearly the whole image; a steeper or farther view changes the band's length, its brightness
  across range and the number of seabed pixels, and every RMSE with them. The window matters even for the
  same seabed: its 512 bins over 2.5 m are half as long as over 0–5 m, so each gets half the echo energy
  (normalized intensity: a bin's share of the elevation) under the same noise.
- **Texture scale, hence the ordering of the seabeds.** The paper gives no texel size and explains its
  ordering by the independence of neighbouring pixels. Ours follows the sonar's resolution cell
  (`textures/README.md`): Gaussian texels of 9.77 mm (one range bin of the 0–5 m window), Perlin correlation
  lengths of 4.1 cm (low) and 20.4 cm (high), photographs at 4.1 cm per pixel. A beam is 14–26 mm wide at
  2.7–5 m, so each bin averages two or more independent Gaussian texels across the beam: what the sonar
  sees of the Gaussian seabed has less contrast than the Perlin low seabed, whose features are about a
  beam wide (`docs/seabeds/README.md`: band std 21 against 34). Where the Perlin low seabed registers better
  than the Gaussian one, this is why; the smooth Perlin high seabed, with little detail at the scale of a
  cell, registers worse than Perlin low, as in the paper (where the photographs are worse still). A coarser
  Gaussian texture would likely move the Gaussian seabed up (not tried here).
- **Brightness and noise.** The paper's reflectivity in 0–1 summed over a few rays would leave the seabed
  under the noise; we read it on the 0–255 scale (README, *Brightness*) and add the paper's Rayleigh noise to
  the intensity (our reading). The seabed's contrast against the speckle sets how well its texture registers.
- **The registration's details.** [26] gives the method; the paper does not give its window, mask,
  resolution or sub-pixel scheme. Ours (`registration/`) removes what does not move with the scene (the
  fan's edges, each range's mean, the seabed band's ends), whose pull on the estimates towards zero shows as
  a mean error against the motion (`results.csv`, `x_mean_err_mm` etc.).
- **y against z-rot.** A move to port and a turn to port both slide the fan sideways (the paper's Fig. 8): a
  registration that takes part of one for the other errs in both, which is the paper's explanation of its y
  errors above its x errors.
"""


def timing_markdown(run, keys, total_wall, cpu, settings):
    n = sum(run.frames.values())
    export = sum(run.export_times.values())
    sums = {stage: sum(run.times[k][stage] for k in keys) for stage in ("render", "register")}
    lines = [
        "# Time of the reproduction",
        "",
        f"`pipelines/reproduce_paper.py` on {settings['machine']}, {run.args.jobs} seabeds at a time, each "
        f"process on {run.args.threads} thread(s): {len(keys)} datasets, {n} frames, {n - len(keys)} pairs.",
        "",
        f"**Total: {total_wall:.0f} s wall-clock** ({total_wall / 60:.1f} min); CPU of every process it ran "
        f"{cpu:.0f} s, {100 * cpu / (total_wall * os.cpu_count()):.0f} % of the machine's "
        f"{os.cpu_count()} cores over the run (the rest went to other work on the machine, or to waiting).",
        "",
        "Each stage's wall-clock seconds summed over the datasets (two seabeds' stages overlap):",
        "",
        "| stage | seconds, summed | rate |",
        "|---|---|---|",
        f"| Blender: build and export the scenes (one start per seabed) | {export:.0f} | "
        f"{export / max(len(run.export_times), 1):.1f} s per seabed |",
        f"| sonar-render | {sums['render']:.0f} | {n / sums['render']:.0f} frames/s, one renderer |",
        f"| sonar-register | {sums['register']:.0f} | {(n - len(keys)) / sums['register']:.0f} pairs/s, "
        "one registration |",
        "",
        "| dataset | frames | render (s) | register (s) |",
        "|---|---|---|---|",
    ]
    for key in sorted(keys, key=lambda k: (TRAJECTORIES.index(k[1]), TABLE_ORDER.index(k[0]))):
        t = run.times[key]
        lines.append(f"| {dataset_name(*key)} | {run.frames[key]} | {t['render']:.1f} | {t['register']:.1f} |")
    lines += ["", "| seabed | Blender export of its trajectories (s) |", "|---|---|"]
    lines += [f"| {t} | {run.export_times[t]:.1f} |" for t in TABLE_ORDER if t in run.export_times]
    if run.fig4_seconds is not None:
        lines += ["", f"Then Fig. 4 (`pipelines/fig4.py` in Blender: the scene, its export, 3 frames rendered, the "
                      f"overview and the figure): {run.fig4_seconds:.1f} s."]
    return "\n".join(lines) + "\n"


def parse_args(argv):
    p = argparse.ArgumentParser(prog="reproduce_paper.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--work", default=str(REPO / "out" / "paper"), help="where the datasets go (default out/paper)")
    p.add_argument("--docs", default=str(REPO / "docs" / "paper"), help="where the pages go (default docs/paper)")
    p.add_argument("--textures", nargs="+", choices=SEABED_TEXTURES, default=list(SEABED_TEXTURES))
    p.add_argument("--trajectories", nargs="+", choices=TRAJECTORIES, default=list(TRAJECTORIES))
    p.add_argument("--limit", type=int, help="render only each dataset's first N frames (a quick check)")
    p.add_argument("--jobs", type=int, default=2, help="seabeds worked on at a time (default 2)")
    p.add_argument("--threads", type=int, default=1, help="threads of each renderer and registration (default 1)")
    p.add_argument("--fan-height", type=int,
                   help="sonar-register's Cartesian fan height in pixels (default its own: the range bins, 512)")
    p.add_argument("--reuse", action="store_true",
                   help="build and register nothing: the pages from the registrations --work holds")
    p.add_argument("--overwrite", action="store_true", help="replace existing datasets and pages")
    p.add_argument("--renderer", help="path of sonar-render")
    p.add_argument("--register", help="path of sonar-register")
    p.add_argument("--blender", default="blender")
    p.add_argument("--fig4", help="where Fig. 4's images go (default docs/fig4; with --docs DIR, DIR/fig4)")
    p.add_argument("--no-fig4", action="store_true", help="leave Fig. 4 out")
    args = p.parse_args(argv)
    if args.limit is not None and args.limit < 2:
        p.error("--limit must be at least 2 (a pair)")
    if args.jobs < 1 or args.threads < 1:
        p.error("--jobs and --threads must be at least 1")
    if args.fan_height is not None and args.fan_height < 64:
        p.error("--fan-height must be at least 64")
    docs = pathlib.Path(args.docs).resolve()
    if args.fig4 is None:
        args.fig4 = REPO / "docs" / "fig4" if docs == (REPO / "docs" / "paper").resolve() else docs / "fig4"
    args.fig4 = pathlib.Path(args.fig4).resolve()
    args.with_fig4 = not (args.no_fig4 or args.reuse)  # --reuse builds nothing: the pages only
    return args


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    started = time.monotonic()
    keys = [(t, j) for j in TRAJECTORIES if j in args.trajectories for t in TABLE_ORDER if t in args.textures]
    preset = load_preset("didson300")
    run = Run(args)
    docs = pathlib.Path(args.docs).resolve()
    outputs = ["README.md", "results.csv"] + ([] if args.reuse else ["timing.md"])
    try:
        if not args.overwrite:
            taken = [docs / f for f in outputs if (docs / f).exists()]
            taken += [] if args.reuse else [run.folder(k) for k in keys if run.folder(k).exists()]
            if args.with_fig4:
                taken += [f for f in fig4.outputs(args.fig4) if f.exists()]
                taken += [f for f in (run.work / "fig4" / "export", run.work / "fig4" / "images") if f.exists()]
            if taken:
                raise PipelineError(f"{taken[0]}: exists (--overwrite to replace it)")
        if not args.reuse:
            run.build_all(keys)
        if args.with_fig4:
            fig4_started = time.monotonic()
            try:
                fig4.run_in_blender(args.fig4, run.work / "fig4", args.blender, args.overwrite, args.renderer)
            except sonarsim.programs.ProgramError as error:
                raise PipelineError(f"Fig. 4: {error}") from None
            run.fig4_seconds = time.monotonic() - fig4_started
            run.log(f"Fig. 4: {args.fig4}/fig4.png in {run.fig4_seconds:.1f} s")
        summaries = run.summaries(keys)
        figures = []
        for name, key, source in FIGURES:
            path = run.folder(key) / "registration" / source
            if key in summaries and path.is_file():
                file = f"{name}_{dataset_name(*key)}.png"
                write_atomically(docs / file, path.read_bytes())
                figures.append((name, file))
        settings = {"sonar": preset["name"], "near_m": near_seabed_range(
                        fig5.SONAR_ALTITUDE, fig5.SONAR_PITCH_DEG, preset["elevation_aperture_deg"]),
                    "bin_mm": 1000 * (RANGE_WINDOW_M[1] - RANGE_WINDOW_M[0]) / preset["range_bins"],
                    "fan_mm": 1000 * RANGE_WINDOW_M[1] / (args.fan_height or preset["range_bins"]),
                    "fan_height": args.fan_height or preset["range_bins"]}
        write_atomically(docs / "README.md", paper_markdown(summaries, figures, settings))
        write_atomically(docs / "results.csv", results_csv(summaries))
        if not args.reuse:
            import seabed_gallery
            settings["machine"] = seabed_gallery.machine()
            wall = time.monotonic() - started
            usage = resource.getrusage(resource.RUSAGE_CHILDREN)
            write_atomically(docs / "timing.md",
                             timing_markdown(run, keys, wall, usage.ru_utime + usage.ru_stime, settings))
    except (PipelineError, SonarError) as error:
        print(f"reproduce_paper: {error}", file=sys.stderr)
        return 1
    print(f"{len(keys)} datasets in {time.monotonic() - started:.0f} s -> {docs}/README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
