"""An independent numpy implementation of the maths (docs/math.md), row-wise on arrays.

Quaternions are [x y z w] = [v; b], vector part first; products are JPL.
"""

import numpy as np


def jpl(p, q):
    """p (x)JPL q = [p_w q_v + q_w p_v - p_v x q_v; p_w q_w - p_v . q_v], row-wise."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pv, pw = p[..., :3], p[..., 3:]
    qv, qw = q[..., :3], q[..., 3:]
    v = pw * qv + qw * pv - np.cross(pv, qv)
    w = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    return np.concatenate([v, w], axis=-1)


def inverse(q):
    q = np.array(q, dtype=float)
    q[..., :3] *= -1.0
    return q


def exp(d):
    """Exp(d) = [sin|d| d/|d|; cos|d|] (d = 0 gives [0 0 0 1])."""
    d = np.asarray(d, dtype=float)
    t = np.linalg.norm(d, axis=-1, keepdims=True)
    safe = np.where(t > 0, t, 1.0)
    s = np.where(t > 0, np.sin(t) / safe, 1.0)
    return np.concatenate([s * d, np.cos(t)], axis=-1)


def log(q):
    """Log(q) = atan2(|q_v|, q_w) q_v / |q_v|."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    safe = np.where(n > 0, n, 1.0)
    scale = np.where(n > 0, np.arctan2(n, q[..., 3:]) / safe, 1.0 / q[..., 3:])
    return scale * q[..., :3]


def boxplus(f, d):
    return jpl(exp(d), f)


def boxminus(y, x):
    return log(jpl(y, inverse(x)))


def from_point(p):
    p = np.asarray(p, dtype=float)
    h = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)
    return h / np.linalg.norm(h, axis=-1, keepdims=True)


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def plus_jacobian(f):
    """F = [b I + [v x]; -v^T] (4x3) of one quaternion."""
    v, b = f[:3], f[3]
    return np.vstack([b * np.eye(3) + skew(v), -v[None, :]])


def transform(F, R, p):
    """g = T f / |T f|, T f = [R (v - b p); b], row-wise."""
    F = np.asarray(F, dtype=float)
    v, b = F[:, :3], F[:, 3:]
    tf = np.concatenate([(v - b * p) @ R.T, b], axis=1)
    return tf / np.linalg.norm(tf, axis=1, keepdims=True)


def project(G):
    """y = [w_x / w_z, w_y / w_z] and valid (in front: w_z / c > 0, or w_z > 0 at c = 0)."""
    G = np.asarray(G, dtype=float)
    wz, c = G[:, 2], G[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        y = G[:, :2] / wz[:, None]
    valid = np.where(c == 0, wz > 0, (wz > 0) == (c > 0))
    return y, valid


def rotation(theta):
    """exp([theta x]) by Rodrigues' formula."""
    t = np.linalg.norm(theta)
    K = skew(theta / t) if t > 0 else np.zeros((3, 3))
    return np.eye(3) + np.sin(t) * K + (1.0 - np.cos(t)) * K @ K


def random_features(rng, n):
    """n unit quaternions, both signs of b and some points at infinity."""
    F = rng.normal(size=(n, 4))
    F[::7, 3] = 0.0
    return F / np.linalg.norm(F, axis=1, keepdims=True)
