"""Batch FK and IK paths: serial, parallel and streamed outputs agree bit for bit; `out=` buffers are checked."""

import numba
import numpy as np
import pytest

from armtwin.errors import InputError
from armtwin.kinematics import faceplate, fk, ik_branches, kernels
from armtwin.kinematics.kernels import BLOCK, PARALLEL_MIN_POSES, Constants
from armtwin.kinematics.streaming import STREAM_MIN_BYTES

from conftest import random_joints

#: Not a multiple of the block, so that every path meets a partial last block.
N = 3 * BLOCK + 17


def misaligned(shape) -> np.ndarray:
    """A C-contiguous float array whose data start 8 bytes past a 64-byte line, so that streaming stores
    meet a ragged head and tail."""
    size = int(np.prod(shape))
    raw = np.empty(size + 16)
    skip = ((64 - raw.ctypes.data % 64) % 64) // 8 + 1
    return raw[skip:skip + size].reshape(shape)


def test_ik_branches_paths_agree(ic, rng):
    J = random_joints(ic, N, rng)
    T = fk(ic, J)
    const, ref = Constants.of(ic).array, np.ascontiguousarray(J)
    expected = np.empty((N, 8, 6)), np.empty((N, 8))
    kernels.ik_branches_range(const, T, ref, *expected, 0, N, False)
    for stream in (False, True):
        for threads in (2, 3):
            joints, reach = misaligned((N, 8, 6)), misaligned((N, 8))
            kernels.ik_branches_parallel(const, T, ref, joints, reach, stream, threads)
            assert np.array_equal(joints, expected[0]) and np.array_equal(reach, expected[1])
        joints, reach = misaligned((N, 8, 6)), misaligned((N, 8))
        kernels.ik_branches_range(const, T, ref, joints, reach, 0, N, stream)
        assert np.array_equal(joints, expected[0]) and np.array_equal(reach, expected[1])
    single = np.stack([ik_branches(ic, T[i], ref=J[i])[0] for i in range(N)])
    assert np.allclose(single, expected[0], atol=1e-12)


def test_faceplate_paths_agree(ic, rng):
    J = random_joints(ic, N, rng)
    const, eye = Constants.of(ic).array, np.eye(4)
    expected = np.empty((N, 4, 4))
    assert kernels.tcp_poses_range(const, J, eye, False, False, expected, 0, N, False)
    assert np.abs(expected - np.stack([fk(ic, j) for j in J])).max() < 1e-15
    for stream in (False, True):
        T = misaligned((N, 4, 4))
        assert kernels.tcp_poses_parallel(const, J, eye, False, False, T, stream, 2)
        assert np.array_equal(T, expected)
        T = misaligned((N, 4, 4))
        assert kernels.tcp_poses_range(const, J, eye, False, False, T, 0, N, stream)
        assert np.array_equal(T, expected)


def test_a_large_batch_runs_parallel_and_streamed(ic, rng):
    """At the sizes that take the parallel, streamed path, the public functions give the serial result."""
    n = max(PARALLEL_MIN_POSES, STREAM_MIN_BYTES // (8 * 48)) + 5
    J = random_joints(ic, n, rng)
    assert kernels.threads_for(n) == numba.get_num_threads() and kernels.stream_for(np.empty((n, 8, 6)))
    T = faceplate(ic, J)
    expected = np.empty((n, 4, 4))
    kernels.tcp_poses_range(Constants.of(ic).array, J, np.eye(4), False, False, expected, 0, n, False)
    assert np.array_equal(T, expected)
    joints, reach = ik_branches(ic, T, ref=J)
    out = np.empty((n, 8, 6)), np.empty((n, 8))
    assert ik_branches(ic, T, ref=J, out=out)[0] is out[0]
    assert np.array_equal(out[0], joints) and np.array_equal(out[1], reach)
    back = fk(ic, joints[:2000].reshape(-1, 6)) - np.repeat(T[:2000], 8, axis=0)
    assert np.abs(back[reach[:2000].ravel() <= 1e-9]).max() < 1e-9


def test_a_joint_that_is_not_finite_is_refused_in_any_block(ic, rng):
    for n in (N, PARALLEL_MIN_POSES + 1):
        J = random_joints(ic, n, rng)
        J[n - 2, 3] = np.inf
        with pytest.raises(InputError, match="NaN or infinity"):
            faceplate(ic, J)
        J[n - 2, 3], J[1, 0] = 0.0, np.nan
        with pytest.raises(InputError, match="NaN or infinity"):
            fk(ic, J)


def test_out_buffers_are_checked(ic, rng):
    T = fk(ic, random_joints(ic, 10, rng))
    with pytest.raises(InputError, match=r"\(joints, reach\).*\(10, 8, 6\) and \(10, 8\)"):
        ik_branches(ic, T, out=np.empty((10, 8, 6)))
    with pytest.raises(InputError, match="N = 10"):
        ik_branches(ic, T, out=(np.empty((10, 8, 6)), np.empty((9, 8))))
    with pytest.raises(InputError, match="C-contiguous"):
        ik_branches(ic, T, out=(np.empty((10, 8, 6)), np.empty((8, 10)).T))
    with pytest.raises(InputError, match="out must be"):
        faceplate(ic, np.zeros((10, 6)), out=np.empty((10, 4, 3)))
    frozen = np.empty((10, 4, 4))
    frozen.setflags(write=False)
    with pytest.raises(InputError, match="writeable"):
        faceplate(ic, np.zeros((10, 6)), out=frozen)


def test_single_fk_without_a_tool_composes_the_mount(ic, rng):
    import dataclasses

    from armtwin.spatial import rot_z, transform

    mounted = dataclasses.replace(ic, T_mount=transform(rot_z(0.3), [0.5, -0.2, 0.8]))
    J = random_joints(ic, 20, rng)
    frozen = J[3].copy()
    frozen.setflags(write=False)  # as the model's named poses are
    for model in (ic, mounted, ic):
        batch = fk(model, J)
        assert np.abs(np.stack([fk(model, j) for j in J]) - batch).max() < 1e-15
        assert np.abs(fk(model, frozen) - batch[3]).max() < 1e-15
    with pytest.raises(InputError, match="NaN"):
        fk(ic, [0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"\(6,\) or \(N, 6\)"):
        fk(ic, np.zeros(5))


def test_only_the_main_thread_fans_out(ic, rng):
    """A batch called from another thread runs serially there (and gives the same result)."""
    from concurrent.futures import ThreadPoolExecutor

    n = PARALLEL_MIN_POSES
    T = fk(ic, random_joints(ic, n, rng))
    with ThreadPoolExecutor(2) as pool:
        counts = list(pool.map(kernels.threads_for, [n, n]))
        results = list(pool.map(lambda _: ik_branches(ic, T)[0], range(2)))
    assert counts == [1, 1] and kernels.threads_for(n) == numba.get_num_threads()
    assert all(np.array_equal(r, ik_branches(ic, T)[0]) for r in results)
