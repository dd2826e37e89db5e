"""An argument reaches the bindings by one of two routes: a C-ordered float64 array is read in
place, anything else (lists, ints, float32, strided or Fortran-ordered views, byte-swapped or
0-d arrays) is converted by ``numpy.asarray`` first. Both must give the same numbers, the same
results and the same refusals with the same messages; and every result is a fresh float64
array of its own shape."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import osmc

PANDA = osmc.SpatialChain.from_urdf(Path(__file__).resolve().parents[3] / "models" / "urdf" / "panda.urdf", tip="panda_hand_tcp")
PLANAR = osmc.PlanarChain([0.5, 0.3, 0.2])
Q = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5])
QD = np.array([0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2])
QDD = np.full(7, 0.1)


def routes(v: np.ndarray) -> dict[str, object]:
    """The same vector as every kind of argument: the first is read in place, the rest converted."""
    wide = np.zeros(2 * v.size)
    wide[::2] = v
    swapped = v.astype(v.dtype.newbyteorder())
    read_only = v.copy()
    read_only.flags.writeable = False
    return {
        "float64": v.copy(),
        "read-only float64": read_only,
        "list": v.tolist(),
        "tuple": tuple(v.tolist()),
        "float32": v.astype(np.float32),
        "strided view": wide[::2],
        "byte-swapped": swapped,
        "subclass": v.copy().view(np.ma.MaskedArray),
    }


def exact32(v: np.ndarray) -> np.ndarray:
    """`v` rounded to float32 and back: what float32 and the other routes agree on exactly."""
    return v.astype(np.float32).astype(np.float64)


@pytest.mark.parametrize("call", ["mass_matrix", "gravity_torques", "inverse_dynamics", "jacobian", "coriolis_matrix"])
def test_every_route_gives_the_same_result(call):
    q, qd, qdd = exact32(Q), exact32(QD), exact32(QDD)
    args = {"mass_matrix": (q,), "gravity_torques": (q,), "inverse_dynamics": (q, qd, qdd), "jacobian": (q,), "coriolis_matrix": (q, qd)}[call]
    want = getattr(PANDA, call)(*args)
    variants = [routes(a) for a in args]
    for name in variants[0]:
        got = getattr(PANDA, call)(*[v[name] for v in variants])
        assert got.shape == want.shape and got.dtype == np.float64, name
        np.testing.assert_array_equal(got, want, err_msg=name)


def test_integers_and_fortran_order():
    np.testing.assert_array_equal(PLANAR.mass_matrix(np.array([1, 0, -1])), PLANAR.mass_matrix([1.0, 0.0, -1.0]))
    q2 = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    np.testing.assert_array_equal(PLANAR.mass_matrices(np.asfortranarray(q2)), PLANAR.mass_matrices(q2))
    np.testing.assert_array_equal(PLANAR.mass_matrices(q2[:, :]), PLANAR.mass_matrices(q2.tolist()))


def test_results_are_new_c_ordered_arrays():
    a, b = PANDA.mass_matrix(Q), PANDA.mass_matrix(Q)
    assert a.shape == (7, 7) and a.flags.c_contiguous and a.flags.writeable
    assert not np.shares_memory(a, b)
    np.testing.assert_array_equal(a, a.T)
    # Row-major: the Jacobian's rows are the pose rows, not its columns.
    j = PANDA.jacobian(Q, "xyz")
    assert j.shape == (3, 7) and j.flags.c_contiguous
    np.testing.assert_array_equal(j, PANDA.jacobian(Q, "pose")[:3])
    a[0, 0] = 1e9  # a result is the caller's to change
    assert PANDA.mass_matrix(Q)[0, 0] != 1e9


def message(call) -> str:
    with pytest.raises(osmc.OsmcValueError) as info:
        call()
    return str(info.value)


@pytest.mark.parametrize(
    "bad, pattern",
    [
        (np.array([0.0, np.nan, 0.0]), r"q\[1\] is not finite \(NaN\)"),
        (np.array([0.0, 0.0, np.inf]), r"q\[2\] is not finite \(inf\)"),
        (np.array([0.0, 0.0, -np.inf]), r"q\[2\] is not finite \(-inf\)"),
        (np.array([np.nan, 0.0]), r"q\[0\] is not finite \(NaN\)"),
        (np.zeros(2), r"q: expected shape \(3,\), got \(2,\)"),
        (np.zeros((3, 1)), r"q: expected shape \(3,\), got \(3, 1\)"),
        (np.zeros((1, 3)), r"q: expected shape \(3,\), got \(1, 3\)"),
        (np.array(0.0), r"q: expected shape \(3,\), got \(\)"),
        (np.zeros(0), r"q: expected shape \(3,\), got \(0,\)"),
    ],
)
def test_refusals_are_the_same_on_every_route(bad, pattern):
    want = message(lambda: PLANAR.forward_kinematics(bad))
    assert want == message(lambda: PLANAR.forward_kinematics(bad.tolist())), "list"
    if bad.ndim:
        wide = np.zeros(bad.shape[:-1] + (2 * bad.shape[-1],))
        wide[..., ::2] = bad
        assert want == message(lambda: PLANAR.forward_kinematics(wide[..., ::2])), "strided view"
    assert want == message(lambda: PLANAR.forward_kinematics(bad.astype(np.float32))), "float32"
    assert re.search(pattern, want), want


def test_nan_in_a_float64_matrix_names_its_index():
    q = np.zeros((2, 3))
    q[1, 2] = np.nan
    assert message(lambda: PLANAR.mass_matrices(q)) == "Q[1, 2] is not finite (NaN)"
    assert message(lambda: PLANAR.mass_matrices(q.tolist())) == "Q[1, 2] is not finite (NaN)"


@pytest.mark.parametrize(
    "bad, pattern",
    [
        (np.array([True, False, True]), r"q: expected real numbers \(float or int\), got dtype bool"),
        (np.zeros(3, complex), r"q: expected real numbers, got a complex array"),
        (np.zeros(3, object), r"q: expected real numbers \(float or int\), got dtype object"),
        (np.array(["a", "b", "c"]), r"q: expected real numbers \(float or int\), got dtype <U1"),
    ],
)
def test_other_dtypes_are_still_refused(bad, pattern):
    assert pytest.raises(osmc.OsmcValueError, PLANAR.forward_kinematics, bad).match(pattern)


def test_controller_step_on_every_route():
    ctl = osmc.Controller("projected_osmc", PANDA, osmc.Coordinates.analytic("swivel", PANDA), task="pose", stiffness=100.0)
    pos = np.append(PANDA.task_vector(exact32(Q), "pose"), 0.1)
    tau, log = ctl.step(exact32(Q), exact32(QD), pos)
    for name, (q, qd) in zip(routes(exact32(Q)), zip(routes(exact32(Q)).values(), routes(exact32(QD)).values())):
        t, lg = ctl.step(q, qd, pos.tolist())
        np.testing.assert_array_equal(t, tau, err_msg=name)
        assert lg.keys() == log.keys()
        for k in log:
            np.testing.assert_array_equal(lg[k], log[k], err_msg=f"{name}: {k}")
    bad = exact32(QD)
    bad[4] = np.nan
    assert message(lambda: ctl.step(exact32(Q), bad, pos)) == "qd[4] is not finite (NaN)"
    assert message(lambda: ctl.step(exact32(Q), bad.tolist(), pos)) == "qd[4] is not finite (NaN)"
    assert message(lambda: ctl.step(exact32(Q), QD, pos[:6])) == "pos: expected shape (7,), got (6,)"


def test_controller_log_is_fresh_every_step():
    ctl = osmc.Controller("projected_osmc", PANDA, osmc.Coordinates.analytic("swivel", PANDA), task="pose", stiffness=100.0)
    pos = np.append(PANDA.task_vector(Q, "pose"), 0.1)
    (t1, l1), (t2, l2) = ctl.step(Q, QD, pos), ctl.step(Q, QD, pos)
    assert l1 is not l2 and not np.shares_memory(t1, t2)
    assert all(not np.shares_memory(l1[k], l2[k]) for k in l1 if isinstance(l1[k], np.ndarray))
    assert all(isinstance(k, str) for k in l1) and list(l1) == list(l2)
