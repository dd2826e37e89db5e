"""End-to-end: the `osmc` binary writes MCAP logs that the Python `mcap` reader opens, with a
schema on every channel and JSON messages carrying the fields of docs/logs.md; osmc.plot
draws them. Needs no trained model (the naive-augmentation scenario) and no osmc wheel
(plot.py is loaded from its file)."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from osmc_paths import osmc_binary

ROOT = Path(__file__).resolve().parents[1]
PLOT_PY = ROOT / "crates" / "osmc-py" / "python" / "osmc" / "plot.py"

STATE_FIELDS = {
    "timestamp": dict, "t": float, "q": list, "qd": list, "tau": list, "tau_ext": list,
    "x": list, "x_d": list, "x_set": list, "xi": list, "xi_d": list, "xi_set": list,
    "xdd_err": list, "xdd_curv": list, "xdd_cc": list, "energy": dict, "sigma_min": float,
}
SCHEMAS = {
    "/state": "osmc.State",
    "/arm": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
    "/status": "osmc.Status",
}


def load_plot():
    spec = importlib.util.spec_from_file_location("osmc_plot_under_test", PLOT_PY)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def naive_log(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("logs") / "naive.mcap"
    scenario = ROOT / "scenarios" / "e_naive_joint_subset_3dof.toml"
    res = subprocess.run(
        [str(osmc_binary()), "simulate", str(scenario), "--out", str(out), "--duration", "2.0", "--json"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)
    assert report["status"] == "ok"
    return out


def test_every_channel_has_a_schema_and_every_message_parses(naive_log: Path):
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    with naive_log.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None, f"{channel.topic} has no schema"
            assert schema.encoding == "jsonschema"
            assert channel.message_encoding == "json"
            assert SCHEMAS[channel.topic] == schema.name
            json.loads(schema.data)  # the schema itself is valid JSON
            msg = json.loads(message.data)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/state":
                for key, typ in STATE_FIELDS.items():
                    assert isinstance(msg[key], typ), (key, msg[key])
                assert set(msg["energy"]) == {"kinetic", "potential", "total"}
                n, m = len(msg["q"]), len(msg["x"])
                assert (n, m, len(msg["xi"])) == (3, 1, 2)
                for key in ("qd", "tau", "tau_ext"):
                    assert len(msg[key]) == n
                for key in ("x_d", "x_set", "xdd_err", "xdd_curv", "xdd_cc"):
                    assert len(msg[key]) == m
                assert message.log_time == msg["timestamp"]["sec"] * 10**9 + msg["timestamp"]["nsec"]
            elif channel.topic == "/arm":
                ent = msg["entities"][0]
                assert ent["frame_id"] == "base"
                assert len(ent["lines"][0]["points"]) == 4  # base, 2 joints, tip
                assert len(ent["spheres"]) == 4
            elif channel.topic == "/status":
                assert msg["status"] == "ok"
                metrics = json.loads(msg["metrics_json"])
                assert metrics["phases"][1]["kind"] == "task_only"
    assert counts["/state"] == 201  # 2 s every 10 ms, both ends
    assert counts["/arm"] == counts["/state"]
    assert counts["/status"] == 1


def test_plot_panels_and_gif(naive_log: Path, tmp_path: Path):
    plot = load_plot()
    log = plot.read_log(naive_log)
    assert log["q"].shape == (201, 3) and log.t.shape == (201,)
    assert log.scenario["name"] == "e_naive_joint_subset_3dof"
    png, gif = tmp_path / "run.png", tmp_path / "run.gif"
    rc = plot.main([str(naive_log), "-o", str(png), "--gif", str(gif), "--fps", "10", "--speed", "1.0"])
    assert rc == 0
    assert png.stat().st_size > 10_000
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_plot_refuses_a_non_log(tmp_path: Path):
    plot = load_plot()
    bad = tmp_path / "not.mcap"
    bad.write_bytes(b"not an mcap file")
    assert plot.main([str(bad), "-o", str(tmp_path / "x.png")]) == 2


def test_divergent_run_leaves_a_readable_log(tmp_path: Path):
    from mcap.reader import make_reader

    text = (ROOT / "scenarios" / "e_naive_joint_subset_3dof.toml").read_text()
    text = text.replace("stiffness_x = 50.0", "stiffness_x = 1.0e8").replace("damping_ratio = 0.7", "damping_ratio = 0.0")
    sc = tmp_path / "diverge.toml"
    # Paths in a scenario are relative to its file: point the URDF back at the repository.
    sc.write_text(text.replace("../models/urdf/planar3.urdf", str(ROOT / "models" / "urdf" / "planar3.urdf")))
    out = tmp_path / "diverge.mcap"
    res = subprocess.run([str(osmc_binary()), "simulate", str(sc), "--out", str(out)], capture_output=True, text=True)
    assert res.returncode == 1, res.stderr
    assert "run failed at t =" in res.stderr
    with out.open("rb") as f:
        topics = [ch.topic for _s, ch, _m in make_reader(f).iter_messages()]
    assert "/state" in topics and topics[-1] == "/status"


# The spatial arm: base, 7 joint origins and the tool centre point.
PANDA_POINTS = 9
# The drawn tip is the logged tip position (both f64 from the same evaluation, via JSON).
TIP_TOL = 1e-12
# How far some drawn joint must move while ξ = q₃ jumps by 0.5 rad (m): ~0.05 m in 1.75 s.
ELBOW_MOTION = 0.02


@pytest.fixture(scope="module")
def panda_log(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("logs") / "panda.mcap"
    scenario = ROOT / "scenarios" / "g_panda_nullspace_elbow.toml"
    res = subprocess.run(
        [str(osmc_binary()), "run", str(scenario), "--out", str(out), "--duration", "1.75", "--json"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["status"] == "ok"
    return out


def test_spatial_arm_scene_is_three_dimensional(panda_log: Path):
    """The Panda's /arm drawing is a 3-D line strip through base, joint origins and tip, whose
    last point is the logged tip position, and it moves while ξ = q₃ jumps."""
    from mcap.reader import make_reader

    states, scenes = {}, {}
    with panda_log.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            msg = json.loads(message.data)
            if channel.topic == "/state":
                states[message.log_time] = msg
            elif channel.topic == "/arm":
                ent = msg["entities"][0]
                pts = [(p["x"], p["y"], p["z"]) for p in ent["lines"][0]["points"]]
                assert len(pts) == PANDA_POINTS and len(ent["spheres"]) == PANDA_POINTS
                sphere = ent["spheres"][-1]["pose"]["position"]
                assert (sphere["x"], sphere["y"], sphere["z"]) == pts[-1]
                scenes[message.log_time] = pts
    assert states.keys() == scenes.keys() and len(states) == 176  # 1.75 s every 10 ms
    for stamp, pts in scenes.items():
        st = states[stamp]
        assert len(st["q"]) == 7 and len(st["x"]) == 6 and len(st["xi"]) == 1
        assert max(abs(a - b) for a, b in zip(pts[-1], st["x"][:3])) < TIP_TOL
        assert pts[0] == (0.0, 0.0, 0.0)
    zs = [p[2] for pts in scenes.values() for p in pts]
    assert max(zs) > 0.5, "the arm stands up in z"
    first, last = scenes[min(scenes)], scenes[max(scenes)]
    moved = max(abs(a - b) for p, r in zip(first, last) for a, b in zip(p, r))
    assert moved > ELBOW_MOTION, f"the elbow moves: {moved} m"


def test_plot_draws_the_spatial_arm_in_3d(panda_log: Path, tmp_path: Path):
    plot = load_plot()
    log = plot.read_log(panda_log)
    assert log.arm_points[0].shape == (PANDA_POINTS, 3)
    png = tmp_path / "panda.png"
    rc = plot.main([str(panda_log), "-o", str(tmp_path / "panels.png"), "--arm3d", str(png), "--poses", "4"])
    assert rc == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_plot_writes_only_the_files_it_is_asked_for(panda_log: Path, tmp_path: Path, monkeypatch):
    """`--arm3d poses.png` alone writes that file and nothing else (no panels beside the log)."""
    plot = load_plot()
    work = tmp_path / "work"
    work.mkdir()
    log = work / "panda.mcap"
    log.write_bytes(panda_log.read_bytes())
    monkeypatch.chdir(work)
    assert plot.main(["panda.mcap", "--arm3d", "poses.png", "--poses", "2"]) == 0
    assert sorted(p.name for p in work.iterdir()) == ["panda.mcap", "poses.png"]


def test_the_sweep_prints_the_statistics_its_table_gives(tmp_path: Path):
    """`osmc sweep`'s median, p95 and max are what NumPy (and the sweep plot's label) give
    for the same table: one quantile definition (linear, NumPy's default)."""
    plot = load_plot()
    csv = tmp_path / "sweep.csv"
    r = subprocess.run([str(osmc_binary()), "sweep", str(ROOT / "scenarios" / "e_naive_joint_subset_3dof.toml"),
                        "--samples", "4", "--spread", "0.1", "--duration", "5.5", "--jobs", "1", "--out", str(csv)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    printed = re.search(r"median ([\d.e+-]+), p95 ([\d.e+-]+), max ([\d.e+-]+)", r.stdout)
    assert printed, r.stdout
    stats = plot.sweep_statistics(plot.read_sweep(csv))
    assert stats["runs"] == 4
    for name, text in zip(("median", "p95", "max"), printed.groups()):
        # Printed with four significant digits.
        assert float(text) == pytest.approx(stats[name], rel=1e-3), name


def test_a_log_records_the_version_the_gains_and_the_model_it_ran(tmp_path: Path):
    """The `scenario` metadata record names what reproduces the run: the simulator's version,
    every controller parameter at its value (given or default) and the model's SHA-256."""
    import hashlib
    import tomllib

    from mcap.reader import make_reader

    scenario = ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"
    out = tmp_path / "run.mcap"
    r = subprocess.run([str(osmc_binary()), "simulate", str(scenario), "--out", str(out), "--duration", "0.05"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    with open(out, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}["scenario"]
    import osmc

    assert meta["osmc_version"] == osmc.__version__
    spec = tomllib.loads(scenario.read_text())
    params = json.loads(meta["controller_parameters"])
    declared = {p["name"] for p in osmc.controller_parameters(spec["controller"]["kind"])}
    assert set(params) == declared
    for key, value in spec["controller"].items():
        if key in declared:
            got = params[key]
            assert got == value or got == [value] * len(got), (key, got, value)
    model = (scenario.parent / spec["coordinates"]["model"]).resolve()
    assert Path(meta["model"]).resolve() == model
    assert meta["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()


def test_the_xi_panel_is_drawn_relative_to_the_start(naive_log: Path):
    """ξ at offsets of tens would hide a jump of 0.3 on a shared axis: panel (b) draws ξ − ξ(0)."""
    plot = load_plot()
    log = plot.read_log(naive_log)
    fig = plot.plot_panels(log)
    lines = fig.axes[1].get_lines()
    r = log["xi"].shape[1]
    for k in range(r):
        y = lines[2 * k].get_ydata()
        assert y[0] == 0.0
        np.testing.assert_allclose(y, log["xi"][:, k] - log["xi"][0, k])
    import matplotlib.pyplot as plt

    plt.close(fig)
