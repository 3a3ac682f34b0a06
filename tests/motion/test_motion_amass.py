"""AMASS-format reader and writer: every layout round-trips, Z-up becomes Y-up, bad files fail clearly."""
import numpy as np
import pytest

from maggen.constants import ZUP_TO_YUP
from maggen.errors import InputError
from maggen.motion import Motion, load_amass, save_amass
from maggen.rotations import exp_so3, log_so3

N = 12


def _smpl24(rng):
    return rng.normal(0, 0.4, (N, 24, 3))


def _write(path, **arrays):
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


def _amass(rng, width, rate_key="mocap_framerate", rate=120.0):
    """A synthetic AMASS file of the given layout, and the SMPL poses it encodes (Z-up root)."""
    smpl = _smpl24(rng)
    if width == 72:
        poses = smpl.reshape(N, 72)
    else:
        n_j = width // 3
        j = rng.normal(0, 0.3, (N, n_j, 3))  # fingers, jaw, eyes: anything
        j[:, :22] = smpl[:, :22]
        lh, rh = (22, 37) if width == 156 else (25, 40)
        j[:, lh], j[:, rh] = smpl[:, 22], smpl[:, 23]
        poses = j.reshape(N, width)
    trans = rng.normal(0, 1, (N, 3))
    arrays = dict(poses=poses, trans=trans, betas=rng.normal(size=16), gender=np.array("female"))
    arrays[rate_key] = np.array(rate)
    return arrays, smpl, trans


def _expected_yup(smpl, trans):
    exp = smpl.copy()
    exp[:, 0] = log_so3(ZUP_TO_YUP @ exp_so3(smpl[:, 0]))
    return exp, trans @ ZUP_TO_YUP.T


@pytest.mark.parametrize("width", [72, 156, 165])
@pytest.mark.parametrize("rate_key", ["mocap_framerate", "mocap_frame_rate"])
def test_each_layout_reads_into_yup_smpl(tmp_path, width, rate_key):
    rng = np.random.default_rng(width)
    arrays, smpl, trans = _amass(rng, width, rate_key, rate=59.94)
    m = load_amass(_write(tmp_path / "clip.npz", **arrays))
    exp_poses, exp_trans = _expected_yup(smpl, trans)
    np.testing.assert_allclose(exp_so3(m.poses), exp_so3(exp_poses), atol=1e-9)
    np.testing.assert_allclose(m.trans, exp_trans, atol=1e-12)
    assert m.rate == 59.94 and m.gender == "female" and m.source == "clip.npz"
    np.testing.assert_array_equal(m.betas, arrays["betas"])
    # ... and what save_amass writes reads back to the same motion
    m2 = load_amass(save_amass(m, tmp_path / "again.npz") or tmp_path / "again.npz")
    np.testing.assert_allclose(exp_so3(m2.poses), exp_so3(m.poses), atol=1e-9)
    np.testing.assert_allclose(m2.trans, m.trans, atol=1e-12)
    assert m2.rate == m.rate and m2.gender == m.gender


def test_zup_to_yup_turns_amass_up_into_plus_y(tmp_path):
    # a body standing upright in AMASS (identity root, Z-up) must stand upright in maggen
    arrays, _, _ = _amass(np.random.default_rng(0), 72)
    arrays["poses"][:] = 0.0
    arrays["trans"][:] = [0.3, 0.2, 1.0]  # 1 m above the AMASS floor, 0.2 m along AMASS +y
    m = load_amass(_write(tmp_path / "up.npz", **arrays))
    np.testing.assert_allclose(m.trans[0], [0.3, 1.0, -0.2])
    np.testing.assert_allclose(exp_so3(m.poses[0, 0]), ZUP_TO_YUP, atol=1e-12)
    # the AMASS up axis (+Z, in the root frame's rest pose it is the body's +Z) now points to +Y
    np.testing.assert_allclose(exp_so3(m.poses[0, 0]) @ [0, 0, 1], [0, 1, 0], atol=1e-12)


def test_smplx_stage2_keys_without_poses(tmp_path):
    rng = np.random.default_rng(1)
    smpl = _smpl24(rng)
    hand = np.zeros((N, 90))
    hand[:, :3], hand[:, 45:48] = smpl[:, 22], smpl[:, 23]
    trans = rng.normal(size=(N, 3))
    p = _write(tmp_path / "stageii.npz", root_orient=smpl[:, 0], pose_body=smpl[:, 1:22].reshape(N, 63),
               pose_hand=hand, trans=trans, betas=np.zeros(16), gender=np.array(b"male"),
               mocap_frame_rate=np.array(120.0))
    m = load_amass(p)
    exp_poses, exp_trans = _expected_yup(smpl, trans)
    np.testing.assert_allclose(exp_so3(m.poses), exp_so3(exp_poses), atol=1e-9)
    np.testing.assert_allclose(m.trans, exp_trans, atol=1e-12)
    assert m.gender == "male"


def test_hands_zero_option_clears_joints_22_23(tmp_path):
    arrays, smpl, _ = _amass(np.random.default_rng(2), 156)
    m = load_amass(_write(tmp_path / "h.npz", **arrays), hands="zero")
    np.testing.assert_array_equal(m.poses[:, 22:], 0.0)
    np.testing.assert_allclose(m.poses[:, 1:22], smpl[:, 1:22])


def test_procedural_like_motion_round_trips_exactly(tmp_path):
    rng = np.random.default_rng(3)
    m = Motion(poses=_smpl24(rng), trans=rng.normal(size=(N, 3)), betas=rng.normal(size=10), gender="male",
               rate=100.0, source="x")
    save_amass(m, tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz", allow_pickle=False) as z:
        assert z["poses"].shape == (N, 156) and z["betas"].shape == (16,)
        assert float(z["mocap_framerate"]) == 100.0 and str(z["gender"]) == "male"
        # the file is Z-up: maggen's +Y translation is AMASS's +Z
        np.testing.assert_allclose(z["trans"], m.trans @ ZUP_TO_YUP)
    m2 = load_amass(tmp_path / "m.npz")
    np.testing.assert_allclose(exp_so3(m2.poses), exp_so3(m.poses), atol=1e-12)
    np.testing.assert_allclose(m2.betas[:10], m.betas)
    np.testing.assert_array_equal(m2.betas[10:], 0.0)


def _good(rng=None):
    return _amass(rng or np.random.default_rng(9), 156)[0]


def _bad_cases():
    cases = []
    for key in ("poses", "trans", "betas", "gender", "mocap_framerate"):
        a = _good()
        del a[key]
        cases.append((f"missing-{key}", a, key))
    a = _good(); a["poses"][3, 5] = np.nan; cases.append(("nan-poses", a, "poses"))
    a = _good(); a["trans"][0, 1] = np.inf; cases.append(("inf-trans", a, "trans"))
    a = _good(); a["betas"][2] = np.nan; cases.append(("nan-betas", a, "betas"))
    a = _good(); a["poses"] = a["poses"][:1]; a["trans"] = a["trans"][:1]; cases.append(("one-frame", a, "poses"))
    a = _good(); a["poses"] = a["poses"][:0]; a["trans"] = a["trans"][:0]; cases.append(("zero-frames", a, "poses"))
    for r in (0.0, -30.0, 5000.0, np.nan):
        a = _good(); a["mocap_framerate"] = np.array(r); cases.append((f"rate-{r}", a, "mocap_framerate"))
    a = _good(); a["mocap_framerate"] = np.array([60.0, 60.0]); cases.append(("rate-vector", a, "mocap_framerate"))
    a = _good(); a["poses"] = a["poses"][:, :150]; cases.append(("width-150", a, "poses"))
    a = _good(); a["poses"] = a["poses"].reshape(N, 52, 3); cases.append(("poses-3d", a, "poses"))
    a = _good(); a["trans"] = a["trans"][:-2]; cases.append(("trans-length", a, "trans"))
    a = _good(); a["trans"] = a["trans"][:, :2]; cases.append(("trans-width", a, "trans"))
    a = _good(); a["gender"] = np.array("robot"); cases.append(("gender-value", a, "gender"))
    a = _good(); a["gender"] = np.array(1.0); cases.append(("gender-dtype", a, "gender"))
    a = _good(); a["poses"] = a["poses"].astype(str); cases.append(("poses-strings", a, "poses"))
    return cases


@pytest.mark.parametrize("name,arrays,key", _bad_cases(), ids=[c[0] for c in _bad_cases()])
def test_bad_files_name_the_file_and_key(tmp_path, name, arrays, key):
    p = _write(tmp_path / f"{name}.npz", **arrays)
    with pytest.raises(InputError) as e:
        load_amass(p)
    msg = str(e.value)
    assert str(p) in msg and f"'{key}'" in msg
    assert "\n" not in msg


def test_pickled_object_arrays_are_refused_not_unpickled(tmp_path):
    a = _good()
    a["gender"] = np.array({"evil": 1}, dtype=object)
    p = tmp_path / "pickled.npz"
    with open(p, "wb") as f:
        np.savez(f, **a)  # object arrays are pickled inside the archive
    with pytest.raises(InputError, match=r"pickled.npz: key 'gender'.*pickle"):
        load_amass(p)


def test_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_amass(tmp_path / "absent.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not a zip archive")
    with pytest.raises(InputError, match="junk.npz"):
        load_amass(junk)
    single = tmp_path / "single.npy"
    np.save(single, np.zeros(3))
    with pytest.raises(InputError, match="single .npy"):
        load_amass(single)


def test_hasher_gets_the_file_bytes_and_the_motion_is_unchanged(tmp_path):
    import hashlib

    p = _write(tmp_path / "clip.npz", **_good())
    h = hashlib.sha256()
    m = load_amass(p, hasher=h)
    assert h.hexdigest() == hashlib.sha256(p.read_bytes()).hexdigest()
    ref = load_amass(p)
    for k in ("poses", "trans", "betas"):
        np.testing.assert_array_equal(getattr(m, k), getattr(ref, k))
    assert (m.rate, m.gender, m.source) == (ref.rate, ref.gender, ref.source)


def test_compressed_fortran_and_big_endian_members_read_like_numpy(tmp_path):
    """Members the zero-copy reader does not map (deflated) or maps with a twist (Fortran order,
    big-endian, int) give numpy.load's values."""
    a = _good()
    a["poses"] = np.asfortranarray(a["poses"])
    a["trans"] = a["trans"].astype(">f8")
    a["mocap_framerate"] = np.array(120, dtype=np.int32)
    plain = load_amass(_write(tmp_path / "plain.npz", **_good()))
    twisted = load_amass(_write(tmp_path / "twisted.npz", **a))
    with open(tmp_path / "packed.npz", "wb") as f:
        np.savez_compressed(f, **_good())
    packed = load_amass(tmp_path / "packed.npz")
    for m in (twisted, packed):
        np.testing.assert_array_equal(m.poses, plain.poses)
        np.testing.assert_array_equal(m.trans, plain.trans)
        assert m.rate == 120.0


def test_a_flipped_byte_in_an_array_is_reported_as_corrupt(tmp_path):
    p = _write(tmp_path / "clip.npz", **_good())
    data = bytearray(p.read_bytes())
    i = data.index(b"'descr'") + 400  # inside the first member's array data
    data[i] ^= 0x40
    p.write_bytes(bytes(data))
    with pytest.raises(InputError, match=r"clip.npz: key '\w+' is corrupt \(Bad CRC-32"):
        load_amass(p)


def test_zup_root_conversion_matches_the_numpy_formula(tmp_path):
    rng = np.random.default_rng(5)
    arrays, smpl, trans = _amass(rng, 156)
    arrays["poses"][3, :3] = 0.0  # identity root
    arrays["poses"][4, :3] = [np.pi - 1e-9, 0.0, 0.0]  # near a half turn
    smpl[3, 0], smpl[4, 0] = 0.0, [np.pi - 1e-9, 0.0, 0.0]
    m = load_amass(_write(tmp_path / "clip.npz", **arrays))
    want = log_so3(ZUP_TO_YUP @ exp_so3(smpl[:, 0]))
    np.testing.assert_allclose(exp_so3(m.poses[:, 0]), exp_so3(want), atol=1e-14)
    np.testing.assert_allclose(m.poses[:, 1:], smpl[:, 1:], atol=0)


@pytest.mark.parametrize("member", [
    b"\x93NUMPY",                                                        # cut after the magic
    b"\x93NUMPY\x01\x00" + (60).to_bytes(2, "little") + b"{'descr': '<x8', 'fortran_order': False, 'shape': (3, 72), }".ljust(60) + b"\0" * 64,
    b"\x93NUMPY\x01\x00" + (90).to_bytes(2, "little") + b"{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999, 72), }".ljust(90),
    b"\x93NUMPY\x01\x00" + (40).to_bytes(2, "little") + b"{'descr': '<f8', 'fortran_order': Fa".ljust(40),  # cut header
    b"\x93NUMPY\x02\x00\x10",                                            # a version 2 header cut short
])
def test_a_malformed_npy_member_is_an_input_error(tmp_path, member):
    import zipfile

    p = tmp_path / "bad.npz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("poses.npy", member)
        z.writestr("trans.npy", b"")
    with pytest.raises(InputError, match=r"bad\.npz: key 'poses' is corrupt"):
        load_amass(p)
