"""Small plotting and checking helpers for the notebooks, so that notebook cells stay about the idea.

The paper's figures live in :mod:`hkrl_edu.plotting`; this module holds what the equation sections
of ``notebooks/*.ipynb`` need besides them: a curve plot, stacked time traces, a heat map of a
function of two variables, the autocorrelation check of the coloured noise, a central finite
difference and a GIF viewer.  Everything draws with matplotlib (Agg backend when there is no display)
and returns the figure or axes, so a notebook may add to it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

# pyplot as hkrl_edu.plotting sets it up (the one place that picks Agg when there is no display)
from hkrl_edu.plotting import plt

__all__ = [
    "autocorrelation",
    "curves",
    "field",
    "finite_difference",
    "gif",
    "noise_check",
    "occupancy_map",
    "traces",
]


def _axes(ax, figsize=(5.5, 3.5)):
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def curves(x, ys: Mapping[str, np.ndarray], *, xlabel: str = "", ylabel: str = "",
           title: str = "", ax=None, styles: Mapping[str, str] | None = None, logy: bool = False,
           legend: str = "outside"):
    """Plot several curves y(x) with a legend; ``ys`` maps a label to an array of x's shape.

    ``styles`` maps a label to a matplotlib format string (``"k--"``).  ``legend="outside"`` (the
    default) puts the legend to the right of the axes, where it hides no data; any other value is a
    matplotlib ``loc`` inside them.  Returns the axes.
    """
    ax = _axes(ax)
    styles = styles or {}
    for label, y in ys.items():
        ax.plot(x, np.asarray(y), styles.get(label, "-"), label=label, lw=1.4)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if ys:
        _legend(ax, legend)
    return ax


def _legend(ax, where: str = "outside", **kw):
    """A legend to the right of the axes (``"outside"``), or inside at matplotlib's ``loc``."""
    if where == "outside":
        return ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                         borderaxespad=0.0, **kw)
    return ax.legend(fontsize=8, loc=where, **kw)


def traces(t, series: Mapping[str, np.ndarray], *, xlabel: str = "time (s)", title: str = "",
           height: float = 1.7, labels: Mapping[str, list] | None = None,
           refs: Mapping[str, Mapping[str, float]] | None = None,
           yscale: Mapping[str, str] | None = None):
    """One panel per entry of ``series`` (name -> array (T,) or (T, k)), sharing the time axis.

    ``labels`` optionally names the k columns of a 2-D entry.  ``refs`` maps a panel name to
    reference levels {label: y}, drawn as dashed horizontal lines with a legend entry; ``yscale``
    maps a panel name to a matplotlib scale (``"symlog"`` uses a linear range of +-10 around 0).
    Legends sit outside the panels, on the right, so they hide no data.  Returns the figure.
    """
    refs, yscale = refs or {}, yscale or {}
    fig, axes = plt.subplots(len(series), 1, figsize=(8, height * len(series)), sharex=True,
                             squeeze=False)
    for ax, (name, y) in zip(axes[:, 0], series.items()):
        y = np.asarray(y)
        cols = y.reshape(len(y), -1)
        names = (labels or {}).get(name)
        for k in range(cols.shape[1]):
            ax.plot(t, cols[:, k], lw=1.0, label=None if names is None else names[k])
        for (ref, level), style in zip(refs.get(name, {}).items(), ("k--", "k:", "k-.")):
            ax.axhline(level, color=style[0], ls=style[1:], lw=0.9, label=ref)
        scale = yscale.get(name)
        if scale == "symlog":
            ax.set_yscale("symlog", linthresh=10.0)
        elif scale:
            ax.set_yscale(scale)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        if names is not None or refs.get(name):
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    axes[-1, 0].set_xlabel(xlabel)
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def field(f: Callable[[np.ndarray, np.ndarray], np.ndarray], xlim, ylim, *, n: int = 121,
          xlabel: str = "", ylabel: str = "", title: str = "", ax=None, cmap: str = "RdBu_r",
          points=None, clabel: str = "", points_label: str = "NGnet centres"):
    """Heat map of ``f(X, Y)`` on an ``n x n`` grid over ``xlim x ylim``; returns the axes.

    ``f`` receives two arrays of shape (n, n) and returns one of that shape; ``clabel`` labels the
    colour bar (what f is, with its unit).  ``points`` (an (N, 2) array) are drawn on top, e.g. the
    NGnet centres, and named ``points_label`` in a legend outside the axes.
    """
    ax = _axes(ax, (5.5, 4.2))
    X, Y = np.meshgrid(np.linspace(*xlim, n), np.linspace(*ylim, n))
    Z = np.asarray(f(X, Y))
    lim = np.nanmax(np.abs(Z)) or 1.0
    im = ax.pcolormesh(X, Y, Z, cmap=cmap, shading="auto",
                       vmin=-lim if cmap == "RdBu_r" else None, vmax=lim if cmap == "RdBu_r" else None)
    plt.colorbar(im, ax=ax, label=clabel)
    if points is not None:
        pts = np.asarray(points)
        ax.plot(pts[:, 0], pts[:, 1], "k.", ms=2, label=points_label)
        ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.08), borderaxespad=0.0,
                  markerscale=3)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    return ax


def autocorrelation(x, max_lag: int) -> np.ndarray:
    """Sample autocorrelation E[x_t x_{t+k}] / E[x_t^2] for k = 0..max_lag (x: (T,) or (T, N)).

    Columns of a 2-D ``x`` are independent realisations; the estimate averages over them.
    """
    x = np.asarray(x, dtype=float)
    x = x.reshape(len(x), -1)
    var = np.mean(x * x)
    return np.array([np.mean(x[: len(x) - k] * x[k:]) / var for k in range(max_lag + 1)])


def noise_check(samples, dt: float, tau_n: float, max_lag: int = 30, show: int = 250):
    """Coloured noise: a sample path and its autocorrelation against exp(-k dt / tau_n).

    ``samples`` is (T,) or (T, N).  Returns ``(figure, autocorrelation)``.
    """
    samples = np.asarray(samples)
    acf = autocorrelation(samples, max_lag)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.3))
    path = samples.reshape(len(samples), -1)[:show, 0]
    a1.plot(np.arange(len(path)) * dt, path, lw=1.0)
    a1.set_xlabel("time (s)")
    a1.set_ylabel("n_t")
    a1.set_title("one sample path")
    a1.grid(alpha=0.3)
    lags = np.arange(max_lag + 1) * dt
    a2.plot(lags, acf, "o", ms=3, label="measured")
    a2.plot(lags, np.exp(-lags / tau_n), "k-", lw=1, label=r"$e^{-k\,\Delta t/\tau_n}$")
    a2.set_xlabel("lag (s)")
    a2.set_ylabel("autocorrelation")
    a2.set_title("autocorrelation")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    return fig, acf


def finite_difference(f: Callable[[np.ndarray], np.ndarray], x, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``f`` at ``x``: shape ``f(x).shape + x.shape``.

    ``(f(x + h e_j) - f(x - h e_j)) / (2 h)`` for every entry j of ``x``; error O(h^2).
    """
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(f(x))
    out = np.empty(f0.shape + x.shape)
    for j in np.ndindex(x.shape):
        e = np.zeros_like(x)
        e[j] = h
        out[(...,) + j] = (np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2.0 * h)
    return out


def occupancy_map(counts, n_grid: int = 15, *, grid=None, axis_names=None, title: str = "",
                  xlabel: str = "angle (rad)", ylabel: str = "angular velocity (rad/s)"):
    """Heat maps of visited NGnet cells, one per joint axis: ``counts`` (axes, n_grid * n_grid).

    Cell ``i * n_grid + j`` is angle bin i, velocity bin j (the experiments' occupancy counts).
    With ``grid`` (the :class:`~hkrl_edu.ngnet.Grid` of the counts, e.g. ``Grid.hexapod(limits)``)
    the axes are in the grid's units, rad and rad/s; without it in bin numbers.  One colour bar, on
    a logarithmic scale shared by all panels, gives the visits per cell; cells never visited are
    grey.  Returns the figure.
    """
    import matplotlib.colors as mcolors

    c = np.asarray(counts, dtype=float)
    k = c.shape[0]
    cols = min(6, k)
    rows = int(np.ceil(k / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.0 * cols + 1.2, 2.0 * rows + 0.6),
                             squeeze=False, sharex=grid is None, sharey=grid is None)
    norm = mcolors.LogNorm(vmin=1.0, vmax=max(1.0, float(c.max())))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")  # never visited: grey
    im = None
    for a in range(rows * cols):
        ax = axes[a // cols, a % cols]
        if a >= k:
            ax.axis("off")
            continue
        img = np.ma.masked_less(c[a].reshape(n_grid, n_grid).T, 1.0)  # x: angle, y: velocity
        if grid is not None:
            # centres (*axes, n_grid) per dimension: this panel's row, or the only one
            ang, vel = (np.asarray(cd, dtype=float).reshape(-1, n_grid) for cd in grid.centres[:2])
            ang, vel = ang[a if len(ang) > 1 else 0], vel[a if len(vel) > 1 else 0]
            da, dv = ang[1] - ang[0], vel[1] - vel[0]
            extent = (ang[0] - da / 2, ang[-1] + da / 2, vel[0] - dv / 2, vel[-1] + dv / 2)
        else:
            extent = (-0.5, n_grid - 0.5, -0.5, n_grid - 0.5)
        im = ax.imshow(img, origin="lower", cmap=cmap, norm=norm, extent=extent, aspect="auto",
                       interpolation="nearest")
        ax.tick_params(labelsize=6)
        if axis_names is not None:
            ax.set_title(axis_names[a], fontsize=8)
        if a // cols == rows - 1 or a + cols >= k:
            ax.set_xlabel(xlabel if grid is not None else "angle bin", fontsize=7)
        if a % cols == 0:
            ax.set_ylabel(ylabel if grid is not None else "velocity bin", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.9, 1))
    cax = fig.add_axes((0.92, 0.15, 0.015, 0.7))
    fig.colorbar(im, cax=cax, label="visits per cell (log scale; grey: none)")
    return fig


def gif(path):
    """Display a GIF file in a notebook (``IPython.display.Image``)."""
    from IPython.display import Image

    return Image(filename=str(Path(path)))
