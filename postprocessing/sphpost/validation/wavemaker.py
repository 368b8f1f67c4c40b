"""Piston-wavemaker validation: the wave height at gauges 0.5-1 wavelengths from the paddle of
``cases/waveFlume`` against linear wavemaker theory (``sph-validate --biesel``).

Theory (linear, a piston of stroke ``S`` in water of depth ``h``, period ``T``):

* dispersion relation ``omega^2 = g k tanh(kh)``, ``omega = 2 pi / T``;
* Biesel (1951): ``H/S = 2 (cosh 2kh - 1) / (sinh 2kh + 2kh)`` (Dean & Dalrymple 1991, sec. 6.3);
* group velocity ``c_g = (omega/k) (1 + 2kh / sinh 2kh) / 2``.

Measurement, fixed before any run by ``cases/waveFlume/system/makeFlume.py`` (which writes the
run's ``system/waveParameters``): five gauges at 0.5, 0.625, 0.75, 0.875 and 1 wavelength from
the paddle's face at rest; each gauge's window starts one period after the ramped wave front
(moving at ``c_g``) has passed it, ``t_r + x/c_g + T``, and ends one period before the
reflection from the far wall could return, ``(2 L_f - x)/c_g - T``, or at endTime, in whole
periods. The height is the **first-harmonic height** ``H1 = 2 |a_1|``, ``a_1`` the amplitude at
``omega`` of a least-squares fit of ``eta(t) = c + a_1 cos + b_1 sin (omega t) + a_2 cos + b_2 sin
(2 omega t)`` over the window (the first-order wave that Biesel's theory predicts; the mean,
the bound second harmonic and the sampling noise do not enter it). The mean crest-to-trough
height over the window's whole periods, ``H_ct``, is reported beside it. The measured value of a
run is the mean of ``H1/S`` over the five gauges.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

G = 9.81


def wavenumber(omega: float, h: float, g: float = G) -> float:
    """``k`` solving ``omega^2 = g k tanh(k h)`` (Newton on ``kh``)."""
    if omega <= 0 or h <= 0:
        raise ValueError(f"omega and h must be positive, got {omega}, {h}")
    c = omega * omega * h / g
    x = max(c, math.sqrt(c))
    for _ in range(100):
        f = x * math.tanh(x) - c
        x -= f / (math.tanh(x) + x / math.cosh(x) ** 2)
    return x / h


def biesel_ratio(kh: float) -> float:
    """``H/S`` of a piston wavemaker, Biesel (1951)."""
    return 2.0 * (math.cosh(2 * kh) - 1.0) / (math.sinh(2 * kh) + 2 * kh)


def group_velocity(k: float, h: float, g: float = G) -> float:
    """``c_g`` of linear waves of wavenumber ``k`` in depth ``h``."""
    kh = k * h
    omega = math.sqrt(g * k * math.tanh(kh))
    return omega / k * 0.5 * (1.0 + 2 * kh / math.sinh(2 * kh))


def _window(t, eta, t0, t1):
    t = np.asarray(t, float)
    eta = np.asarray(eta, float)
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9) & np.isfinite(eta)
    if sel.sum() < 8:
        raise ValueError(f"fewer than 8 samples in the window {t0:g}-{t1:g} s "
                         f"(the gauge covers {t.min() if len(t) else 0:g}-"
                         f"{t.max() if len(t) else 0:g} s)")
    return t[sel], eta[sel]


def harmonic_height(t, eta, period: float, t0: float, t1: float) -> float:
    """``2 |a_1|``: twice the amplitude at ``omega = 2 pi/period`` of the least-squares fit of
    ``c + a_1 cos wt + b_1 sin wt + a_2 cos 2wt + b_2 sin 2wt`` to ``eta`` over ``[t0, t1]``."""
    ts, es = _window(t, eta, t0, t1)
    w = 2 * math.pi / period
    A = np.column_stack([np.ones_like(ts), np.cos(w * ts), np.sin(w * ts),
                         np.cos(2 * w * ts), np.sin(2 * w * ts)])
    coef, *_ = np.linalg.lstsq(A, es, rcond=None)
    return 2.0 * math.hypot(coef[1], coef[2])


def crest_trough_height(t, eta, period: float, t0: float, t1: float) -> float:
    """Mean over the whole periods of ``[t0, t1]`` of (max - min) of ``eta`` in each period."""
    ts, es = _window(t, eta, t0, t1)
    n = int(math.floor((t1 - t0) / period + 1e-9))
    if n < 1:
        raise ValueError(f"the window {t0:g}-{t1:g} s holds no whole period of {period:g} s")
    hs = []
    for i in range(n):
        a, b = t0 + i * period, t0 + (i + 1) * period
        m = (ts >= a - 1e-9) & (ts < b - 1e-9)
        if m.sum() < 4:
            raise ValueError(f"period {a:g}-{b:g} s has fewer than 4 samples")
        hs.append(es[m].max() - es[m].min())
    return float(np.mean(hs))


@dataclass
class Heights:
    """An ``interfaceHeight`` file: ``locations`` (P, 3), ``time`` (T,), ``hB`` and ``hL``
    (T, P)."""
    locations: np.ndarray
    time: np.ndarray
    hB: np.ndarray
    hL: np.ndarray


_LOC_RE = re.compile(r"#\s*Location\s+(\d+)\s*\(([^)]*)\)")


def read_heights(path: Path | str) -> Heights:
    """Reads ``postProcessing/<name>/<t0>/height.dat`` (``Time hB0 hL0 hB1 hL1 ...``)."""
    locs, rows = {}, []
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _LOC_RE.match(s)
            if m:
                locs[int(m.group(1))] = [float(v) for v in m.group(2).split()]
            continue
        rows.append([float(v) for v in s.split()])
    if not locs:
        raise ValueError(f"{path}: no '# Location k (x y z)' header lines")
    n = len(locs)
    data = np.array([r for r in rows if len(r) == 1 + 2 * n], float).reshape(-1, 1 + 2 * n)
    return Heights(np.array([locs[k] for k in range(n)]), data[:, 0], data[:, 1::2],
                   data[:, 2::2])


def read_parameters(path: Path | str) -> dict:
    """``system/waveParameters`` of makeFlume.py: ``key value`` lines and ``gaugeN k=v ...``."""
    out, gauges = {}, []
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        key, _, rest = s.partition(" ")
        if key.startswith("gauge"):
            gauges.append({k: float(v) for k, v in (w.split("=") for w in rest.split())})
        else:
            out[key] = float(rest)
    out["gauges"] = gauges
    return out


def biesel_rows(par: dict, heights: Heights) -> list[dict]:
    """One row per gauge of a run: the gauge, its window, ``H1``, ``H_ct``, their ratios to the
    stroke and the errors against Biesel's ``H/S`` (``eta = hL``; the locations lie on the
    still-water level)."""
    kh, T, S = par["kh"], par["T"], par["S"]
    pred = biesel_ratio(kh)
    rows = []
    for i, gg in enumerate(par["gauges"]):
        x = heights.locations[i][0]
        if abs(x - gg["x"]) > 1e-4:
            raise ValueError(f"gauge {i} lies at x = {x:g} m in height.dat but at "
                             f"{gg['x']:g} m in waveParameters")
        eta = heights.hL[:, i]
        h1 = harmonic_height(heights.time, eta, T, gg["t0"], gg["t1"])
        hct = crest_trough_height(heights.time, eta, T, gg["t0"], gg["t1"])
        rows.append(dict(kh=kh, gauge=i, fraction=gg["fraction"], x=x, t0=gg["t0"],
                         t1=gg["t1"], periods=int(gg["periods"]), H1=h1, Hct=hct,
                         H1_S=h1 / S, Hct_S=hct / S, biesel=pred,
                         err=h1 / S / pred - 1.0, err_ct=hct / S / pred - 1.0))
    return rows


def summarise(rows: list[dict]) -> dict:
    """The run's measured ``H/S``: the mean of the gauges' ``H1/S`` (and of ``H_ct/S``)."""
    m = float(np.mean([r["H1_S"] for r in rows]))
    mct = float(np.mean([r["Hct_S"] for r in rows]))
    pred = rows[0]["biesel"]
    return dict(kh=rows[0]["kh"], biesel=pred, H1_S=m, err=m / pred - 1.0, Hct_S=mct,
                err_ct=mct / pred - 1.0, worst=max(abs(r["err"]) for r in rows),
                gauges=len(rows))


def plot_biesel(path: Path, runs: list[tuple[dict, Heights, list[dict]]]) -> None:
    """``biesel.png``: H/S against kh (Biesel's curve, every gauge, the runs' means) and each
    run's gauge records with their windows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(runs)
    fig = plt.figure(figsize=(11, 2.6 * max(n, 2)), dpi=100)
    gs = fig.add_gridspec(max(n, 2), 2, width_ratios=[1, 1.6])
    ax = fig.add_subplot(gs[:, 0])
    kh = np.linspace(0.05, 3.0, 300)
    ax.plot(kh, [biesel_ratio(x) for x in kh], "k-", lw=1.2, label="Biesel (1951), linear")
    ax.fill_between(kh, [0.95 * biesel_ratio(x) for x in kh], [1.05 * biesel_ratio(x) for x in kh],
                    color="0.85", label="±5 %")
    for j, (par, _, rows) in enumerate(runs):
        s = summarise(rows)
        ax.plot([r["kh"] for r in rows], [r["H1_S"] for r in rows], ".", color="C0", ms=4,
                label="gauges, first harmonic" if j == 0 else None)
        ax.plot([r["kh"] for r in rows], [r["Hct_S"] for r in rows], "x", color="C1", ms=4,
                label="gauges, crest to trough" if j == 0 else None)
        ax.plot(s["kh"], s["H1_S"], "o", color="C3", ms=7, mfc="none", mew=1.5,
                label="mean of 5 gauges" if j == 0 else None)
    ax.set_xlabel("kh")
    ax.set_ylabel("H / S")
    ax.set_xlim(0, 3)
    ax.set_ylim(0, 2.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title("Piston wavemaker: wave height / stroke")
    for j, (par, h, rows) in enumerate(runs):
        a2 = fig.add_subplot(gs[j, 1])
        for r in rows[::2]:
            i = r["gauge"]
            a2.plot(h.time, h.hL[:, i] * 1000, lw=0.7, color=f"C{i}",
                    label=f"{r['fraction']:g} L")
            a2.axvspan(r["t0"], r["t1"], ymin=0.02 + 0.03 * i, ymax=0.05 + 0.03 * i,
                       color=f"C{i}", alpha=0.7)
        a2.axhline(500 * par["biesel"] * par["S"], color="k", lw=0.6, ls="--")
        a2.axhline(-500 * par["biesel"] * par["S"], color="k", lw=0.6, ls="--")
        a2.set_ylabel("η [mm]")
        a2.set_title(f"kh = {par['kh']:g}, T = {par['T']:.3f} s, S = {par['S'] * 1000:.1f} mm "
                     f"(dashed: ±H/2 of Biesel; bars: windows)", fontsize=9)
        a2.grid(alpha=0.3)
        a2.legend(fontsize=7, loc="upper left", ncol=3)
        if j == n - 1:
            a2.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
