"""Finding and running the project's command-line programs (sonar-render, sonar-register).

One rule for every caller (the add-on, the pipelines, the tests): a program is the first executable of
the installed one (the add-on's zip records it), the one asked for, its environment variable
($SONAR_RENDER, $SONAR_REGISTER), the one on PATH, then, run from a checkout, the most recently built
build*/<subdir>/<name> of the repository.
"""
import os
import pathlib
import shutil
import subprocess

# The checkout this package lies in (python/sonarsim), or None when it is installed or bundled elsewhere.
_ROOT = pathlib.Path(__file__).resolve().parents[2]
CHECKOUT = _ROOT if (_ROOT / "renderer").is_dir() and (_ROOT / "python" / "sonarsim").is_dir() else None
PROGRAMS = {"sonar-render": ("SONAR_RENDER", "renderer"), "sonar-register": ("SONAR_REGISTER", "registration")}


class ProgramError(Exception):
    """A program is missing or failed: the message says which and why, in one line."""


def _executable(path):
    return os.path.isfile(path) and os.access(path, os.X_OK)


def newest_built(subpath, root=None):
    """The most recently built build*/<subpath> of the checkout (or of `root`), or None."""
    root = root or CHECKOUT
    if root is None:
        return None
    built = [c for c in (b / subpath for b in pathlib.Path(root).glob("build*")) if _executable(c)]
    return str(max(built, key=lambda c: c.stat().st_mtime)) if built else None


def find(name, preferred="", installed=""):
    """The first executable of: `installed`, `preferred`, $<NAME's variable>, `name` on PATH, the checkout's
    newest build; or None."""
    variable, subdir = PROGRAMS[name]
    for candidate in (installed, preferred, os.environ.get(variable, "")):
        if candidate:
            path = os.path.abspath(os.path.expanduser(candidate))
            if _executable(path):
                return path
    return shutil.which(name) or newest_built(f"{subdir}/{name}")


def require(name, preferred=""):
    """find(name, preferred), or a ProgramError saying how to get it."""
    found = find(name, preferred)
    if found:
        return found
    variable = PROGRAMS[name][0]
    raise ProgramError(f"{name} not found: build it (scripts/build.sh), or pass its path (--renderer, "
                       f"--register) or set ${variable}")


def run(executable, args, timeout=None, name=None):
    """Runs `executable args...`; returns its stdout, raises ProgramError with its last line of stderr."""
    name = name or os.path.basename(str(executable))
    try:
        done = subprocess.run([str(executable), *map(str, args)], capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise ProgramError(f"{name} could not run: {error}") from None
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        raise ProgramError(f"{name} failed: {lines[-1] if lines else f'exit code {done.returncode}'}")
    return done.stdout


def render(executable, input_dir, out_dir, frames=None, extra_args=(), timeout=None):
    """Runs `sonar-render --input DIR --out OUT [extra args] [--frames A:B]`; returns its stdout."""
    args = ["--input", input_dir, "--out", out_dir, *extra_args]
    if frames is not None:
        args += ["--frames", f"{frames[0]}:{frames[1]}"]
    return run(executable, args, timeout=timeout, name="sonar-render")
