"""Resampling: exact at the input samples, smooth in between, derivatives match analytic motion."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, RotationSpline

from maggen.errors import InputError
from maggen.motion import Motion, resample
from maggen.rotations import angle_between, exp_so3, log_so3

J = 24
_F = np.linspace(0.3, 0.9, J)  # per-joint frequencies, Hz


def _rotvec(t):
    """(T, 24, 3) analytic rotation vectors: every joint swings about a moving axis."""
    w = 2 * np.pi * _F[None, :] * t[:, None]
    return np.stack([0.6 * np.sin(w), 0.4 * np.cos(0.7 * w + 0.3), 0.3 * np.sin(1.3 * w + 1.0)], -1)


def _trans(t):
    return np.stack([0.5 * np.sin(2 * np.pi * 0.5 * t), 0.9 + 0.05 * np.sin(2 * np.pi * 1.8 * t),
                     0.3 * t + 0.2 * np.cos(2 * np.pi * 0.3 * t)], -1)


def _trans_acc(t):
    w1, w2, w3 = 2 * np.pi * 0.5, 2 * np.pi * 1.8, 2 * np.pi * 0.3
    return np.stack([-0.5 * w1 ** 2 * np.sin(w1 * t), -0.05 * w2 ** 2 * np.sin(w2 * t),
                     -0.2 * w3 ** 2 * np.cos(w3 * t)], -1)


def _omega_body(t, h=1e-5):
    """Body-frame angular velocity of the analytic rotations, (R^T dR/dt)^vee, by a 1e-5 s
    central difference (error ~1e-10, far below what is tested)."""
    Rm, Rp = exp_so3(_rotvec(t - h)), exp_so3(_rotvec(t + h))
    return log_so3(np.swapaxes(Rm, -1, -2) @ Rp) / (2 * h)


def _motion(rate=60.0, dur=6.0):
    t = np.arange(int(dur * rate) + 1) / rate
    return Motion(poses=_rotvec(t), trans=_trans(t), rate=rate, source="analytic")


@pytest.mark.parametrize("rate_out", [100.0, 200.0, 400.0])
def test_resampled_derivatives_match_analytic(rate_out):
    m = _motion(60.0)
    s = resample(m, rate_out)
    t = s.t
    inner = (t > 0.5) & (t < t[-1] - 0.5)  # spline end conditions only matter near the ends
    # rotations themselves
    err = angle_between(s.rot, exp_so3(_rotvec(t)))
    assert err[inner].max() < 1e-5
    # gyroscope-style angular velocity from consecutive rotations, at the mid-points
    w = log_so3(np.swapaxes(s.rot[:-1], -1, -2) @ s.rot[1:]) * rate_out
    tm = t[:-1] + 0.5 / rate_out
    w_ref = _omega_body(tm)
    k = inner[:-1]
    rel = np.abs(w - w_ref)[k].max() / np.abs(w_ref[k]).max()
    assert rel < 1e-3
    # angular acceleration (finite difference of the angular velocity), C2 continuity of the spline
    a = np.diff(w, axis=0) * rate_out
    a_ref = np.diff(w_ref, axis=0) * rate_out
    kk = inner[1:-1]
    assert np.abs(a - a_ref)[kk].max() / np.abs(a_ref[kk]).max() < 5e-3
    # accelerometer-style linear acceleration: second central difference of the positions
    acc = (s.trans[2:] - 2 * s.trans[1:-1] + s.trans[:-2]) * rate_out ** 2
    acc_ref = _trans_acc(t[1:-1])
    assert np.abs(acc - acc_ref)[kk].max() / np.abs(acc_ref).max() < 1e-2


def test_resample_passes_through_the_input_samples_and_keeps_metadata():
    m = _motion(50.0, 3.0)
    m.betas = np.arange(10.0)
    m.gender = "female"
    s = resample(m, 100.0)  # every second output sample is an input sample
    assert s.n_frames == 2 * m.n_frames - 1
    np.testing.assert_allclose(angle_between(s.rot[::2], exp_so3(m.poses)), 0, atol=1e-7)
    np.testing.assert_allclose(s.trans[::2], m.trans, atol=1e-12)
    np.testing.assert_allclose(exp_so3(s.poses), s.rot, atol=1e-9)
    assert s.gender == "female" and s.source == "analytic" and s.rate == 100.0
    np.testing.assert_array_equal(s.betas, m.betas)


def test_normalised_quaternion_spline_agrees_with_scipy_rotation_spline():
    m = _motion(60.0, 4.0)
    s = resample(m, 240.0)
    t_in = np.arange(m.n_frames) / m.rate
    for j in (0, 7, 23):
        ref = RotationSpline(t_in, Rotation.from_rotvec(m.poses[:, j]))(s.t).as_matrix()
        assert angle_between(s.rot[:, j], ref).max() < 1e-3


def test_resample_grid_handles_any_input_rate():
    for rate_in in (30.0, 59.94, 120.0, 250.0):
        m = _motion(rate_in, 2.0)
        s = resample(m, 100.0)
        assert s.n_frames == int(np.floor(m.duration * 100.0 + 1e-9)) + 1
        assert s.rot.shape == (s.n_frames, 24, 3, 3) and s.trans.shape == (s.n_frames, 3)


def test_sign_flips_of_the_input_do_not_disturb_the_spline():
    # the same rotations written with angles past pi (|v| -> 2 pi - |v|, axis flipped) are
    # the same motion; the resampled curve must be identical
    m = _motion(60.0, 2.0)
    v = m.poses.copy()
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    alt = -v / n * (2 * np.pi - n)
    flipped = Motion(poses=np.where(np.arange(m.n_frames)[:, None, None] % 3 == 0, alt, v),
                     trans=m.trans, rate=m.rate)
    np.testing.assert_allclose(resample(flipped, 100.0).rot, resample(m, 100.0).rot, atol=1e-9)


def test_cutoff_smoothing_removes_jitter():
    m = _motion(120.0, 4.0)
    noisy = Motion(poses=m.poses, trans=m.trans + np.random.default_rng(0).normal(0, 0.002, m.trans.shape),
                   rate=m.rate)
    rough = resample(noisy, 100.0)
    smooth = resample(noisy, 100.0, cutoff_hz=6.0)
    acc = lambda p: (p[2:] - 2 * p[1:-1] + p[:-2]) * 100.0 ** 2
    ref = _trans_acc(rough.t[1:-1])
    assert np.abs(acc(smooth.trans) - ref)[20:-20].std() < 0.2 * np.abs(acc(rough.trans) - ref)[20:-20].std()


@pytest.mark.parametrize("rate", [0.0, -5.0, np.inf, 1e6])
def test_bad_output_rate_is_an_input_error(rate):
    with pytest.raises(InputError, match="rate"):
        resample(_motion(60.0, 1.0), rate)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 97])
def test_compiled_path_equals_the_scipy_reference(n):
    rng = np.random.default_rng(n)
    m = Motion(poses=rng.normal(0, 0.6, (n, 24, 3)), trans=rng.normal(size=(n, 3)), rate=59.94)
    fast, ref = resample(m, 173.0), resample(m, 173.0, method="reference")
    assert fast.n_frames == ref.n_frames
    np.testing.assert_allclose(fast.rot, ref.rot, atol=1e-12)
    np.testing.assert_allclose(fast.trans, ref.trans, atol=1e-12)
    np.testing.assert_allclose(fast.poses, ref.poses, atol=1e-12)
    smooth_f = resample(m, 100.0, cutoff_hz=5.0)
    smooth_r = resample(m, 100.0, cutoff_hz=5.0, method="reference")
    np.testing.assert_allclose(smooth_f.rot, smooth_r.rot, atol=1e-12)


def test_fused_rotation_spline_equals_the_two_kernel_path():
    """eval_rotation_spline = quats_to_rot_and_rotvec(eval_spline(...)): the matrices bit for bit,
    the rotation vectors (numpy's vectorised arctan2 against libm's) to round-off."""
    from maggen.motion import _fastspline as fs

    rng = np.random.default_rng(4)
    n = 157
    q = fs.rotvec_to_quat_continuous(rng.normal(0, 0.8, (n, 24, 3))).reshape(n, -1)
    q[5, :4] = 0.0  # a zero quaternion component set, and tiny rotations
    q[6, :4] = [1.0, 1e-10, 0.0, 0.0]
    M = fs.notaknot_second_derivatives(q, 1 / 60.0)
    t = np.arange(int((n - 1) / 60.0 * 100.0) + 1) / 100.0
    R, v = fs.eval_rotation_spline(q, M, 1 / 60.0, t)
    R2, v2 = fs.quats_to_rot_and_rotvec(fs.eval_spline(q, M, 1 / 60.0, t).reshape(len(t), -1, 4))
    np.testing.assert_array_equal(R, R2)
    np.testing.assert_allclose(v, v2, rtol=0, atol=4e-15)
    assert np.mean(v == v2) > 0.9
