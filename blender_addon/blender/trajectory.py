"""Trajectories as keyframes on the sonar, and the sonar's evaluated pose at every frame."""
import math

from ..core import SonarError, poses
from ..core import trajectory as maths


def fcurves(obj):
    """The F-curves of obj's action, whatever the Blender version."""
    action = obj.animation_data.action
    if hasattr(action, "fcurves"):  # Blender 3.x and 4.x
        return action.fcurves
    from bpy_extras import anim_utils  # layered actions (Blender 5)
    return anim_utils.action_get_channelbag_for_slot(action, obj.animation_data.action_slot).fcurves


def keyframe_waypoints(context, obj, waypoints):
    """Replaces obj's animation by LINEAR keyframes at the waypoints; the scene's range spans them."""
    obj.animation_data_clear()
    obj.rotation_mode = "XYZ"
    for w in waypoints:
        obj.location = w.location
        obj.rotation_euler = w.rotation
        obj.keyframe_insert("location", frame=w.frame)
        obj.keyframe_insert("rotation_euler", frame=w.frame)
    for curve in fcurves(obj):
        for key in curve.keyframe_points:
            key.interpolation = "LINEAR"
        curve.update()
    scene = context.scene
    scene.frame_start, scene.frame_end = waypoints[0].frame, waypoints[-1].frame
    scene.frame_set(waypoints[0].frame)


def motion_scan(context, obj, start_location, end_location, start_rotation, end_rotation, frames, first_frame=1):
    waypoints = maths.linear_scan(start_location, end_location, start_rotation, end_rotation, frames, first_frame)
    keyframe_waypoints(context, obj, waypoints)
    return waypoints


def segment_trajectory(context, obj, start_location, start_rotation, segments, first_frame=1):
    waypoints = maths.chain_segments(start_location, start_rotation, segments, first_frame)
    keyframe_waypoints(context, obj, waypoints)
    return waypoints


def paper_trajectory(context, obj, which, start_location, start_rotation=(0.0, 0.0, 0.0), first_frame=1):
    if which not in maths.PAPER_TRAJECTORIES:
        raise SonarError(f"unknown trajectory {which!r} ({', '.join(maths.PAPER_TRAJECTORIES)})")
    return segment_trajectory(context, obj, start_location, start_rotation, maths.PAPER_TRAJECTORIES[which],
                              first_frame)


def frame_time(scene, frame):
    """Seconds since the scene's first frame, from its frame rate."""
    return (frame - scene.frame_start) * scene.render.fps_base / scene.render.fps


def sample_poses(context, obj, frames=None):
    """The object's evaluated world pose (animation, constraints, parents, drivers) at each frame."""
    scene = context.scene
    if frames is None:
        frames = range(scene.frame_start, scene.frame_end + 1, scene.frame_step)
    current = scene.frame_current
    samples = []
    try:
        for frame in frames:
            scene.frame_set(frame)
            matrix = obj.evaluated_get(context.evaluated_depsgraph_get()).matrix_world
            location, rotation, _scale = matrix.decompose()
            q = poses.canonical(tuple(rotation))
            if not all(math.isfinite(c) for c in location):
                raise SonarError(f"frame {frame}: the sonar's position is not finite")
            samples.append(poses.Pose(frame, frame_time(scene, frame), tuple(location), q))
    finally:
        scene.frame_set(current)
    return samples
