"""Finding and running the renderer's command line, sonar-render."""
import json
import os
import shutil
import subprocess

from . import SonarError, resources


def installed_sonar_render():
    """The sonar-render that the installed zip records (build_zip.py --renderer), or ''."""
    try:
        return json.loads((resources.PACKAGE_DIR / "installed.json").read_text())["sonar_render"]
    except FileNotFoundError:
        return ""
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise SonarError(f"{resources.PACKAGE_DIR / 'installed.json'}: field sonar_render: {error}") from None


def find_sonar_render(preferred="", installed=None):
    """The first executable of: the installed renderer (installed_sonar_render() unless given), the
    preferred path, $SONAR_RENDER, sonar-render on PATH; or None."""
    if installed is None:
        installed = installed_sonar_render()
    for candidate in (installed, preferred, os.environ.get("SONAR_RENDER", "")):
        if candidate:
            path = os.path.abspath(os.path.expanduser(candidate))
            if os.path.isfile(path) and os.access(path, os.X_OK):
                return path
    return shutil.which("sonar-render")


def render(executable, input_dir, out_dir, frames=None, extra_args=(), timeout=None):
    """Runs `sonar-render --input DIR --out OUT [--frames A:B]`; returns its stdout, raises SonarError."""
    command = [executable, "--input", str(input_dir), "--out", str(out_dir), *extra_args]
    if frames is not None:
        command += ["--frames", f"{frames[0]}:{frames[1]}"]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise SonarError(f"sonar-render could not run: {error}") from None
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        raise SonarError(f"sonar-render failed: {lines[-1] if lines else f'exit code {done.returncode}'}")
    return done.stdout
