"""Bad input of every kind raises the right exception class, naming the culprit."""

from __future__ import annotations

import numpy as np
import pytest

import osmc

ARM = osmc.PlanarChain([0.5, 0.3, 0.2])


def test_hierarchy():
    assert issubclass(osmc.OsmcValueError, osmc.OsmcError) and issubclass(osmc.OsmcValueError, ValueError)
    assert issubclass(osmc.OsmcFileError, osmc.OsmcError) and issubclass(osmc.OsmcFileError, OSError)
    assert issubclass(osmc.OsmcSamplingError, osmc.OsmcError)
    assert issubclass(osmc.OsmcNumericalError, osmc.OsmcError)
    assert osmc.OsmcError.__module__ == "osmc"


@pytest.mark.parametrize(
    "call, pattern",
    [
        (lambda: ARM.forward_kinematics([0.0, 0.0]), r"q: expected shape \(3,\), got \(2,\)"),
        (lambda: ARM.forward_kinematics(np.zeros((3, 1))), r"q: expected shape \(3,\), got \(3, 1\)"),
        (lambda: ARM.forward_kinematics(0.0), r"q: expected shape \(3,\), got \(\)"),
        (lambda: ARM.jacobian_dot([0, 0, 0], [0, 0]), r"qd: expected shape \(3,\), got \(2,\)"),
        (lambda: ARM.inverse_dynamics([0, 0, 0], [0, 0, 0], [0]), r"qdd: expected shape"),
        (lambda: ARM.forward_dynamics([0, 0, 0], [0, 0, 0], [[0, 0, 0]]), r"tau: expected shape \(3,\), got \(1, 3\)"),
        (lambda: ARM.forward_kinematics([0.0, np.nan, 0.0]), r"q\[1\] is not finite \(NaN\)"),
        (lambda: ARM.forward_kinematics([0.0, 0.0, np.inf]), r"q\[2\] is not finite \(inf\)"),
        (lambda: ARM.forward_kinematics(np.array([1j, 0, 0])), r"q: expected real numbers, got a complex array"),
        (lambda: ARM.forward_kinematics(["a", "b", "c"]), r"q: expected real numbers"),
        (lambda: ARM.forward_kinematics([True, False, True]), r"q: expected real numbers .* got dtype bool"),
        (lambda: ARM.forward_kinematics([[0.0], [0.0, 1.0]]), r"q: cannot be read as an array of numbers"),
        (lambda: ARM.forward_kinematics(None), r"q: expected real numbers"),
        (lambda: ARM.jacobian([0, 0, 0], "xz"), r"invalid task \"xz\""),
        (lambda: ARM.jacobian([0, 0, 0], ""), r"invalid task"),
        (lambda: ARM.jacobians(np.zeros((4, 2))), r"Q: expected shape \(K, 3\), got \(4, 2\)"),
        (lambda: ARM.jacobians(np.zeros(3)), r"Q: expected shape \(K, 3\), got \(3,\)"),
        (lambda: ARM.mass_matrices(np.array([[0, 0, 0], [0, np.nan, 0]])), r"Q\[1, 1\] is not finite"),
        (lambda: ARM.inverse_mass_matrices(np.zeros((2, 3), complex)), r"Q: expected real numbers"),
        (lambda: ARM.min_singular_values(np.zeros((2, 3)), "w"), r"invalid task"),
        (lambda: osmc.PlanarChain([0.5, -0.1]), r"lengths\[1\] = -0.1 is invalid: must be > 0"),
        (lambda: osmc.PlanarChain([]), r"between 1 and 16 joints, got 0"),
        (lambda: osmc.PlanarChain([0.1] * 17), r"got 17"),
        (lambda: osmc.PlanarChain([0.5, 0.5], [1.0]), r"masses: expected shape \(2,\)"),
        (lambda: osmc.PlanarChain([0.5, 0.5], [1.0, 0.0]), r"masses\[1\] = 0 is invalid"),
        (lambda: osmc.PlanarChain([0.5, 0.5], com=[0.1, 0.2]), r"com: expected shape \(2, 2\), got \(2,\)"),
        (lambda: osmc.PlanarChain([0.5, 0.5], com=[[0.1, np.nan], [0, 0]]), r"com\[0, 1\] is not finite"),
        (lambda: osmc.PlanarChain([0.5, 0.5], inertia=[0.1, -1.0]), r"inertia\[1\] = -1 is invalid"),
        (lambda: osmc.PlanarChain([0.5, 0.5], inertia=[0.1]), r"inertia: expected shape \(2,\)"),
        (lambda: osmc.PlanarChain([0.5], gravity=float("nan")), r"gravity is not finite"),
        (lambda: osmc.PlanarChain([[0.5, 0.5]]), r"lengths: expected shape \(n,\), got \(1, 2\)"),
        (lambda: ARM.sample_configurations(-1), r"count: expected a non-negative integer, got -1"),
        (lambda: ARM.sample_configurations(5, seed=-3), r"seed: expected a non-negative integer"),
        (lambda: ARM.sample_configurations(2**62), r"count\[0\] = .* is invalid: count × 3 joints does not fit in memory"),
        (lambda: ARM.sample_configurations(5, threshold=-0.1), r"threshold\[0\] = -0.1 is invalid"),
        (lambda: ARM.sample_configurations(5, threshold=float("inf")), r"threshold is not finite"),
        (lambda: ARM.sample_configurations(5, bounds=[[0, 1]] * 2), r"bounds: expected shape \(3, 2\), got \(2, 2\)"),
        (lambda: ARM.sample_configurations(5, bounds=[[0, 1], [1, 0], [0, 1]]), r"bounds\[1\] = 1 is invalid: lower end"),
        (lambda: ARM.sample_configurations(5, bounds=[[0, np.inf]] * 3), r"bounds\[0, 1\] is not finite"),
        (lambda: ARM.sample_configurations(5, "xy", region=[[0, 1]] * 3), r"region: expected shape \(2, 2\), got \(3, 2\)"),
        (lambda: ARM.sample_configurations(5, "xy", region=[[0, np.nan], [0, 1]]), r"region\[0, 1\] is not finite"),
    ],
)
def test_value_errors_name_the_culprit(call, pattern):
    with pytest.raises(osmc.OsmcValueError, match=pattern) as info:
        call()
    assert isinstance(info.value, ValueError) and isinstance(info.value, osmc.OsmcError)


def test_integers_are_converted():
    np.testing.assert_array_equal(ARM.forward_kinematics(np.array([0, 1, 2])), ARM.forward_kinematics([0.0, 1.0, 2.0]))
    np.testing.assert_array_equal(ARM.forward_kinematics(np.array([0, 1, 2], np.uint8)), ARM.forward_kinematics([0.0, 1.0, 2.0]))
    np.testing.assert_array_equal(ARM.forward_kinematics(np.array([0, 1, 2], np.float32)), ARM.forward_kinematics([0.0, 1.0, 2.0]))
    assert osmc.PlanarChain([1, 2], [3, 4], gravity=0).gravity == 0.0


def test_wrong_types_of_scalars_are_type_errors():
    with pytest.raises(TypeError):
        osmc.PlanarChain([1.0], gravity="strong")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        ARM.jacobian([0, 0, 0], 3)  # type: ignore[arg-type]


def test_file_errors_are_oserrors(tmp_path):
    with pytest.raises(osmc.OsmcFileError, match="missing.urdf") as info:
        osmc.PlanarChain.from_urdf(tmp_path / "missing.urdf")
    assert isinstance(info.value, OSError)
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(osmc.OsmcFileError, match="bad.urdf"):
        osmc.PlanarChain.from_urdf(str(bad))
    prismatic = tmp_path / "prismatic.urdf"
    prismatic.write_text(
        "<robot name='p'><link name='base'/><joint name='slide' type='prismatic'><parent link='base'/>"
        "<child link='l1'/><axis xyz='1 0 0'/><limit lower='0' upper='1' effort='1' velocity='1'/></joint>"
        "<link name='l1'><inertial><mass value='1'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' izz='1'/>"
        "</inertial></link></robot>"
    )
    with pytest.raises(osmc.OsmcFileError, match="slide"):
        osmc.PlanarChain.from_urdf(prismatic)
    with pytest.raises(osmc.OsmcValueError, match="gravity is not finite"):
        osmc.PlanarChain.from_urdf(prismatic, gravity=float("nan"))
