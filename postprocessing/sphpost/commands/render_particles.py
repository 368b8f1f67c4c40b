"""Render the particle series as shaded spheres, one PNG per frame plus an mp4.

Particles are drawn as spheres of half the particle spacing, coloured by
speed or pressure with a colour range fixed over all rendered frames; the
camera is fixed and frames the domain box, drawn as an outline with the
obstacle boxes.  Output: ``CASE/render/particles/particles_<i>.png`` and
``CASE/render/particles.mp4``.

Example::

    sph-render-particles cases/damBreak --field speed --size 1280 720
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..readers.case import Case, read_particles_vtu
from ..rendering.frame_loop import render_loop
from ..rendering.particles import add_particles, field_range
from ..rendering.scene import add_solids, add_tank, offscreen_pyvista, set_domain_camera
from .arguments import ArgumentParser, add_camera_args, add_common_args, select_frames


def main(argv=None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", type=Path, help="case directory")
    ap.add_argument("--field", choices=["speed", "pressure"], default="speed",
                    help="colouring (default %(default)s)")
    ap.add_argument("--out", type=Path, default=None,
                    help="PNG folder (default CASE/render/particles); the mp4 goes next to it")
    ap.add_argument("--radius", type=float, default=None,
                    help="sphere radius in m (default half the particle spacing)")
    add_camera_args(ap, azimuth=-25.0, elevation=20.0)
    add_common_args(ap)
    args = ap.parse_args(argv)

    try:
        case = Case(args.case)
        frames = case.particle_frames()
        geo = case.geometry
        sel = select_frames(args.frames, len(frames))
    except Exception as exc:  # noqa: BLE001
        print(f"render_particles: error: {exc}", file=sys.stderr)
        return 1
    try:
        radius = args.radius or 0.5 * case.spacing
    except Exception:  # noqa: BLE001
        radius = 0.005 * float(max(geo.domain.size))
    out = args.out or case.render_dir("particles")
    out.mkdir(parents=True, exist_ok=True)
    video = out.parent / "particles.mp4"

    pv = offscreen_pyvista()
    try:
        datas = {i: read_particles_vtu(frames[i].path) for i in sel}
    except Exception as exc:  # noqa: BLE001
        print(f"render_particles: error: {exc}", file=sys.stderr)
        return 1
    clim = field_range(datas.values(), args.field)

    w, h = args.size
    pl = pv.Plotter(off_screen=True, window_size=(w, h))
    pl.set_background("white", top="#dfe8f2")
    pl.enable_anti_aliasing("ssaa")  # VTK's FXAA is not supported with OSMesa/EGL
    add_tank(pl, geo, pv, floor=True)
    set_domain_camera(pl, geo.domain.bounds, args.azimuth, args.elevation, zoom=args.zoom,
                      focus=args.focus)

    moving = any(o.motion for o in geo.obstacles)

    def draw(i):
        add_particles(pl, pv, datas[i], args.field, clim, radius)
        if moving:  # the moving solids where the run has them at this frame's time
            add_solids(pl, pv, case.solid_surfaces(frames[i].time), moving_only=True)
        pl.add_text(f"t = {frames[i].time:.4f} s", position="upper_left", font_size=12,
                    color="black", name="time", render=False)

    try:
        render_loop(pl, sel, draw, png_for=lambda i: out / f"particles_{frames[i].index:04d}.png",
                    describe=lambda i: f"frame {frames[i].index} t={frames[i].time:.6g}",
                    video=None if args.no_video else video, fps=args.fps, quiet=args.quiet)
    except ValueError as exc:
        print(f"render_particles: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
