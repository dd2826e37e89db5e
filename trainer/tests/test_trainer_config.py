"""Config: typed TOML + overrides; unknown keys and wrong types refused naming the key."""

import dataclasses
import os
import re
from pathlib import Path

import pytest

from osmc_trainer.config import ConfigError, TrainConfig, parse_override

from conftest import run_cli

GOOD = """
name = "tiny"
urdf = "models/urdf/planar3.urdf"
task = "x"
metric = "inverse_mass"
hidden = [8, 4]
epochs = 2
"""


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_reads_and_overrides_typed(tmp_path):
    cfg = TrainConfig.load(_write(tmp_path, GOOD), ["epochs=3", "lr=3e-4", "hidden=[16, 8, 4]", "task=xy", "normalise=false", "lr_final=1e-5"])
    assert cfg.epochs == 3 and isinstance(cfg.epochs, int)
    assert cfg.lr == 3e-4 and cfg.hidden == [16, 8, 4] and cfg.task == "xy" and cfg.normalise is False
    assert cfg.lr_final == 1e-5
    assert TrainConfig.load(_write(tmp_path, GOOD + "lr_final = 1e-5\n"), ["lr_final=none"]).lr_final is None
    assert TrainConfig.load(_write(tmp_path, GOOD + "q_min = [-3]\n")).q_min == [-3.0]  # int -> float


def test_round_trip_through_saved_toml(tmp_path):
    cfg = TrainConfig.load(_write(tmp_path, GOOD), ["region_min=[-0.2]", "region_max=[0.7]"])
    cfg.save(tmp_path / "saved.toml")
    assert TrainConfig.load(tmp_path / "saved.toml") == cfg


@pytest.mark.parametrize(
    "text,key",
    [
        (GOOD + "epoch = 3\n", "epoch"),  # unknown (typo)
        (GOOD + "learning_rate = 0.1\n", "learning_rate"),
    ],
)
def test_unknown_key_refused(tmp_path, text, key):
    with pytest.raises(ConfigError, match=f"unknown key '{key}'"):
        TrainConfig.load(_write(tmp_path, text))


@pytest.mark.parametrize(
    "override,key",
    [
        ("epochs=1.5", "epochs"),
        ("epochs=true", "epochs"),
        ("hidden=[8, 'a']", "hidden"),
        ("hidden=8", "hidden"),
        ("normalise=yes", "normalise"),
        ("lr=fast", "lr"),
        ("task=3", "task"),
        ("seed=-1", "seed"),
        ("metric=euclid", "metric"),
        ("task=xz", "task"),
        ("task=xx", "task"),
        ("hidden=[]", "hidden"),
        ("region_min=[0.1]", "region_max"),
        ("epochs=0", "epochs"),
        ("lr=-1", "lr"),
        ("device='gpu'", "device"),
        ("compile='yes'", "compile"),
        ("compile=true", "compile"),
    ],
)
def test_wrong_type_or_value_refused_naming_key(tmp_path, override, key):
    with pytest.raises(ConfigError, match=f"'{key}'"):
        TrainConfig.load(_write(tmp_path, GOOD), [override])


def test_override_syntax():
    assert parse_override("a=1") == ("a", 1)
    assert parse_override("a = [1, 2]") == ("a", [1, 2])
    assert parse_override("task=xy") == ("task", "xy")
    with pytest.raises(ConfigError, match="key=value"):
        parse_override("novalue")


def test_bounds_broadcast_and_checked():
    cfg = TrainConfig(q_min=[-1.0], q_max=[1.0, 2.0, 3.0])
    assert cfg.bounds(3) == [(-1.0, 1.0), (-1.0, 2.0), (-1.0, 3.0)]
    with pytest.raises(ConfigError, match="'q_max'"):
        TrainConfig(q_min=[-1.0], q_max=[1.0, 2.0]).bounds(3)


def test_cli_bad_config_exit_code_2_names_key(tmp_path):
    p = _write(tmp_path, GOOD + "hiddne = [3]\n")
    res = run_cli("train", str(p), "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    assert "hiddne" in res.stderr
    res = run_cli("train", str(_write(tmp_path, GOOD)), "--set", "epochs=abc", "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    assert "'epochs'" in res.stderr


def test_threads_default_to_the_physical_cores(tmp_path):
    from osmc_trainer.config import physical_cores

    # A fake sysfs: CPUs 0/2 and 1/3 are hyper-thread siblings of two cores, CPU 4 has no topology file.
    for cpu, siblings in {0: "0,2", 1: "1,3", 2: "0,2", 3: "1,3"}.items():
        d = tmp_path / f"cpu{cpu}" / "topology"
        d.mkdir(parents=True)
        (d / "thread_siblings_list").write_text(siblings + "\n")
    assert physical_cores({0, 1, 2, 3}, tmp_path) == 2
    assert physical_cores({0, 2}, tmp_path) == 1  # affinity to one core's two threads
    assert physical_cores({0, 1, 2, 3, 4}, tmp_path) == 3  # no topology: the CPU counts as a core
    assert physical_cores(set(), tmp_path) == 1
    # The default config takes this machine's count (of the CPUs the process may use).
    assert TrainConfig().threads == physical_cores() >= 1
    assert physical_cores() <= len(os.sched_getaffinity(0))
    # The speed run measures the shipped default: its config sets no thread count.
    speed = Path(__file__).resolve().parents[1] / "configs" / "speed_4dof_xy_hyper.toml"
    assert TrainConfig.load(speed).threads == physical_cores()


def test_the_readme_config_table_names_every_key():
    """trainer/README.md's table of config keys names every field of TrainConfig, and nothing else."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    table = readme.split("| key | meaning |", 1)[1].split("\n\n", 1)[0]
    named = {k for row in table.splitlines()[2:] for k in re.findall(r"`([a-z_0-9]+)`", row.split("|")[1])}
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    assert fields - named == set(), f"config keys missing from trainer/README.md: {sorted(fields - named)}"
    assert named - fields == set(), f"README names keys TrainConfig does not have: {sorted(named - fields)}"


def test_a_path_in_a_config_is_relative_to_the_config_and_one_given_with_set_to_the_working_directory(tmp_path):
    (tmp_path / "robots").mkdir()
    (tmp_path / "configs").mkdir()
    p = tmp_path / "configs" / "c.toml"
    p.write_text(GOOD.replace('"models/urdf/planar3.urdf"', '"../robots/r.urdf"'))
    assert Path(TrainConfig.load(p).urdf) == tmp_path / "robots" / "r.urdf"
    assert TrainConfig.load(p, ["urdf=models/urdf/planar2.urdf"]).urdf == "models/urdf/planar2.urdf"
    shipped = TrainConfig.load(Path(__file__).resolve().parents[1] / "configs" / "m1_2dof_x_identity.toml")
    assert Path(shipped.urdf).resolve() == (Path(__file__).resolve().parents[2] / "models" / "urdf" / "planar2.urdf")
