"""The pyvista scene of the render commands: headless set-up, a fixed camera that frames the
domain, the tank (outline, obstacles, chequered floor) and a procedural sky for PBR lighting."""
from __future__ import annotations

import ctypes.util
import os

import numpy as np

from ..readers.case import Geometry


def offscreen_pyvista():
    """Import pyvista configured for headless rendering.

    Without a display VTK 9.4+ falls back from X to EGL and then OSMesa, but
    prints a 'bad X server connection' warning first; when no ``DISPLAY`` is set
    and libEGL is present we ask for the EGL window directly.
    """
    if not os.environ.get("DISPLAY") and "VTK_DEFAULT_OPENGL_WINDOW" not in os.environ:
        if ctypes.util.find_library("EGL"):
            os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
        elif ctypes.util.find_library("OSMesa"):
            os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkOSOpenGLRenderWindow"
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


def set_domain_camera(plotter, bounds, azimuth: float = -25.0, elevation: float = 20.0,
                      zoom: float = 1.0, margin: float = 1.04, focus=None) -> None:
    """Fixed perspective camera that frames the domain box in the active viewport.

    The view looks along -z (z is the depth, y is up, like OpenFOAM's damBreak),
    rotated by ``azimuth`` about y and lifted by ``elevation`` degrees.  The
    distance is the smallest one for which all 8 corners of the box fit both
    the vertical and the horizontal field of view of the viewport (so wide
    tanks in narrow viewports are not cut), computed from the domain only so
    it is identical for every frame.  ``zoom`` > 1 moves the camera closer by
    that factor and ``focus`` (a point) replaces the box centre as the target.
    """
    b = np.asarray(bounds, dtype=float)
    centre = np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2])
    box_centre = centre.copy()
    if focus is not None:
        centre = np.asarray(focus, dtype=float)
    az, el = np.radians(azimuth), np.radians(elevation)
    d = np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])
    f = -d
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    corners = np.array([[x, y, z] for x in b[0:2] for y in b[2:4] for z in b[4:6]]) - box_centre
    vp = plotter.renderer.GetViewport()
    w, h = plotter.window_size
    aspect = max((vp[2] - vp[0]) * w, 1) / max((vp[3] - vp[1]) * h, 1)
    view_angle = 30.0
    tv = np.tan(np.radians(view_angle) / 2)
    th = tv * aspect
    x, y, z = corners @ r, corners @ u, corners @ d
    dist = max(np.max(z + np.abs(x) / th), np.max(z + np.abs(y) / tv)) * margin / zoom
    plotter.camera_position = [tuple(centre + dist * d), tuple(centre), tuple(u)]
    plotter.camera.view_angle = view_angle
    plotter.renderer.ResetCameraClippingRange(*b)


def add_tank(plotter, geometry: Geometry, pv, floor: bool = False, obstacle_opacity=0.6,
             outline_color="black") -> None:
    """Draw the domain outline, the obstacles where ``geometryDict`` puts them (boxes and
    triSurface meshes) and optionally the floor. Moving obstacles are drawn again at each
    frame's time by :func:`add_solids`."""
    dom = geometry.domain
    plotter.add_mesh(pv.Box(dom.bounds).outline(), color=outline_color, line_width=2,
                     name="tank_outline", reset_camera=False)
    if floor:
        plotter.add_mesh(floor_mesh(geometry, pv), texture=checker_texture(pv), name="floor",
                         ambient=0.25, diffuse=0.8, reset_camera=False)
    add_solids(plotter, pv, [(o, o.points, o.faces) for o in geometry.obstacles], obstacle_opacity)


def add_solids(plotter, pv, surfaces, opacity=0.6, moving_only: bool = False) -> None:
    """Draw obstacle surfaces ``(solid, points, faces)`` (``Case.solid_surfaces(t)``), one
    actor ``obstacle_<name>`` each, replacing the one drawn before; ``moving_only`` skips the
    solids at rest."""
    for solid, points, faces in surfaces:
        if moving_only and not solid.motion:
            continue
        plotter.add_mesh(triangle_mesh(pv, points, faces), color="#8c8c8c", opacity=opacity,
                         name=f"obstacle_{solid.name}", reset_camera=False, smooth_shading=True,
                         split_sharp_edges=True, render=False)


def triangle_mesh(pv, points, faces):
    """A ``pyvista.PolyData`` of triangles."""
    faces = np.asarray(faces, dtype=np.int64)
    cells = np.hstack([np.full((len(faces), 1), 3, dtype=np.int64), faces]).ravel()
    return pv.PolyData(np.asarray(points, dtype=float), cells)


def floor_mesh(geometry: Geometry, pv):
    """The tank floor (y = domain min) as a textured plane, slightly below the floor."""
    dom = geometry.domain
    size = dom.size
    centre = (dom.min + dom.max) / 2
    plane = pv.Plane(center=(centre[0], dom.min[1] - 1e-4 * size[1], centre[2]),
                     direction=(0, 1, 0), i_size=size[2], j_size=size[0])
    # texture coordinates in tiles of ~1/10 of the long side
    pts = np.asarray(plane.points)
    tile = max(size[0], size[2]) / 10.0
    plane.active_texture_coordinates = np.c_[(pts[:, 0] - dom.min[0]) / tile,
                                             (pts[:, 2] - dom.min[2]) / tile]
    return plane


def checker_texture(pv, n: int = 64):
    """A light grey checkerboard, tiled by the texture coordinates (repeat on)."""
    i, j = np.indices((n, n)) // (n // 2)
    img = np.where(((i + j) % 2)[..., None] == 0, 225, 185).astype(np.uint8)
    img = np.repeat(img, 3, axis=2)
    tex = pv.Texture(img)
    tex.repeat = True
    return tex


def sky_cubemap(pv, n: int = 32):
    """A procedural environment cube map (blue sky above, grey ground below).

    Used as the image-based lighting for PBR materials: physically based
    shading needs an environment to reflect, otherwise water looks flat.
    """
    faces = []
    # VTK cube map order: +x, -x, +y, -y, +z, -z; v runs down each image
    u = np.linspace(-1, 1, n)
    uu, vv = np.meshgrid(u, u)
    dirs = {
        "+x": (np.ones_like(uu), -vv, -uu), "-x": (-np.ones_like(uu), -vv, uu),
        "+y": (uu, np.ones_like(uu), vv), "-y": (uu, -np.ones_like(uu), -vv),
        "+z": (uu, -vv, np.ones_like(uu)), "-z": (-uu, -vv, -np.ones_like(uu)),
    }
    sky_top = np.array([80, 130, 200.0])
    horizon = np.array([235, 240, 245.0])
    ground = np.array([110, 105, 100.0])
    for key in ("+x", "-x", "+y", "-y", "+z", "-z"):
        x, y, z = dirs[key]
        el = y / np.sqrt(x * x + y * y + z * z)
        up = np.clip(el, 0, 1)[..., None]
        dn = np.clip(-el, 0, 1)[..., None] ** 0.5
        col = np.where(el[..., None] >= 0, horizon + (sky_top - horizon) * up,
                       horizon + (ground - horizon) * dn)
        faces.append(pv.Texture(col.astype(np.uint8)).to_image())
    tex = pv.Texture()
    tex.cube_map = True
    for i, img in enumerate(faces):
        tex.SetInputDataObject(i, img)
    tex.mipmap = True
    tex.interpolate = True
    return tex


def set_environment(plotter, texture) -> None:
    """Use ``texture`` as PBR image-based lighting of the active renderer.

    VTK pre-filters the environment (irradiance, specular mip levels, BRDF
    lookup table) on the GPU; with Mesa's software rasteriser the defaults
    take minutes, so the pre-filter resolutions are reduced to values that
    still look right for a mostly diffuse sky (a few seconds).
    """
    r = plotter.renderer
    r.GetEnvMapIrradiance().SetIrradianceSize(8)
    r.GetEnvMapIrradiance().SetIrradianceStep(0.4)
    r.GetEnvMapPrefiltered().SetPrefilterMaxSamples(16)
    r.GetEnvMapPrefiltered().SetPrefilterLevels(3)
    r.GetEnvMapLookupTable().SetLUTSize(64)
    r.GetEnvMapLookupTable().SetLUTSamples(64)
    plotter.set_environment_texture(texture, is_srgb=True)
