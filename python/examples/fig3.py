"""Fig. 3 of Aldrich, Skelton & Kreutz-Delgado (ACC 2003) with matplotlib.

Runs ``studies/paper-fig3.toml`` (the single-link benchmark: percent
saturation over geometry θ and torque τ) with ``taut.run`` unless the result
directory already holds it, reads it back with ``taut.load`` and draws the
paper's three panels:

  (a) system 1 (pulleys) S∞   (b) system 2 (tensegrity) S∞   (c) system 2 S₂

with level curves at 20, 60 and 100 %. Headless (matplotlib's Agg backend)::

    pip install ./python matplotlib xarray
    python python/examples/fig3.py --out out-fig3 --png fig3-matplotlib.png

Works without xarray too (``taut.load`` then returns a dict of arrays).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import taut  # noqa: E402

HERE = Path(__file__).resolve().parent
STUDY = HERE.parent.parent / "studies" / "paper-fig3.toml"

PANELS = [
    ("s_inf", "single-link-pulley", "(a) system 1 (pulleys): $S_\\infty$"),
    ("s_inf", "single-link-tensegrity", "(b) system 2 (tensegrity): $S_\\infty$"),
    ("s_ls", "single-link-tensegrity", "(c) system 2 (tensegrity): $S_2$"),
]
LEVELS = [20, 60, 100]
STYLES = [":", "--", "-"]


def fields(result):
    """``(theta, tau, units, get)`` of a ``taut.load`` result, Dataset or dict;
    ``get(metric, network)`` is the (theta, tau) array in percent."""
    if isinstance(result, dict):
        coords, units = result["coords"], result["units"]
        nets = list(coords["network"])

        def get(metric, net):
            dims = result["dims"][metric]
            a = np.take(result["data_vars"][metric], nets.index(net), axis=dims.index("network"))
            rest = [d for d in dims if d != "network"]
            return 100.0 * np.asarray(a, dtype=float).transpose(rest.index("theta"), rest.index("tau"))

        return coords["theta"], coords["tau"], units, get

    ds = result

    def get(metric, net):
        return 100.0 * ds[metric].sel(network=net).transpose("theta", "tau").values.astype(float)

    units = {name: ds[name].attrs.get("units", "") for name in ("theta", "tau")}
    return ds["theta"].values, ds["tau"].values, units, get


def draw(result, png: Path) -> Path:
    theta, tau, units, get = fields(result)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharey=True, constrained_layout=True)
    norm = matplotlib.colors.Normalize(vmin=0, vmax=200)
    mesh = None
    for ax, (metric, net, label) in zip(axes, PANELS):
        z = get(metric, net)  # (theta, tau), NaN = infeasible
        mesh = ax.pcolormesh(theta, tau, z.T, shading="auto", cmap="viridis", norm=norm, rasterized=True)
        # a white halo under each curve; 20 / 60 / 100 % dotted, dashed, solid
        ax.contour(theta, tau, z.T, levels=LEVELS, colors="white", linewidths=3.0)
        cs = ax.contour(theta, tau, z.T, levels=LEVELS, colors="black", linewidths=1.3, linestyles=STYLES)
        for t in ax.clabel(cs, fmt="%d %%", fontsize=8):
            t.set_bbox(dict(facecolor="white", edgecolor="none", pad=1.0))
        ax.set_title(label)
        ax.set_xlabel(f"θ ({units.get('theta', '')})")
        ax.set_xticks(np.arange(30, 151, 30))
    axes[0].set_ylabel(f"τ ({units.get('tau', '')})")
    fig.colorbar(mesh, ax=axes, label="percent saturation (%)", extend="max", shrink=0.9)
    fig.suptitle("Fig. 3: percent saturation of the single-link benchmark (taut)")
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main(argv=None) -> Path:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--study", type=Path, default=STUDY, help="the study file (default: studies/paper-fig3.toml)")
    p.add_argument("--out", type=Path, default=Path("out-fig3"), help="result directory (run into it unless it holds a result)")
    p.add_argument("--png", type=Path, default=None, help="the figure (default: OUT/fig3-matplotlib.png)")
    p.add_argument("--backend", default="auto", choices=["auto", "cpu", "gpu"])
    a = p.parse_args(argv)
    if (a.out / "manifest.json").is_file():
        result = taut.load(a.out)
    else:
        result = taut.run(a.study, a.out, backend=a.backend, progress=False)
    png = draw(result, a.png or a.out / "fig3-matplotlib.png")
    print(f"wrote {png}")
    return png


if __name__ == "__main__":
    main()
