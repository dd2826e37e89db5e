"""The figures README.md quotes for the shipped Panda scenarios come from the runs it names: each
is recomputed here from a run of that scenario and compared to the digits the README gives."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
#: Below this a run's hand deviation is round-off, quoted as a bound only.
ROUND_OFF_M_PER_RAD = 1e-10


def number(text: str) -> float:
    """'3.7·10⁻³' → 3.7e-3."""
    sup = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    m = re.fullmatch(r"([\d.]+)·10([⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)", text)
    assert m, text
    return float(m.group(1)) * 10.0 ** int(m.group(2).translate(sup))


def hand_deviation_per_rad(name: str) -> list[float]:
    """Per ξ-only phase of the scenario: the peak hand position deviation ‖p − p_set‖ over the
    logged samples of the phase, per radian of the phase's joint travel (m/rad)."""
    run = osmc.simulate(ROOT / "scenarios" / f"{name}.toml")
    assert run["failure"] is None, run["failure"]
    a = run["arrays"]
    t = a["t"][:, 0]
    dev = np.linalg.norm(a["x"][:, :3] - a["x_set"][:, :3], axis=1)
    out = []
    for ph in run["metrics"]["phases"]:
        if ph["kind"] == "self_only":
            inside = (t >= ph["start"]) & (t < ph["end"])  # at `end` the next set point applies
            out.append(float(dev[inside].max()) / ph["joint_travel"])
    assert len(out) == 2, f"{name}: expected the two elbow swings, got {len(out)} ξ-only phases"
    return out


def quoted(pattern: str) -> list[float]:
    m = re.search(pattern, README)
    assert m, f"README.md no longer says {pattern!r}"
    return [number(g) for g in m.groups()]


def agrees(value: float, quoted_value: float, text_digits: int = 2) -> bool:
    """The value rounds to what is quoted (two significant digits), with one unit of slack in the
    last digit for another machine's round-off in a 5000-step run."""
    scale = 10.0 ** (np.floor(np.log10(abs(quoted_value))) - (text_digits - 1))
    return abs(value - quoted_value) <= 1.0 * scale


@pytest.mark.parametrize("name,pattern", [
    ("g_panda_osmc_elbow", r"augmented impedance: peak hand deviation ([\d.]+·10[⁻\d⁰¹²³⁴⁵⁶⁷⁸⁹]+) and "
                           r"([\d.]+·10[⁻\d⁰¹²³⁴⁵⁶⁷⁸⁹]+) m per radian"),
    ("g_panda_nullspace_elbow", r"against the projector's ([\d.]+·10[⁻\d⁰¹²³⁴⁵⁶⁷⁸⁹]+) and "
                                r"([\d.]+·10[⁻\d⁰¹²³⁴⁵⁶⁷⁸⁹]+)\)"),
])
def test_the_panda_coupling_the_readme_quotes(name: str, pattern: str):
    got = hand_deviation_per_rad(name)
    want = quoted(pattern)
    assert all(agrees(g, w) for g, w in zip(got, want)), f"{name}: runs give {got} m/rad, README says {want}"


def test_the_feed_forward_panda_run_holds_the_hand_to_round_off():
    assert "below 10⁻¹⁰ m/rad" in README
    assert max(hand_deviation_per_rad("g_panda_feedforward_elbow")) < ROUND_OFF_M_PER_RAD


#: Figures at round-off level are quoted to one digit with ≈: they agree within this factor.
ROUND_OFF_FACTOR = 3.0


def hold_and_rest(name: str) -> tuple[float, float]:
    """The peak hand position deviation during the elbow swings (t < 3 s, before the pose jump)
    and |ξ − ξ_d| at the end of the run."""
    run = osmc.simulate(ROOT / "scenarios" / f"{name}.toml")
    assert run["failure"] is None, run["failure"]
    a = run["arrays"]
    swings = a["t"][:, 0] < 3.0
    held = float(np.linalg.norm(a["x"][swings, :3] - a["x_set"][swings, :3], axis=1).max())
    return held, float(np.abs(a["xi"][-1] - a["xi_set"][-1]).max())


def test_projected_osmc_holds_the_hand_and_brings_xi_to_rest_as_quoted():
    g = r"≈ ([\d.]+·10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)"
    held = quoted(rf"hold the hand to {g} m \(learned ξ\) and {g} m\s+\(swivel angle\)")
    rest = quoted(rf"ξ comes to rest at ξ_d: {g} and {g} from it")
    for k, name in enumerate(("g_panda_projected_elbow", "g_panda_swivel_elbow")):
        got = hold_and_rest(name)
        for value, want in zip(got, (held[k], rest[k])):
            assert want / ROUND_OFF_FACTOR <= value <= want * ROUND_OFF_FACTOR, (name, got, held, rest)
