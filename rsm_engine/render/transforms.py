"""4x4 matrix helpers (row-major numpy, column vectors, OpenGL clip conventions)."""
from __future__ import annotations

import math

import numpy as np


def perspective(tan_half: float, near: float, far: float, aspect: float = 1.0) -> np.ndarray:
    """Symmetric frustum; tan_half is the tangent of half the vertical field of view."""
    f = 1.0 / tan_half
    return np.array([
        [f / aspect, 0, 0, 0],
        [0, f, 0, 0],
        [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
        [0, 0, -1, 0],
    ])


def orthographic(l, r, b, t, n, f) -> np.ndarray:
    return np.array([
        [2 / (r - l), 0, 0, -(r + l) / (r - l)],
        [0, 2 / (t - b), 0, -(t + b) / (t - b)],
        [0, 0, -2 / (f - n), -(f + n) / (f - n)],
        [0, 0, 0, 1],
    ])


def view_from_rotation(rotation, eye) -> np.ndarray:
    """World-to-view matrix whose rows are the view axes expressed in world space."""
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = -np.asarray(rotation) @ np.asarray(eye, np.float64)
    return m


def look_along(eye, forward, up=None) -> np.ndarray:
    """World-to-view matrix of an eye looking down its -Z along ``forward``."""
    back = -np.asarray(forward, np.float64)
    back = back / np.linalg.norm(back)
    if up is None or abs(np.dot(np.asarray(up, np.float64), back)) > 0.999 * np.linalg.norm(up):
        up = np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    return view_from_rotation(np.array([right, np.cross(back, right), back]), eye)


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    return look_along(eye, np.asarray(target, np.float64) - np.asarray(eye, np.float64), up)


def object_matrix(location=(0, 0, 0), rotation_z=0.0, scale=(1, 1, 1)) -> np.ndarray:
    """Object-to-world matrix: scale, then a rotation about Z, then the translation."""
    c, s = math.cos(rotation_z), math.sin(rotation_z)
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag(scale)
    m[:3, 3] = location
    return m


def light_matrix(location, direction) -> np.ndarray:
    """Object-to-world matrix of a light at ``location`` shining along ``direction``."""
    return np.linalg.inv(look_along(location, direction))
