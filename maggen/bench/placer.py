"""Placer benchmark: frames per second of :func:`maggen.body.place`, against a plain-numpy peer.

Three forms of the call are timed: plain, with the default mounting error, and as the dataset
generator calls it (mounting error, ``root_rot=`` the turned root, ``joint_rot=False``).

The peer is the textbook batched implementation (a Python loop over the 24 joints of stacked
numpy ``matmul`` / ``einsum`` calls, as in smplx's ``batch_rigid_transform``, then LBS of the six
sites, with SMPL's pose correctives for SMPL files); both must agree to rounding. Our kernels are
serial (one thread); the peer's stacked 3 x 3 products and einsums do not use BLAS threads.
"""
from __future__ import annotations


import numpy as np

from ..constants import IMU_ORIENTATION_JOINTS, SMPL_PARENTS
from ..rotations import exp_so3
from ._timing import best_of


def random_motion(n_frames: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Smooth random local rotations (T, 24, 3, 3) within +-0.6 rad per axis and a walking root path."""
    g = np.random.default_rng(seed)
    t = np.arange(n_frames) / 100.0
    f = g.uniform(0.2, 2.0, (24, 3))
    ph = g.uniform(0, 2 * np.pi, (24, 3))
    amp = g.uniform(0.05, 0.6, (24, 3))
    rv = amp * np.sin(2 * np.pi * f * t[:, None, None] + ph)
    trans = np.stack([1.2 * t, 0.02 * np.sin(2 * np.pi * 2 * t), 0.3 * np.sin(0.5 * t)], axis=1)
    return exp_so3(rv), trans


def numpy_peer(local_rot, trans, rest_joints, site_rest, site_idx, site_w, site_posedirs=None, posedir_joints=None):
    """Reference placer in plain numpy: FK by a loop over joints of stacked products, site LBS
    (after SMPL's pose-corrective offsets when ``site_posedirs`` (6, 3, 9 n) is given)."""
    T = len(local_rot)
    if site_posedirs is not None:
        feat = (local_rot[:, posedir_joints] - np.eye(3)).reshape(T, -1)
        site_rest = site_rest + np.einsum("sck,tk->tsc", site_posedirs, feat)
    else:
        site_rest = np.broadcast_to(site_rest, (T,) + site_rest.shape)
    glob = np.empty_like(local_rot)
    pos = np.empty((T, 24, 3))
    glob[:, 0] = local_rot[:, 0]
    pos[:, 0] = rest_joints[0] + trans
    for i in range(1, 24):
        p = SMPL_PARENTS[i]
        glob[:, i] = glob[:, p] @ local_rot[:, i]
        pos[:, i] = pos[:, p] + np.einsum("tij,j->ti", glob[:, p], rest_joints[i] - rest_joints[p])
    G = glob[:, site_idx]  # (T, 6, K, 3, 3)
    x = site_rest[:, :, None, :] - rest_joints[site_idx]  # (T, 6, K, 3)
    sites = np.einsum("sk,tskij,tskj->tsi", site_w, G, x) + np.einsum("sk,tski->tsi", site_w, pos[:, site_idx])
    return glob[:, IMU_ORIENTATION_JOINTS], sites, pos, glob


def run(n_frames: int = 20_000, repeat: int = 5, body: str = "open", seed: int = 0) -> dict:
    """Time the placer (no mounting error, and the default one) and the numpy peer on one motion."""
    from ..body import MountingError, load_body, place

    b = load_body(body)
    R, tr = random_motion(n_frames, seed)
    place(R[:10], tr[:10], 100.0, b, mounting=MountingError())  # compile / load the numba cache
    t_plain, traj = best_of(lambda: place(R, tr, 100.0, b), repeat)
    t_mount, _ = best_of(lambda: place(R, tr, 100.0, b, mounting=MountingError(), seed=seed), repeat)
    # the dataset generator's call: turned root passed beside the rotations, joint rotations not kept
    root = np.ascontiguousarray(R[:, 0])
    t_gen, _ = best_of(lambda: place(R, tr, 100.0, b, mounting=MountingError(), seed=seed, root_rot=root,
                                     joint_rot=False), repeat)
    idx, w = b.site_skin
    t_peer, (Rp, sp, jp, _) = best_of(lambda: numpy_peer(R, tr, b.rest_joints, b.site_rest, idx, w, b.site_posedirs,
                                                       b.posedir_joints), max(1, repeat // 2))
    err = max(float(np.abs(traj.R_GS - Rp).max()), float(np.abs(traj.pos - sp).max()),
              float(np.abs(traj.joints - jp).max()))
    return {
        "body": b.name, "frames": n_frames, "threads": 1, "pose_correctives": b.site_posedirs is not None,
        "frames_per_s": n_frames / t_plain,
        "frames_per_s_with_mounting": n_frames / t_mount,
        "frames_per_s_generator_call": n_frames / t_gen,
        "numpy_peer_frames_per_s": n_frames / t_peer,
        "speedup_vs_numpy": t_peer / t_plain,
        "max_abs_diff_vs_numpy": err,
        "target_frames_per_s": 200_000,
    }
