"""A scene run from Python is the command line's run, bit for bit: the same history, the same
summary, and with `out` the same files."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

import dimdem
from conftest import SHEAR, SMALL


def csv_columns(path):
    """history.csv as {column: list of values}, floats parsed exactly (the file holds the
    shortest text that reads back to each double)."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    cols = {}
    for c, name in enumerate(header):
        values = [r[c] for r in rows]
        cols[name] = values if name == "kind" else [float(v) for v in values]
    return cols


def without_wall(summary: dict) -> dict:
    s = dict(summary)
    s.pop("wall_s")
    return s


def same_bits(a: np.ndarray, b) -> bool:
    """Equal as doubles, NaN equal to NaN, -0 different from +0."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and a.view(np.uint64).tolist() == b.view(np.uint64).tolist()


@pytest.mark.parametrize("scene_file", [SMALL, SHEAR], ids=["triaxial", "simple-shear-flip"])
def test_run_matches_the_command_line(tmp_path, cli, scene_file):
    cli("run", scene_file, "--out", tmp_path / "cli", "--quiet", "--vtk-every", 500)
    res = dimdem.run(dimdem.Scene.load(scene_file), out=tmp_path / "py", vtk_every=500)
    assert res.status == "ok"
    cli_files = sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*") if p.is_file())
    py_files = sorted(p.relative_to(tmp_path / "py") for p in (tmp_path / "py").rglob("*") if p.is_file())
    assert cli_files == py_files
    assert len(cli_files) > 5
    for rel in cli_files:
        a, b = (tmp_path / "cli" / rel).read_bytes(), (tmp_path / "py" / rel).read_bytes()
        if rel.name == "summary.json":
            assert without_wall(json.loads(a)) == without_wall(json.loads(b))
        elif rel.suffix == ".svg":
            continue  # the charts hold nothing but the history, compared below
        else:
            assert a == b, f"{rel} differs"
    # the in-memory result is what the files hold, value for value
    cols = csv_columns(tmp_path / "cli" / "history.csv")
    assert list(res.history) == list(cols) == list(dimdem.COLUMNS)
    for name, values in cols.items():
        if name == "kind":
            assert res.history[name].tolist() == values
        else:
            assert same_bits(res.history[name], values), name
    assert without_wall(res.summary) == without_wall(json.loads((tmp_path / "cli" / "summary.json").read_text()))
    packing = np.loadtxt(tmp_path / "cli" / "final_packing.csv", delimiter=",", skiprows=2, ndmin=2)
    assert packing.shape[0] == res.summary["inputs"]["dimensionless"]["count"]
    assert np.array_equal(packing[:, :3], res.final_packing["position"])
    assert np.array_equal(packing[:, 3], res.final_packing["radius"])


def test_a_run_without_out_writes_nothing_and_returns_the_same(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = dimdem.run(str(SMALL))
    assert res.out is None and list(tmp_path.iterdir()) == []
    cli("run", SMALL, "--out", tmp_path / "cli", "--quiet")
    cols = csv_columns(tmp_path / "cli" / "history.csv")
    for name in ("step", "p", "q_over_p", "eps_a", "phi", "z"):
        assert same_bits(res.history[name], cols[name]), name
    assert res.history["p"].dtype == np.float64
    # the history's arrays are the run's own vectors, handed over without a copy
    assert not res.history["p"].flags["OWNDATA"]


def test_a_scene_from_its_dict_runs_the_same_bits():
    scene = dimdem.Scene.load(SMALL)
    again = dimdem.Scene.from_dict(scene.to_dict(), dir=scene.dir)
    a, b = dimdem.run(scene), dimdem.run(again)
    for name in ("p", "q_over_p", "eps_v"):
        assert same_bits(a.history[name], b.history[name])


def test_replace_changes_what_it_names_and_nothing_else():
    scene = dimdem.Scene.load(SMALL)
    faster = scene.replace({"stage": [{"kind": "isotropic", "stress": 1e-4, "strain_rate": 2e-3, "ufr_below": 0.05}],
                            "numerics": {"output_every": 10}})
    d = faster.to_dict()
    assert d["numerics"] == {**scene.to_dict()["numerics"], "output_every": 10}
    assert len(d["stage"]) == 1 and d["particles"] == scene.to_dict()["particles"]
    res = dimdem.run(faster)
    assert set(res.history["kind"]) == {"isotropic"}
    assert np.all(np.diff(res.history["step"]) == 10)


def test_scenes_and_results_pickle():
    scene = dimdem.Scene.load(SMALL)
    assert pickle.loads(pickle.dumps(scene)) == scene
    res = dimdem.run(scene.replace({"stage": [{"kind": "isotropic", "stress": 1e-4, "strain_rate": 2e-3,
                                                "ufr_below": 0.05}]}))
    back = pickle.loads(pickle.dumps(res))
    assert back.summary == res.summary and same_bits(back.history["p"], res.history["p"])


def test_a_failed_run_raises_with_its_history(tmp_path, cli):
    # a stage budget too small to reach the isotropic target: status "budget", exit code 1
    text = SMALL.read_text().replace('ufr_below = 0.05', 'ufr_below = 0.05\nmax_steps = 700', 1)
    path = tmp_path / "budget.toml"
    path.write_text(text)
    done = cli("run", path, "--out", tmp_path / "cli", "--quiet", check=False)
    assert done.returncode == 1
    with pytest.raises(dimdem.RunError) as caught:
        dimdem.run(dimdem.Scene.load(path))
    e = caught.value
    assert e.status == "budget" and e.exit_code == 1 and not isinstance(e, ValueError)
    assert str(e) in done.stderr
    assert e.result is not None and e.result.status == "budget"
    cols = csv_columns(tmp_path / "cli" / "history.csv")
    assert len(cols["step"]) == len(e.result.history["step"]) > 5
    assert same_bits(e.result.history["p"], cols["p"])
    assert without_wall(e.result.summary) == without_wall(json.loads((tmp_path / "cli" / "summary.json").read_text()))


def test_the_calculator_returns_the_keys_of_units_json(cli):
    args = dict(density=2500.0, youngs=7e10, r_min=5e-4, strain_rate=0.1, stress=1e5, xi=0.1, strain=0.2,
                r_max=1e-3)
    flags = []
    for k, v in args.items():
        flags += [f"--{k.replace('_', '-')}", repr(v)]
    want = json.loads(cli("units", *flags, "--json").stdout)
    got = dimdem.units(**args)
    assert got == want
    assert math.isclose(got["t0_s"], 2 * 5e-4 * math.sqrt(2500 / 7e10), rel_tol=4e-16)
