"""taut.run / taut.merge / taut.load on a small study: load equals np.load
of the .npy fields with the manifest's axis values as coordinates; shards
merged equal an unsharded run; errors map to Python exceptions."""

import json
from pathlib import Path

import numpy as np
import pytest

import taut
from conftest import REPO

# A reduced studies/paper-fig3.toml: 2 networks × 25 θ × 17 τ, small chunks
# so that shards own several.
STUDY = """
title = "Fig. 3 (reduced, Python tests)"
networks = ["single-link-pulley", "single-link-tensegrity"]
metrics = ["s_inf", "s_ls"]
yield = 100.0
dtype = "f64"
chunk_points = 64

[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 25
unit = "deg"

[[axes]]
name = "tau"
bind = "tau.0"
range = [-40.0, 40.0]
steps = 17
unit = "Nm"

[[reduce]]
metric = "s_inf"
over = ["tau"]
ops = ["max", "feasible_fraction"]
"""


@pytest.fixture
def study(tmp_path):
    p = tmp_path / "fig3-small.toml"
    p.write_text(STUDY)
    return p


def npy_fields(out):
    m = json.loads((Path(out) / "manifest.json").read_text())
    return m, {f["name"]: np.load(Path(out) / f["file"]) for f in m["fields"]}


def test_load_equals_np_load_with_manifest_coordinates(study, tmp_path):
    out = tmp_path / "out"
    ds = taut.run(study, out, backend="cpu", progress=False)
    m, fields = npy_fields(out)
    assert set(ds.data_vars) == set(fields) == {"s_inf", "s_ls"}
    for name, arr in fields.items():
        assert ds[name].dims == tuple(next(f["axes"] for f in m["fields"] if f["name"] == name))
        assert np.array_equal(ds[name].values, arr, equal_nan=True)
    for ax in m["axes"]:
        want = ax.get("labels") or ax["values"]
        assert list(ds[ax["name"]].values) == want
        assert ds[ax["name"]].attrs["units"] == ax["unit"]
    assert ds.sizes == {"network": 2, "theta": 25, "tau": 17}
    assert ds.attrs["title"] == m["title"] and json.loads(ds.attrs["manifest"]) == m
    assert ds.attrs["points"] == 2 * 25 * 17
    # system 1 (pulleys, r = 0.1, f_y = 100): S∞ = |τ| / 10
    tau = ds["tau"].values
    assert np.allclose(ds["s_inf"].sel(network="single-link-pulley").values, np.abs(tau)[None, :] / 10, atol=1e-12)
    # the same values as taut.saturation on the network's own G(q)
    net = taut.network("single-link-tensegrity").with_yield(100.0)
    th = np.deg2rad(ds["theta"].values[7])
    G = net.coupling([th])
    s = taut.saturation(G, tau[:, None], 100.0)["s_inf"]
    assert np.allclose(ds["s_inf"].sel(network="single-link-tensegrity").values[7], s, atol=1e-12, equal_nan=True)
    # loaded again, as a dict
    d = taut.load(out, xarray=False)
    assert set(d) == {"data_vars", "coords", "dims", "units", "attrs"}
    for name, arr in fields.items():
        assert np.array_equal(d["data_vars"][name], arr, equal_nan=True)
    assert list(d["coords"]["theta"]) == m["axes"][1]["values"]
    assert d["units"]["tau"] == "Nm" and d["attrs"] == m
    mm = taut.load(out, mmap=True)
    assert np.array_equal(mm["s_ls"].values, fields["s_ls"], equal_nan=True)


def test_without_xarray_load_gives_a_dict(study, tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.setattr(taut, "_has_xarray", lambda: False)
    d = taut.run(study, out, backend="cpu", progress=False)
    assert isinstance(d, dict) and d["dims"]["s_inf"] == ("network", "theta", "tau")
    assert list(d["coords"]["network"]) == ["single-link-pulley", "single-link-tensegrity"]
    assert d["data_vars"]["s_inf"].shape == (2, 25, 17)


def test_shards_merged_equal_unsharded(study, tmp_path):
    whole = tmp_path / "whole"
    taut.run(study, whole, backend="cpu", progress=False)
    shards = [tmp_path / f"shard{k}" for k in (1, 2, 3)]
    for k, d in enumerate(shards, start=1):
        assert taut.run(study, d, backend="cpu", shard=f"{k}/3" if k < 3 else (3, 3), progress=False) is None
    with pytest.raises(FileNotFoundError, match="shard run"):
        taut.load(shards[0])
    merged = taut.merge(shards, tmp_path / "merged")
    _, want = npy_fields(whole)
    _, got = npy_fields(tmp_path / "merged")
    for name in want:
        assert (tmp_path / "merged" / f"{name}.npy").read_bytes() == (whole / f"{name}.npy").read_bytes()
        assert np.array_equal(merged[name].values, want[name], equal_nan=True)
        assert np.array_equal(got[name], want[name], equal_nan=True)


def test_run_errors(study, tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read study"):
        taut.run(tmp_path / "missing.toml", tmp_path / "o1", progress=False)
    bad = tmp_path / "bad.toml"
    bad.write_text(STUDY.replace('"s_ls"]', '"s_lss"]'))
    with pytest.raises(ValueError, match="s_lss"):
        taut.run(bad, tmp_path / "o2", progress=False)
    with pytest.raises(ValueError, match="backend"):
        taut.run(study, tmp_path / "o3", backend="tpu", progress=False)
    with pytest.raises(ValueError, match="shard"):
        taut.run(study, tmp_path / "o4", shard="4/3", progress=False)
    taut.run(study, tmp_path / "o5", backend="cpu", progress=False)
    with pytest.raises(taut.TautError, match="already holds a run of this study"):
        taut.run(study, tmp_path / "o5", backend="cpu", progress=False)
    again = taut.run(study, tmp_path / "o5", backend="cpu", progress=False, resume=True)
    assert again is not None and again.sizes == {"network": 2, "theta": 25, "tau": 17}
    with pytest.raises(ValueError, match="out must differ"):
        taut.merge([tmp_path / "o5"], tmp_path / "o5")
    with pytest.raises(FileNotFoundError, match="no manifest.json"):
        taut.load(tmp_path / "nothing")


def data_rows(path):
    """The header and rows of a ranking.csv without its comment lines."""
    return [l for l in Path(path).read_text().splitlines() if not l.startswith("#")]


def test_a_bounded_ranking_runs_the_same_pipeline_as_taut_run(tmp_path):
    # `taut.run` is `taut run` (one library job): a `[layouts]` study is
    # ranked by the bounded search, and publishes the exhaustive ranking's
    # top rows (tests/oracle holds the exhaustive one).
    out = tmp_path / "ranked"
    taut.run(REPO / "studies" / "codesign-two-link-layouts.toml", out, backend="cpu", progress=False)
    m = json.loads((out / "manifest.json").read_text())
    search = m["ranking"]["search"]
    assert search["layouts"] == 5005
    assert search["evaluations"] < search["exhaustive_evaluations"]
    want = data_rows(REPO / "tests" / "oracle" / "codesign-two-link-layouts" / "ranking.csv")
    got = data_rows(out / "ranking.csv")
    assert len(got) == 11
    assert got == want[:11]
