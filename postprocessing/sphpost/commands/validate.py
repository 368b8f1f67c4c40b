"""Dam-break validation against Martin & Moyce (1952).

From the saved time folders (ascii lagrangian fields; the VTU series when
they are binary or missing) computes for every write time

* the surge-front position ``x_front``: the largest particle x with at least
  K (default 5) particles within one particle spacing behind it, which
  ignores isolated spray; plus half a spacing (the particle's extent, so a
  lattice column of width a gives Z = 1 at t = 0; ``--centres`` disables it),
* the residual column height at the left wall: the highest particle with
  ``x < x_wall + 2 spacing`` (plus half a spacing likewise),

normalised as Martin & Moyce (1952): ``Z = (x_front - x_wall)/a``,
``T = n t sqrt(g/a)`` with ``n^2 = H/a`` (``T = t sqrt(2g/a)`` for n^2 = 2),
``eta = h/H``, ``tau = t sqrt(g/a)``.  ``a``, ``H`` come from the fluid block
of ``system/geometryDict`` unless ``--a``/``--height`` are given.

Writes ``CASE/postProcessing/validation/front.csv`` and ``front.png``
(simulation line vs experiment markers) and, when
``postProcessing/probes/<t0>/p`` exists, ``probes_p.csv`` and
``probes.png``.  Prints RMS and max |Z_sim - Z_exp| over the experimental
points inside the simulated T range (simulation linearly interpolated at
the experimental T) and the number of points compared.  Exits 1 when there
is nothing to compare, or when ``--max-rms`` is exceeded.

Also prints the relative RMS of ``(Z_sim - Z_exp)/Z_exp`` (no time shift is fitted, here or
anywhere in the comparison) and writes ``front_compare.csv`` (``T_exp,Z_exp,Z_sim,dZ,dZ_rel``
at the compared experimental points); with ``CASE/validation/martin_moyce_1952_table6_height.csv``
the residual height against Martin & Moyce's: its relative RMS at the experiment's tau inside
the run, ``height_compare.csv``. ``--max-rel-rms`` and ``--max-height-rel-rms`` exit 1 when
exceeded.

``--hydrostatic`` switches to the hydrostatic-column check instead: from
``postProcessing/probes/<t0>/p`` the mean pressure of every probe over
``--window T0 T1`` (default 0.8 1.0 s) against ``rho |g| d``, ``d`` the depth
below the free surface (``--surface-y``, default the top of the first fluid
block; ``rho`` from ``constant/physicalProperties``).  Writes
``hydrostatic.csv`` and ``hydrostatic.png`` (pressure against depth, and the
probe histories) and prints the table; exits 1 when ``--max-error`` (a
fraction of the bottom pressure ``rho |g| H``) is exceeded.

``--lobovsky`` compares the wall pressures of ``cases/damBreakLobovsky`` with
Lobovsky et al. (2014), H = 300 mm, one run as one more repeat of the experiment: from
``postProcessing/probes/<t0>/p`` (sensors 1-4 in order) the pressure ``p/(rho g H)`` is
averaged over ``--filter`` (1 ms) and sampled at the experiment's instants (the rows of its
percentile table); per sensor it prints and writes to ``lobovsky.csv`` the share of the
instants of t* = t sqrt(g/H) in ``--tstar-window`` (2-5.5) at which it lies inside the
experiment's per-instant 2.5-97.5 % band (and above, below), its mean offset from the
per-instant median, the impact time (the first time the signal reaches p/(rho g H) = 0.1,
for the median and the run alike) and the first peak (t* <= 4) against the median's;
``lobovsky.png`` plots it. ``--reference`` defaults to the table in ``CASE/validation/``;
``--max-impact-error`` (a fraction) and ``--min-band-share`` (a fraction, at every sensor)
make it exit 1 when missed (issue 24's targets: 0.05 and 0.75). ``--require-peak-in-band``
(sensor 1's peak between the largest 2.5 % and 97.5 % values near the median's peak, a
bound made of percentile traces, not of single repeats' peaks) is kept for scripts.

``--biesel`` compares the wave heights of ``cases/waveFlume`` runs with linear piston-wavemaker
theory (Biesel 1951, :mod:`sphpost.validation.wavemaker`): CASE is one run (a case with
``system/waveParameters``) or a folder of runs (``Allrun-biesel``'s ``biesel/<solver>/kh*``);
from each run's ``postProcessing/gauges/<t0>/height.dat`` it prints and writes ``biesel.csv``
(every gauge) and ``biesel_summary.csv`` (every run) and plots ``biesel.png``;
``--max-biesel-error F`` exits 1 when a run's mean first-harmonic H/S misses Biesel's by more
than F.

``--ensemble RUN [RUN ...]`` compares an ensemble as well: each RUN is a case directory (a
realisation, e.g. the same case with another ``perturbation`` seed in
``system/geometryDict``); each run is printed as one repeat (``lobovsky_runs.csv``), and the
runs' per-instant median and 2.5-97.5 % percentiles (of the filtered, sampled runs) are
plotted over the experiment's; the table, ``--max-impact-error`` and
``--require-peak-in-band`` are the median's, ``--min-band-share`` tests the median over the
runs of each run's own share. Fix the ensemble's size before the runs.

Examples::

    sph-validate cases/damBreakMartinMoyce --max-rms 0.15
    sph-validate cases/hydrostaticColumn --hydrostatic --max-error 0.05
    sph-validate cases/damBreakLobovsky --lobovsky --max-impact-error 0.05 --min-band-share 0.75
    sph-validate cases/damBreakLobovsky --lobovsky --ensemble ensemble/seed*
    sph-validate cases/waveFlume/biesel/dfsph --biesel --max-biesel-error 0.05
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..readers import foam, lagrangian
from ..readers.case import Case, read_particles_vtu
from ..readers.probes import find_probe_file, read_probes
from ..validation.dam_break_front import (bulk_front, compare, plot_front, read_reference,
                                          read_table, relative_rms, residual_height,
                                          time_scale)
from ..validation.hydrostatic_pressure import hydrostatic_table, plot_hydrostatic
from ..validation.wall_pressure import (FILTER_S, T_WINDOW, ensemble_percentiles,
                                        experiment_sampled, lobovsky_table, plot_lobovsky,
                                        read_lobovsky)
from .arguments import ArgumentParser

REFERENCE = Path("validation") / "martin_moyce_1952_table2_front.csv"
HEIGHT_REFERENCE = Path("validation") / "martin_moyce_1952_table6_height.csv"


def load_positions(case: Case, source: str):
    """[(t, points)] from the time folders (ascii) or the VTU series."""
    if source in ("auto", "foam"):
        out = []
        try:
            for t, d in case.time_folders():
                pos = foam.field_file(d / "lagrangian" / "water" / "positions")
                if pos is None:
                    continue
                out.append((t, lagrangian.read_cloud_positions(pos)))
        except lagrangian.BinaryPositions:
            if source == "foam":
                raise
            out = []
        if out or source == "foam":
            return out, "time folders"
    frames = case.particle_frames()
    return [(f.time, read_particles_vtu(f.path)["points"]) for f in frames], "VTU series"


def main(argv=None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", type=Path, help="case directory")
    ap.add_argument("--source", choices=["auto", "foam", "vtk"], default="auto",
                    help="particle data: ascii time folders, VTU series, or auto (default)")
    ap.add_argument("--reference", type=Path, default=None,
                    help=f"experimental CSV (T,Z); default CASE/{REFERENCE} if it exists")
    ap.add_argument("--a", type=float, default=None, help="initial column width a [m]")
    ap.add_argument("--height", type=float, default=None, help="initial column height H [m]")
    ap.add_argument("--k", type=int, default=5,
                    help="particles needed within one spacing behind the front (default 5)")
    ap.add_argument("--spacing", type=float, default=None, help="particle spacing (default: sphDict)")
    ap.add_argument("--centres", action="store_true",
                    help="use particle centres (no half-spacing extent) for front and height")
    ap.add_argument("--max-rms", type=float, default=None,
                    help="exit 1 if the RMS front error exceeds this")
    ap.add_argument("--max-rel-rms", type=float, default=None, metavar="F",
                    help="exit 1 if the relative RMS of the front, (Z_sim - Z_exp)/Z_exp with no "
                         "time shift, exceeds F (issue 24's target: 0.10)")
    ap.add_argument("--max-height-rel-rms", type=float, default=None, metavar="F",
                    help="exit 1 if the relative RMS of the residual height against "
                         f"CASE/{HEIGHT_REFERENCE} exceeds F (issue 24's target: 0.05)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default CASE/postProcessing/validation)")
    hy = ap.add_argument_group("hydrostatic column (--hydrostatic)")
    hy.add_argument("--hydrostatic", action="store_true",
                    help="check the probe pressures against rho g d instead of the dam-break front")
    hy.add_argument("--window", nargs=2, type=float, default=[0.8, 1.0], metavar=("T0", "T1"),
                    help="averaging window [s] (default 0.8 1.0)")
    hy.add_argument("--rho", type=float, default=None,
                    help="density [kg/m^3] (default constant/physicalProperties rho, else 1000)")
    hy.add_argument("--surface-y", type=float, default=None,
                    help="free-surface height [m] (default the top of the first fluid block)")
    hy.add_argument("--max-error", type=float, default=None,
                    help="exit 1 if any |p - rho g d| exceeds this fraction of rho g H")
    lo = ap.add_argument_group("Lobovsky et al. 2014 wall pressures (--lobovsky)")
    lo.add_argument("--lobovsky", action="store_true",
                    help="compare the probes with Lobovsky et al. (2014), H = 300 mm")
    lo.add_argument("--max-impact-error", type=float, default=None,
                    help="exit 1 if any sensor's impact time is off by more than this fraction")
    lo.add_argument("--min-band-share", type=float, default=None, metavar="F",
                    help="exit 1 if at any sensor the share of the experiment's instants at "
                         "which the filtered pressure lies inside the per-instant 2.5-97.5 %% "
                         "band is below F (issue 24's target: 0.75)")
    lo.add_argument("--filter", type=float, default=FILTER_S, metavar="S",
                    help=f"moving-average width [s] applied to the simulated pressure before "
                         f"it is sampled at the experiment's instants (default {FILTER_S:g}; "
                         f"0: none)")
    lo.add_argument("--tstar-window", nargs=2, type=float, default=list(T_WINDOW),
                    metavar=("A", "B"),
                    help=f"t* window of the band share and mean offset (default "
                         f"{T_WINDOW[0]:g} {T_WINDOW[1]:g})")
    lo.add_argument("--require-peak-in-band", action="store_true",
                    help="exit 1 if sensor 1's first peak lies outside the largest values of "
                         "the 2.5 and 97.5 %% traces near the median's peak (not a spread of "
                         "single repeats' peaks: prefer --min-band-share)")
    lo.add_argument("--ensemble", nargs="+", type=Path, default=None, metavar="RUN",
                    help="case directories of an ensemble of runs: compare their per-instant "
                         "median and percentiles (CASE gives the reference and the output)")
    bi = ap.add_argument_group("piston wavemaker against Biesel (1951) (--biesel)")
    bi.add_argument("--biesel", action="store_true",
                    help="wave heights of cases/waveFlume runs against linear wavemaker theory: "
                         "CASE is one run or a folder of runs (Allrun-biesel's biesel/<solver>)")
    bi.add_argument("--max-biesel-error", type=float, default=None, metavar="F",
                    help="exit 1 if any run's mean first-harmonic H/S is off Biesel's by more "
                         "than the fraction F (issue 25's target: 0.05)")
    args = ap.parse_args(argv)
    if args.biesel:
        return biesel(args)
    if args.hydrostatic:
        return hydrostatic(args)
    if args.lobovsky:
        return lobovsky(args)

    try:
        case = Case(args.case)
        spacing = args.spacing or case.spacing
        g = float(np.linalg.norm(case.gravity))
        a, H, x_wall, y_floor = args.a, args.height, 0.0, 0.0
        try:
            geo = case.geometry
            if geo.fluid:
                col = geo.fluid[0]
                if len(geo.fluid) > 1:
                    print(f"note: {len(geo.fluid)} fluid blocks, using '{col.name}' for a and H")
                a = a or float(col.size[0])
                H = H or float(col.size[1])
                x_wall, y_floor = float(col.min[0]), float(col.min[1])
            else:
                x_wall, y_floor = float(geo.domain.min[0]), float(geo.domain.min[1])
        except (OSError, foam.FoamFormatError) as exc:
            if a is None or H is None:
                raise
            print(f"note: geometryDict unreadable ({exc}); wall at x=0, floor at y=0")
        if not a or not H:
            raise ValueError("initial column width/height unknown: give --a and --height")
        data, source = load_positions(case, args.source)
    except Exception as exc:  # noqa: BLE001
        print(f"validation: error: {exc}", file=sys.stderr)
        return 1
    if not data:
        print("validation: error: no particle data found", file=sys.stderr)
        return 1

    n2 = H / a
    if abs(n2 - 2.0) > 0.1:
        print(f"note: H/a = {n2:.3g}; the Martin & Moyce table used by default is for n^2 = 2")
    kT = time_scale(a, H, g)
    ext = 0.0 if args.centres else 0.5 * spacing
    t = np.array([d[0] for d in data])
    xf = np.array([bulk_front(p[:, 0], spacing, args.k) for _, p in data]) + ext
    hr = np.array([residual_height(p, x_wall, spacing) for _, p in data]) + ext - y_floor
    Z = (xf - x_wall) / a
    T = kT * t
    eta = hr / H
    tau = t * np.sqrt(g / a)

    out = args.out or case.path / "postProcessing" / "validation"
    out.mkdir(parents=True, exist_ok=True)
    header = "t,T,x_front,Z,height,eta,tau"
    with open(out / "front.csv", "w") as fh:
        fh.write(f"# sphwater dam-break front ({source}); a={a:g} H={H:g} g={g:g} "
                 f"spacing={spacing:g} K={args.k}\n{header}\n")
        np.savetxt(fh, np.c_[t, T, xf, Z, hr, eta, tau], delimiter=",", fmt="%.9g")
    print(f"{len(t)} times from the {source}; a = {a:g} m, H = {H:g} m, n^2 = {n2:.3g}, "
          f"g = {g:g} m/s^2, spacing = {spacing:g} m")
    print(f"wrote {out / 'front.csv'}")

    ref_path = args.reference or (case.path / REFERENCE)
    ref = None
    if ref_path.is_file():
        try:
            ref = read_reference(ref_path)
        except (OSError, ValueError) as exc:
            print(f"validation: error: {exc}", file=sys.stderr)
            return 1
    elif args.reference is not None:
        print(f"validation: error: reference {ref_path} not found", file=sys.stderr)
        return 1

    height_path = case.path / HEIGHT_REFERENCE
    height_ref = None
    if height_path.is_file():
        try:
            height_ref = read_table(height_path, "tau", "eta")
        except (OSError, ValueError) as exc:
            print(f"validation: error: {exc}", file=sys.stderr)
            return 1
    probes_summary = write_probes(case, out, kT, g, H)
    plot_front(out / "front.png", T, Z, tau, eta, ref, ref_path, a, H, height_ref)
    print(f"wrote {out / 'front.png'}")
    for line in probes_summary:
        print(line)

    if ref is None:
        print(f"validation: nothing to compare: no reference file ({ref_path})", file=sys.stderr)
        return 1
    rms, mx, n, _mask = compare(T, Z, *ref)
    if n == 0:
        print(f"validation: nothing to compare: no experimental point in the simulated range "
              f"T = {np.nanmin(T):.3g}..{np.nanmax(T):.3g} (reference {ref[0].min():.3g}.."
              f"{ref[0].max():.3g})", file=sys.stderr)
        return 1
    rel, _ = relative_rms(T, Z, *ref)
    print(f"front vs {ref_path.name} (no time shift): relative RMS (Z_sim - Z_exp)/Z_exp = "
          f"{100 * rel:.2f} %; RMS |Z_sim - Z_exp| = {rms:.4f}, max = {mx:.4f}, "
          f"points compared = {n} of {len(ref[0])}")
    good = np.isfinite(T) & np.isfinite(Z)
    order = np.argsort(T[good])
    Ts, Zs = T[good][order], Z[good][order]
    Te, Ze = ref[0][_mask], ref[1][_mask]
    Zi = np.interp(Te, Ts, Zs)
    with open(out / "front_compare.csv", "w") as fh:
        fh.write(f"# simulation interpolated at the experimental T ({ref_path.name}), no time "
                 f"shift; RMS {rms:.6g}, max {mx:.6g}, relative RMS {rel:.6g}, n {n}\n"
                 "T_exp,Z_exp,Z_sim,dZ,dZ_rel\n")
        np.savetxt(fh, np.c_[Te, Ze, Zi, Zi - Ze, (Zi - Ze) / Ze], delimiter=",", fmt="%.6g")
    print(f"wrote {out / 'front_compare.csv'}")
    status = 0
    h_rel = float("nan")
    if height_ref is not None:
        h_rel, h_n = relative_rms(tau, eta, *height_ref)
        ok = np.isfinite(tau) & np.isfinite(eta)
        inside = (height_ref[0] >= np.nanmin(tau[ok])) & (height_ref[0] <= np.nanmax(tau[ok]))
        te, he = height_ref[0][inside], height_ref[1][inside]
        order = np.argsort(tau[ok])
        hi = np.interp(te, tau[ok][order], eta[ok][order])
        with open(out / "height_compare.csv", "w") as fh:
            fh.write(f"# residual height interpolated at the experimental tau "
                     f"({height_path.name}); relative RMS {h_rel:.6g}, n {h_n}\n"
                     "tau_exp,eta_exp,eta_sim,deta_rel\n")
            np.savetxt(fh, np.c_[te, he, hi, (hi - he) / he], delimiter=",", fmt="%.6g")
        print(f"residual height vs {height_path.name}: relative RMS (eta_sim - eta_exp)/eta_exp "
              f"= {100 * h_rel:.2f} %, points compared = {h_n} of {len(height_ref[0])}")
        print(f"wrote {out / 'height_compare.csv'}")
    if args.max_rel_rms is not None and not rel <= args.max_rel_rms:
        print(f"FAIL: relative RMS {rel:.4f} exceeds --max-rel-rms {args.max_rel_rms:g}")
        status = 1
    if args.max_height_rel_rms is not None and not h_rel <= args.max_height_rel_rms:
        print(f"FAIL: residual height relative RMS {h_rel:.4f} exceeds --max-height-rel-rms "
              f"{args.max_height_rel_rms:g} (no table: {height_ref is None})")
        status = 1
    if args.max_rms is not None and rms > args.max_rms:
        print(f"FAIL: RMS {rms:.4f} exceeds --max-rms {args.max_rms:g}")
        return 1
    return status


def write_probes(case: Case, out: Path, kT: float, g: float, H: float) -> list[str]:
    path = find_probe_file(case.path, "p")
    if path is None:
        return ["no postProcessing/probes/<t0>/p: pressure probes skipped"]
    try:
        pr = read_probes(path)
    except (OSError, ValueError) as exc:
        return [f"warning: could not read {path}: {exc}"]
    if pr.values.ndim != 2 or not len(pr.time):
        return [f"warning: {path} has no scalar rows"]
    rho_g_H = 1000.0 * g * H
    np.savetxt(out / "probes_p.csv", np.c_[pr.time, pr.time * kT, pr.values], delimiter=",",
               header="t,T," + ",".join(f"p{i}" for i in range(pr.values.shape[1])),
               comments="", fmt="%.9g")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for i in range(pr.values.shape[1]):
        loc = pr.locations[i] if i < len(pr.locations) else [np.nan] * 3
        ax.plot(pr.time * kT, pr.values[:, i] / rho_g_H,
                label=f"probe {i} ({loc[0]:.3g}, {loc[1]:.3g}, {loc[2]:.3g})")
    ax.set_xlabel(r"$T = t\,\sqrt{H g}/a$")
    ax.set_ylabel(r"$p / (\rho_0 g H)$")
    ax.set_title("Pressure at probes")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "probes.png")
    plt.close(fig)
    lines = [f"wrote {out / 'probes_p.csv'} and {out / 'probes.png'} (from {path})"]
    for i in range(pr.values.shape[1]):
        col = pr.values[:, i]
        if np.all(np.isnan(col)):
            lines.append(f"probe {i}: outside the domain")
            continue
        j = int(np.nanargmax(col))
        lines.append(f"probe {i}: max p = {col[j]:.4g} Pa ({col[j] / rho_g_H:.3g} rho g H) "
                     f"at t = {pr.time[j]:.4g} s")
    return lines


def read_rho(case: Case) -> float | None:
    """``rho`` of ``constant/physicalProperties`` (dimensioned or plain), None if absent."""
    path = case.path / "constant" / "physicalProperties"
    if not path.is_file():
        return None
    return foam.scalar(foam.read_dict(path, case.path), "rho", str(path))


def hydrostatic(args) -> int:
    """``--hydrostatic``: mean probe pressure over the window against rho g d."""
    try:
        case = Case(args.case)
        g = float(np.linalg.norm(case.gravity))
        rho = args.rho or read_rho(case) or 1000.0
        surface_y, floor_y = args.surface_y, float(case.geometry.domain.min[1])
        if surface_y is None:
            if not case.geometry.fluid:
                raise ValueError("no fluid block in system/geometryDict: give --surface-y")
            surface_y = float(case.geometry.fluid[0].max[1])
            floor_y = float(case.geometry.fluid[0].min[1])
        path = find_probe_file(case.path, "p")
        if path is None:
            raise FileNotFoundError(f"no {case.path}/postProcessing/probes/<t0>/p")
        pr = read_probes(path)
        if pr.values.ndim != 2 or len(pr.locations) != pr.values.shape[1]:
            raise ValueError(f"{path}: expected scalar probes with '# Probe i (x y z)' lines")
        t0, t1 = args.window
        H = surface_y - floor_y
        rows = hydrostatic_table(pr.time, pr.values, pr.locations, surface_y, rho, g, t0, t1,
                                 floor_y=floor_y)
    except Exception as exc:  # noqa: BLE001
        print(f"validation: error: {exc}", file=sys.stderr)
        return 1
    out = args.out or case.path / "postProcessing" / "validation"
    out.mkdir(parents=True, exist_ok=True)
    cols = ["probe", "y", "depth", "p_mean", "p_std", "p_hydro", "rel_err", "err_bottom", "n"]
    with open(out / "hydrostatic.csv", "w") as fh:
        fh.write(f"# sphwater hydrostatic column from {path}; mean over {t0:g}..{t1:g} s; "
                 f"rho={rho:g} g={g:g} surface_y={surface_y:g}\n" + ",".join(cols) + "\n")
        for r in rows:
            fh.write(",".join(f"{r[c]:.9g}" if isinstance(r[c], float) else str(r[c]) for c in cols)
                     + "\n")
    plot_hydrostatic(out / "hydrostatic.png", pr, rows, rho, g, H, (t0, t1))
    p_bottom = rho * g * H
    print(f"hydrostatic column: {path} ({len(pr.time)} rows), mean over {t0:g}..{t1:g} s "
          f"({rows[0]['n']} rows), rho = {rho:g} kg/m^3, g = {g:g} m/s^2, free surface y = "
          f"{surface_y:g} m, rho g H = {p_bottom:.1f} Pa")
    print(f"{'probe':>5} {'y [m]':>7} {'d [m]':>7} {'p sim [Pa]':>11} {'std [Pa]':>9} "
          f"{'rho g d [Pa]':>12} {'err/rho g d':>11} {'err/rho g H':>11}")
    for r in rows:
        print(f"{r['probe']:>5} {r['y']:>7.3f} {r['depth']:>7.3f} {r['p_mean']:>11.1f} "
              f"{r['p_std']:>9.1f} {r['p_hydro']:>12.1f} {100 * r['rel_err']:>10.2f}% "
              f"{100 * r['err_bottom']:>10.2f}%")
    worst = max(abs(r["err_bottom"]) for r in rows)
    print(f"max |p - rho g d| / (rho g H) = {100 * worst:.2f} %")
    print(f"wrote {out / 'hydrostatic.csv'} and {out / 'hydrostatic.png'}")
    if not all(np.isfinite(r["p_mean"]) for r in rows):
        print("FAIL: a probe has no finite value in the window")
        return 1
    if args.max_error is not None and worst > args.max_error:
        print(f"FAIL: {worst:.4f} exceeds --max-error {args.max_error:g}")
        return 1
    return 0


def lobovsky(args) -> int:
    """``--lobovsky``: wall-pressure sensors against Lobovsky et al. (2014)."""
    try:
        case = Case(args.case)
        g = float(np.linalg.norm(case.gravity))
        rho = args.rho or read_rho(case) or 1000.0
        if not case.geometry.fluid:
            raise ValueError("no fluid block in system/geometryDict")
        col = case.geometry.fluid[0]
        H = args.height or float(col.size[1])
        ref_path = args.reference
        if ref_path is None:
            found = sorted((case.path / "validation").glob("lobovsky*.csv"))
            if not found:
                raise FileNotFoundError(f"no {case.path}/validation/lobovsky*.csv: give --reference")
            ref_path = found[0]
        ref = read_lobovsky(ref_path)
        width_star = args.filter * np.sqrt(g / H)
        window = tuple(args.tstar_window)

        def sensors(run: Path):
            path = find_probe_file(run, "p")
            if path is None:
                raise FileNotFoundError(f"no {run}/postProcessing/probes/<t0>/p")
            pr = read_probes(path)
            if pr.values.ndim != 2 or pr.values.shape[1] < 4:
                raise ValueError(f"{path}: expected 4 scalar probes (sensors 1-4), "
                                 f"found shape {pr.values.shape}")
            return (path, np.asarray(pr.time) * np.sqrt(g / H),
                    np.asarray(pr.values[:, :4], float) / (rho * g * H))

        band = None
        if args.ensemble:
            members = [sensors(Path(r)) for r in args.ensemble]
            # each run filtered and sampled as the experiment's table, then the per-instant
            # percentiles over the runs at the instants all of them cover
            sampled = [experiment_sampled(t, p, ref, width_star)[:2] for _, t, p in members]
            end = min(t[-1] for t, _ in sampled)
            start = max(t[0] for t, _ in sampled)
            t_star = ref["t_star"][(ref["t_star"] >= start) & (ref["t_star"] <= end)]
            band = ensemble_percentiles(sampled, t_star)
            p_star = band["p50"]
            member_rows = [lobovsky_table(t, p, ref, width_star, window) for _, t, p in members]
            rows = lobovsky_table(t_star, p_star, ref, 0.0, window)
            path = f"{len(members)} runs ({', '.join(str(r) for r in args.ensemble)}), median"
            plot_t, plot_p = t_star, p_star
        else:
            path, t_star, p_star = sensors(case.path)
            rows = lobovsky_table(t_star, p_star, ref, width_star, window)
            plot_t, plot_p = experiment_sampled(t_star, p_star, ref, width_star)[:2]
    except Exception as exc:  # noqa: BLE001
        print(f"validation: error: {exc}", file=sys.stderr)
        return 1
    out = args.out or case.path / "postProcessing" / "validation"
    out.mkdir(parents=True, exist_ok=True)
    cols = ["sensor", "t_impact_exp", "t_impact_sim", "impact_err", "t_peak_exp", "t_peak_sim",
            "peak_exp", "peak_sim", "band_lo", "band_hi", "in_band", "n_instants",
            "band_share", "share_above", "share_below", "mean_offset"]
    how = (f"the run averaged over {1e3 * args.filter:g} ms and sampled at the experiment's "
           f"instants; band share and mean offset over t* = {window[0]:g}-{window[1]:g}")
    with open(out / "lobovsky.csv", "w") as fh:
        fh.write(f"# sphwater vs Lobovsky et al. 2014 (H = {H:g} m) from {path}; reference "
                 f"{ref_path}; t* = t sqrt(g/H), p* = p/(rho g H); {how}\n"
                 + ",".join(cols) + "\n")
        for r in rows:
            fh.write(",".join(f"{r[c]:.6g}" if isinstance(r[c], float) else str(r[c])
                              for c in cols) + "\n")
    if band is not None:
        with open(out / "lobovsky_runs.csv", "w") as fh:
            fh.write(f"# each run of the ensemble as one repeat of the experiment; {how}\n"
                     "run,sensor,impact_err,peak_sim,band_share,mean_offset\n")
            for run, mr in zip(args.ensemble, member_rows):
                for r in mr:
                    fh.write(f"{run},{r['sensor']},{r['impact_err']:.6g},{r['peak_sim']:.6g},"
                             f"{r['band_share']:.6g},{r['mean_offset']:.6g}\n")
    plot_lobovsky(out / "lobovsky.png", plot_t, plot_p, ref, rows, band)
    print(f"Lobovsky et al. 2014, H = {H:g} m: {path} ({len(t_star)} rows), reference {ref_path}")
    print(f"like for like: {how}")
    if band is not None:
        print("each run as one repeat: impact-time error, filtered peak, share in band, mean "
              "offset (sensors 1-4):")
        for run, mr in zip(args.ensemble, member_rows):
            print(f"  {str(run):<24} " + "  ".join(
                f"{100 * r['impact_err']:+6.2f}% {r['peak_sim']:5.2f} "
                f"{100 * r['band_share']:3.0f}% {r['mean_offset']:+5.2f}" for r in mr))
        for k in range(4):
            shares = [mr[k]["band_share"] for mr in member_rows]
            print(f"  sensor {k + 1}: share in band over the {len(shares)} runs "
                  f"{100 * min(shares):.0f}-{100 * max(shares):.0f} % "
                  f"(median {100 * float(np.median(shares)):.0f} %)")
        print(f"the per-instant median of the {band['n']} runs (not one repeat: its band share "
              "is not comparable with a single run's):")
    print(f"{'sensor':>6} {'t*_imp exp':>10} {'t*_imp sim':>10} {'error':>8} "
          f"{'peak exp':>9} {'peak sim':>9} {'in band':>8} {'above':>6} {'below':>6} "
          f"{'offset':>7}")
    for r in rows:
        print(f"{r['sensor']:>6} {r['t_impact_exp']:>10.3f} {r['t_impact_sim']:>10.3f} "
              f"{100 * r['impact_err']:>7.2f}% {r['peak_exp']:>9.3f} {r['peak_sim']:>9.3f} "
              f"{100 * r['band_share']:>7.1f}% {100 * r['share_above']:>5.1f}% "
              f"{100 * r['share_below']:>5.1f}% {r['mean_offset']:>+7.3f}")
    print(f"(in band / above / below: shares of the {rows[0]['n_instants']} experimental "
          "instants inside, above and below its per-instant 2.5-97.5 % band; offset: mean of "
          "p - median, in rho g H)")
    print(f"wrote {out / 'lobovsky.csv'} and {out / 'lobovsky.png'}")
    status = 0
    if args.max_impact_error is not None:
        worst = max(abs(r["impact_err"]) for r in rows)
        if not worst <= args.max_impact_error:
            print(f"FAIL: impact time error {worst:.4f} exceeds {args.max_impact_error:g}")
            status = 1
    if args.min_band_share is not None:
        # a single run's share; for an ensemble the median over its runs of their own shares
        # (each run is one repeat; the median of the runs is not)
        for k, r in enumerate(rows):
            share = (r["band_share"] if band is None
                     else float(np.median([mr[k]["band_share"] for mr in member_rows])))
            if not share >= args.min_band_share:
                what = "share in band" if band is None else "the runs' median share in band"
                print(f"FAIL: sensor {r['sensor']}: {what} {share:.3f} below "
                      f"{args.min_band_share:g}")
                status = 1
    if args.require_peak_in_band and not rows[0]["in_band"]:
        print("FAIL: sensor 1's first peak is outside the maxima of the 2.5 and 97.5 % traces")
        status = 1
    return status


def biesel(args) -> int:
    """``--biesel``: the gauges of one waveFlume run or of a folder of runs against Biesel."""
    from ..validation import wavemaker as wm

    root = args.case
    runs = [root] if (root / "system" / "waveParameters").is_file() else sorted(
        (p for p in root.iterdir() if (p / "system" / "waveParameters").is_file()),
        key=lambda p: wm.read_parameters(p / "system" / "waveParameters")["kh"]) \
        if root.is_dir() else []
    if not runs:
        print(f"validation: error: no run with system/waveParameters in {root}", file=sys.stderr)
        return 1
    out = args.out or root / "postProcessing" / "validation"
    done, rows_all, summaries = [], [], []
    for run in runs:
        try:
            par = wm.read_parameters(run / "system" / "waveParameters")
            files = sorted((run / "postProcessing" / "gauges").glob("*/height.dat"))
            if not files:
                raise ValueError("no postProcessing/gauges/<t0>/height.dat")
            h = wm.read_heights(files[0])
            rows = wm.biesel_rows(par, h)
        except (OSError, ValueError) as exc:
            print(f"validation: error: {run}: {exc}", file=sys.stderr)
            return 1
        done.append((par, h, rows))
        rows_all += rows
        summaries.append(wm.summarise(rows) | dict(run=str(run), dx=par["dx"], T=par["T"],
                                                    S=par["S"]))
    out.mkdir(parents=True, exist_ok=True)
    keys = ["kh", "gauge", "fraction", "x", "t0", "t1", "periods", "H1", "Hct", "H1_S",
            "Hct_S", "biesel", "err", "err_ct"]
    with open(out / "biesel.csv", "w") as fh:
        fh.write(",".join(keys) + "\n")
        for r in rows_all:
            fh.write(",".join(f"{r[k]:.6g}" for k in keys) + "\n")
    skeys = ["kh", "dx", "T", "S", "biesel", "H1_S", "err", "Hct_S", "err_ct", "worst", "gauges"]
    with open(out / "biesel_summary.csv", "w") as fh:
        fh.write(",".join(skeys) + ",run\n")
        for s in summaries:
            fh.write(",".join(f"{s[k]:.6g}" for k in skeys) + f",{s['run']}\n")
    print("kh     gauge  x/L    window [s]       H1/S    H_ct/S  Biesel  err(H1)  err(H_ct)")
    for r in rows_all:
        print(f"{r['kh']:<6g} {r['gauge']:<6d} {r['fraction']:<6g} {r['t0']:6.3f}-{r['t1']:6.3f} "
              f"({r['periods']})  {r['H1_S']:.4f}  {r['Hct_S']:.4f}  {r['biesel']:.4f}  "
              f"{100 * r['err']:+6.2f} %  {100 * r['err_ct']:+6.2f} %")
    print("kh     Biesel H/S  mean H1/S  error     mean H_ct/S  error     worst gauge |err|")
    for s in summaries:
        print(f"{s['kh']:<6g} {s['biesel']:.4f}      {s['H1_S']:.4f}     {100 * s['err']:+6.2f} %  "
              f"{s['Hct_S']:.4f}       {100 * s['err_ct']:+6.2f} %  {100 * s['worst']:.2f} %")
    wm.plot_biesel(out / "biesel.png", done)
    print(f"wrote {out / 'biesel.csv'}, {out / 'biesel_summary.csv'}, {out / 'biesel.png'}")
    if args.max_biesel_error is not None:
        bad = [s for s in summaries if not abs(s["err"]) <= args.max_biesel_error]
        if bad:
            names = ", ".join(f"{s['kh']:g}" for s in bad)
            print(f"FAIL: kh {names} off "
                  f"Biesel by more than {100 * args.max_biesel_error:g} %", file=sys.stderr)
            return 1
        print(f"PASS: every run within {100 * args.max_biesel_error:g} % of Biesel")
    return 0


if __name__ == "__main__":
    sys.exit(main())
