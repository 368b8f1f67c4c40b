"""Render the reconstructed water surface with a water-like PBR material.

The surface (``VTK/<name>_<i>.vtp``) is drawn with physically based shading
(metallic 0, low roughness, light blue, partly transparent) lit by a
procedural sky environment map, over the chequered tank floor and the
obstacle boxes, with a fixed camera that frames the domain.  Output:
``CASE/render/surface/<name>_<i>.png`` and ``CASE/render/surface/<name>.mp4``.

``--side-by-side A B`` renders two surface series (e.g. ``surfaceIsotropic``
and ``surface``) in two linked viewports with titles; output
``CASE/render/surface/<A>_vs_<B>_<i>.png`` and ``<A>_vs_<B>.mp4``.

Examples::

    sph-render-surface cases/damBreak
    sph-render-surface cases/damBreak --side-by-side surfaceIsotropic surface
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..readers.case import Case
from ..readers.series import nearest_frame
from ..rendering.frame_loop import render_loop
from ..rendering.scene import (add_solids, add_tank, offscreen_pyvista, set_domain_camera,
                               set_environment, sky_cubemap)
from .arguments import ArgumentParser, add_camera_args, add_common_args, select_frames

WATER = dict(color="#a8d8f0", pbr=True, metallic=0.0, roughness=0.08, opacity=0.8,
             smooth_shading=True, specular=1.0)


def add_water(pl, pv, path, name="water", **material):
    """Load one surface frame and add it with the water material (skip empty ones)."""
    surf = pv.read(path)
    if surf.n_points == 0 or surf.n_cells == 0:
        pl.remove_actor(name, render=False)
        return 0
    if "Normals" in surf.point_data:
        surf.GetPointData().SetActiveNormals("Normals")
    opts = {**WATER, **material}
    pl.add_mesh(surf, name=name, reset_camera=False, show_scalar_bar=False, render=False, **opts)
    return surf.n_cells


def setup_scene(pl, pv, geo, args, env):
    pl.set_background("#eef2f6", top="#b9cde0")
    if env is not None:
        set_environment(pl, env)
    add_tank(pl, geo, pv, floor=True, obstacle_opacity=1.0, outline_color="#555555")
    set_domain_camera(pl, geo.domain.bounds, args.azimuth, args.elevation, zoom=args.zoom,
                      focus=args.focus)


def main(argv=None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", type=Path, help="case directory")
    ap.add_argument("--name", default="surface", help="surface series name (default %(default)s)")
    ap.add_argument("--side-by-side", nargs=2, metavar=("NAME_A", "NAME_B"), default=None,
                    help="render two surface series in two viewports")
    ap.add_argument("--titles", nargs=2, metavar=("TITLE_A", "TITLE_B"), default=None,
                    help="viewport titles for --side-by-side (default: the series names)")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default CASE/render/surface)")
    ap.add_argument("--opacity", type=float, default=WATER["opacity"], help="surface opacity")
    ap.add_argument("--roughness", type=float, default=WATER["roughness"], help="PBR roughness")
    ap.add_argument("--color", default=WATER["color"], help="surface colour")
    add_camera_args(ap, azimuth=-25.0, elevation=25.0)
    ap.add_argument("--no-environment", action="store_true",
                    help="no sky environment map (plain lights only)")
    add_common_args(ap)
    args = ap.parse_args(argv)

    names = list(args.side_by_side) if args.side_by_side else [args.name]
    try:
        case = Case(args.case)
        geo = case.geometry
        series = [case.surface_frames(n) for n in names]
        master = series[0]
        sel = select_frames(args.frames, len(master))
    except Exception as exc:  # noqa: BLE001
        print(f"render_surface: error: {exc}", file=sys.stderr)
        return 1
    out = args.out or case.render_dir("surface")
    out.mkdir(parents=True, exist_ok=True)
    stem = "_vs_".join(names)
    material = dict(opacity=args.opacity, roughness=args.roughness, color=args.color)

    pv = offscreen_pyvista()
    w, h = args.size
    shape = (1, len(names))
    pl = pv.Plotter(off_screen=True, window_size=(w, h), shape=shape, border=False)
    env = None if args.no_environment else sky_cubemap(pv)
    for k, n in enumerate(names):
        pl.subplot(0, k)
        setup_scene(pl, pv, geo, args, env)
        if len(names) > 1:
            title = args.titles[k] if args.titles else n
            pl.add_text(title, position="upper_edge", font_size=12, color="black", name="title")
    if len(names) > 1:
        pl.link_views()

    moving = any(o.motion for o in geo.obstacles)

    def draw(i):
        fr = master[i]
        solids = case.solid_surfaces(fr.time) if moving else []
        for k, frames in enumerate(series):
            pl.subplot(0, k)
            f = fr if k == 0 else nearest_frame(frames, fr.time)
            add_solids(pl, pv, solids, opacity=1.0, moving_only=True)
            try:
                add_water(pl, pv, f.path, **material)
            except Exception as exc:  # noqa: BLE001 - VTK raises assorted errors on bad files
                raise ValueError(f"{f.path}: {exc}") from exc
            if k == 0:  # below the titles when there are several viewports
                pl.add_text(f"t = {fr.time:.4f} s", font_size=11, color="black", name="time",
                            position="upper_left" if len(series) == 1 else "lower_left",
                            render=False)

    try:
        render_loop(pl, sel, draw, png_for=lambda i: out / f"{stem}_{master[i].index:04d}.png",
                    describe=lambda i: f"frame {master[i].index} t={master[i].time:.6g}",
                    video=None if args.no_video else out / f"{stem}.mp4", fps=args.fps,
                    quiet=args.quiet)
    except ValueError as exc:
        print(f"render_surface: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
