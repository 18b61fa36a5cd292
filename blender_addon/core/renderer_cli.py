"""Finding and running the renderer's command line, sonar-render (sonarsim.programs: one rule for the
add-on and the pipelines), with the add-on's own first choice: the renderer its installed zip records."""
import json

from . import SonarError, reported, resources, sonarsim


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
    preferred path, $SONAR_RENDER, sonar-render on PATH, the checkout's newest build; or None."""
    return sonarsim.programs.find("sonar-render", preferred, installed_sonar_render() if installed is None else installed)


def render(executable, input_dir, out_dir, frames=None, extra_args=(), timeout=None):
    """Runs `sonar-render --input DIR --out OUT [--frames A:B]`; returns its stdout, raises SonarError."""
    with reported():
        return sonarsim.programs.render(executable, input_dir, out_dir, frames, extra_args, timeout)
