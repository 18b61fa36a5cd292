"""PEP 517 backend: setuptools' own, imported from the system's packages when pip's build
environment (which has none) hides them. Asks for no build requirements, so nothing is downloaded."""
import site
import sys

try:
    import setuptools  # noqa: F401
except ImportError:
    sys.path.extend(p for p in site.getsitepackages([sys.base_prefix]) if p not in sys.path)

from setuptools import build_meta as _setuptools

build_wheel = _setuptools.build_wheel
build_sdist = _setuptools.build_sdist
prepare_metadata_for_build_wheel = _setuptools.prepare_metadata_for_build_wheel


def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


build_editable = _setuptools.build_editable
prepare_metadata_for_build_editable = _setuptools.prepare_metadata_for_build_editable


def get_requires_for_build_editable(config_settings=None):
    return []
