"""sonarsim: read the datasets sonar-render writes, and the geometry of their images.

    import sonarsim
    ds = sonarsim.Dataset("out/run", layers=True)
    sample = ds[0]                                   # frame, time_s, pose, polar, fan, layers, truth
    r, theta = ds.geometry.pixel_to_polar(100, 48)   # range (m) and azimuth (rad) of a pixel
    world = ds.geometry.pixel_to_world(100, 48, 0.05, sample.pose)   # at elevation 0.05 rad
    ds = sonarsim.Dataset("out/labelled", labels=True)              # a run with --labels
    ds.boxes(ds.frames[0]), ds.instances(ds.frames[0])               # boxes and instance mask (labels.py)

The package is the one Python reader (and writer) of the pose CSV
(poses.py) and of the sonar description (description.py: its fields from
sonar_description.schema.json, defaults and checks); the Blender add-on and
the pipelines use it.

Needs numpy (Pillow for PNGs, imported when one is read); EXR layers need
OpenImageIO's Python module; the PyTorch adapter (Dataset.torch()) needs
PyTorch; both are imported only when used. Conventions are the renderer's
(README, Conventions).
"""
from . import description, labels
from .dataset import Dataset, Frame
from .errors import DatasetError
from .fan import FanGeometry
from .images import read_exr, read_png
from .poses import Pose, quaternion_matrix, read_pose_csv, write_pose_csv
from .sonar import SonarGeometry, direction, read_sonar_json

__version__ = "0.1.0"
__all__ = ["Dataset", "DatasetError", "FanGeometry", "Frame", "Pose", "SonarGeometry", "description", "direction",
           "labels", "quaternion_matrix", "read_exr", "read_png", "read_pose_csv", "read_sonar_json", "write_pose_csv"]
