"""Side-by-side video of the boundary-force experiment.

Renders two or more cases (typically elastic, inelastic and damped repulsive
boundary force) in side-by-side viewports, particles coloured by speed with
one shared colour range, at the same time in every viewport: the frames of
the first case set the times and the other cases use their frame nearest
in time.  Writes ``compare_<i>.png`` and ``compare_boundaries.mp4`` to
``--out`` (default ``render/compare_boundaries`` under the first case's
parent folder).

Example::

    sph-compare-boundaries cases/damBreakElastic cases/damBreakInelastic \\
        cases/damBreakCompressible --labels elastic inelastic damped
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..readers.case import Case, read_particles_vtu
from ..readers.series import nearest_frame
from ..rendering.frame_loop import render_loop
from ..rendering.particles import add_particles, field_range
from ..rendering.scene import add_tank, offscreen_pyvista, set_domain_camera
from .arguments import ArgumentParser, add_common_args, select_frames


def main(argv=None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", type=Path, nargs="+", metavar="CASE",
                    help="case directories (CASE_A CASE_B CASE_C)")
    ap.add_argument("--labels", nargs="+", default=None, help="viewport titles (default: folder names)")
    ap.add_argument("--field", choices=["speed", "pressure"], default="speed")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default <parent of CASE_A>/render/compare_boundaries)")
    ap.add_argument("--max-dt", type=float, default=None,
                    help="fail if a paired frame is further than this from the master time [s]")
    add_common_args(ap, size=(1440, 480))
    args = ap.parse_args(argv)
    if len(args.cases) < 2:
        ap.error("need at least two cases")
    labels = args.labels or [c.resolve().name for c in args.cases]
    if len(labels) != len(args.cases):
        ap.error(f"{len(labels)} labels for {len(args.cases)} cases")

    try:
        cases = [Case(c) for c in args.cases]
        series = [c.particle_frames() for c in cases]
        geos = [c.geometry for c in cases]
        sel = select_frames(args.frames, len(series[0]))
    except Exception as exc:  # noqa: BLE001
        print(f"compare_boundaries: error: {exc}", file=sys.stderr)
        return 1
    out = args.out or cases[0].path.parent / "render" / "compare_boundaries"
    out.mkdir(parents=True, exist_ok=True)

    # pair frames by nearest time, read everything once for a common colour range
    plan = []
    try:
        for i in sel:
            master = series[0][i]
            row = []
            for k, frames in enumerate(series):
                f = master if k == 0 else nearest_frame(frames, master.time)
                if args.max_dt is not None and abs(f.time - master.time) > args.max_dt:
                    raise ValueError(f"{labels[k]}: no frame within {args.max_dt:g} s of t={master.time:g}")
                row.append((f, read_particles_vtu(f.path)))
            plan.append((master, row))
    except Exception as exc:  # noqa: BLE001
        print(f"compare_boundaries: error: {exc}", file=sys.stderr)
        return 1
    clim = field_range([d for _, row in plan for _, d in row], args.field)

    pv = offscreen_pyvista()
    w, h = args.size
    n = len(cases)
    pl = pv.Plotter(off_screen=True, window_size=(w, h), shape=(1, n), border=True,
                    border_color="#aaaaaa")
    pl.set_background("white", top="#dfe8f2")
    radii = []
    for k, (case, geo) in enumerate(zip(cases, geos)):
        pl.subplot(0, k)
        add_tank(pl, geo, pv, floor=True)
        set_domain_camera(pl, geo.domain.bounds, azimuth=-15.0, elevation=15.0)
        pl.add_text(labels[k], position="upper_edge", font_size=12, color="black", name="title")
        try:
            radii.append(0.5 * case.spacing)
        except Exception:  # noqa: BLE001
            radii.append(0.005 * float(max(geo.domain.size)))

    def draw(item):
        _, row = item
        for k, (f, data) in enumerate(row):
            pl.subplot(0, k)
            add_particles(pl, pv, data, args.field, clim, radii[k], scalar_bar=(k == n - 1),
                          bar_args=dict(vertical=False, position_x=0.38, position_y=0.02,
                                        width=0.58, height=0.08, title_font_size=11,
                                        label_font_size=10))
            # upper right: the title takes the middle of the upper edge
            pl.add_text(f"t = {f.time:.3f} s", position="upper_right", font_size=8,
                        color="black", name="time", render=False)

    render_loop(pl, plan, draw, png_for=lambda item: out / f"compare_{item[0].index:04d}.png",
                describe=lambda item: f"frame {item[0].index} t={item[0].time:.6g}",
                video=None if args.no_video else out / "compare_boundaries.mp4", fps=args.fps,
                quiet=args.quiet)
    return 0


if __name__ == "__main__":
    sys.exit(main())
