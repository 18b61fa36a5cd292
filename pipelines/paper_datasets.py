"""The paper's 18 datasets (section III): six seabeds x three trajectories, and each one's noise seed.

Blender-free: make_dataset.py, seabed_gallery.py and, inside Blender, fig5.py import it.
"""
import argparse
import hashlib

SEABED_TEXTURES = ("gaussian", "perlin_low", "perlin_high", "photo_mud", "photo_gravel", "photo_rock")
TRAJECTORIES = ("alternating", "xy", "rotation")
# The paper's names (Fig. 6, Tables I-III); which photograph is which number is ours.
SEABED_LABELS = {"gaussian": "Gaussian noise", "perlin_low": "Perlin low correlation",
                 "perlin_high": "Perlin high correlation", "photo_mud": "Photograph 1 (mud)",
                 "photo_gravel": "Photograph 2 (gravel)", "photo_rock": "Photograph 3 (rock)"}
NOISE_SEED_MAX = 2**31 - 1  # the sonar description's seed, as the add-on holds it (a Blender int)


def noise_seed(texture, trajectory, texture_seed):
    """The dataset's own noise seed: the first 4 bytes of SHA-256("<texture>:<trajectory>:<texture seed>"),
    big-endian, top bit cleared (0 .. 2^31 - 1).

    The renderer draws each pixel's noise from (seed, frame, pixel): datasets with one seed share their
    noise draws pixel for pixel. This seed is the same for the same dataset on every machine and differs
    between datasets.
    """
    digest = hashlib.sha256(f"{texture}:{trajectory}:{int(texture_seed)}".encode("utf-8")).digest()
    return int.from_bytes(digest[:4], "big") & NOISE_SEED_MAX


def range_window(text):
    """'MIN:MAX' (metres) -> (min, max), for argparse."""
    try:
        low, high = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected MIN:MAX in metres, e.g. 2.5:5") from None
    if not 0.0 <= low < high:
        raise argparse.ArgumentTypeError(f"{text!r}: needs 0 <= MIN < MAX")
    return low, high
