import json

import numpy as np
import pytest

from maggen.scene import FieldEngine, Scene
from maggen_cli.main import main


def test_scene_build_and_show(tmp_path, capsys):
    out = tmp_path / "s.yaml"
    assert main(["scene", "--preset", "office", "--seed", "7", "--out", str(out)]) == 0
    assert Scene.load(out).seed == 7
    capsys.readouterr()
    assert main(["scene", "show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "0.2 m" in text and "1.0 m" in text and "median" in text
    assert main(["scene", "show", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [s["height"] for s in d["stats"]] == [0.2, 1.0]
    assert 0 < d["stats"][0]["median"] < 1


def test_field_command(tmp_path, capsys):
    sc = tmp_path / "s.yaml"
    main(["scene", "--preset", "home", "--seed", "1", "--out", str(sc)])
    P = np.random.default_rng(0).uniform(0, 3, (50, 3))
    np.save(tmp_path / "p.npy", P)
    assert main(["field", str(sc), "--points", str(tmp_path / "p.npy"), "--out", str(tmp_path / "B.npy")]) == 0
    B = np.load(tmp_path / "B.npy")
    np.testing.assert_array_equal(B, FieldEngine(Scene.load(sc)).B(P))


@pytest.mark.parametrize("points, msg", [
    (np.zeros((5, 2)), "expected (N, 3)"),
    (np.array([[0.0, np.nan, 1.0]]), "NaN"),
])
def test_field_command_bad_points(tmp_path, capsys, points, msg):
    sc = tmp_path / "s.yaml"
    main(["scene", "--preset", "clean", "--seed", "1", "--out", str(sc)])
    np.save(tmp_path / "p.npy", points)
    capsys.readouterr()
    assert main(["field", str(sc), "--points", str(tmp_path / "p.npy"), "--out", str(tmp_path / "B.npy")]) == 1
    err = capsys.readouterr().err.strip()
    assert msg in err and "p.npy" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "B.npy").exists()


def test_unknown_preset_and_bad_scene(tmp_path, capsys):
    assert main(["scene", "--preset", "nope", "--out", str(tmp_path / "x.yaml")]) == 1
    err = capsys.readouterr().err
    assert "known presets" in err and "office" in err
    assert not (tmp_path / "x.yaml").exists()
    bad = tmp_path / "bad.yaml"
    bad.write_text("maggen_scene: 1\nroom: {size: [1, 2, x]}\nearth: {}\nwalkable: {}\n")
    assert main(["scene", "show", str(bad)]) == 1
    err = capsys.readouterr().err.strip()
    assert "bad.yaml" in err and "room.size[2]" in err and len(err.splitlines()) == 1


def test_fieldmap_topdown_cli(tmp_path, capsys):
    sc = tmp_path / "s.yaml"
    main(["scene", "--preset", "office", "--seed", "2", "--out", str(sc)])
    out = tmp_path / "top.png"
    assert main(["fieldmap", str(sc), "--out", str(out), "--topdown", "--height", "0.2", "--resolution", "0.1"]) == 0
    assert out.stat().st_size > 10_000


def test_bench_field_smoke():
    from maggen.bench.field import run

    r = run(n_points=1500, repeat=1)
    for key in ("with_floor_grid", "objects_only"):
        x = r[key]
        assert x["objects"] == 20 and x["points"] == 1500
        assert x["max_rel_error"] < 1e-3 and x["ratio"] > 0
    assert r["with_floor_grid"]["elementary_sources"] > 100


def test_bench_field_job_smoke(capsys):
    assert main(["bench", "field", "--job", "--motions", "1", "--repeat", "1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["frames"] > 100 and set(r["us_per_frame"]) == {"scene", "engine", "field", "imu", "scene_yaml",
                                                            "walkable"}
    assert r["total_us_per_frame"] == sum(r["us_per_frame"].values()) > 0


def test_preset_stats_cli(capsys):
    assert main(["scene", "--preset", "home", "--stats", "--seeds", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["seeds"] == [0, 1] and [h["height"] for h in r["heights"]] == [0.2, 1.0]
    lo, hi = r["heights"][0]["median_range"]
    assert lo <= r["heights"][0]["median"] <= hi
