"""Poses of the sonar: quaternions (w, x, y, z), Blender's XYZ Euler angles, the pose CSV.

The pose CSV (the renderer's input) and its Pose are sonarsim's (sonarsim.poses).
"""
import math

from . import SonarError, reported, sonarsim

Pose = sonarsim.Pose
read_pose_csv = sonarsim.read_pose_csv


def quat_multiply(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_from_euler_xyz(rx, ry, rz):
    """Blender's 'XYZ' Euler (radians): rotate about X, then Y, then Z (R = Rz Ry Rx)."""
    def axis(i, angle):
        q = [math.cos(angle / 2), 0.0, 0.0, 0.0]
        q[1 + i] = math.sin(angle / 2)
        return tuple(q)
    return quat_multiply(axis(2, rz), quat_multiply(axis(1, ry), axis(0, rx)))


def quat_rotate(q, v):
    w, x, y, z = quat_multiply(quat_multiply(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def quat_angle(a, b):
    """Angle (radians) of the rotation taking orientation a to b; q and -q are the same orientation."""
    s = 1.0 if sum(x * y for x, y in zip(a, b)) >= 0 else -1.0
    diff = math.sqrt(sum((x - s * y) ** 2 for x, y in zip(a, b)))
    total = math.sqrt(sum((x + s * y) ** 2 for x, y in zip(a, b)))
    return 4.0 * math.atan2(diff, total)


def canonical(q):
    """Unit quaternion with w >= 0 (q and -q are the same rotation)."""
    n = math.sqrt(sum(c * c for c in q))
    if not n > 0 or not math.isfinite(n):
        raise SonarError(f"orientation {q} is not a rotation")
    s = (1.0 if q[0] >= 0 else -1.0) / n
    return tuple(c * s for c in q)


def write_pose_csv(path, poses):
    with reported():
        sonarsim.write_pose_csv(path, poses)
