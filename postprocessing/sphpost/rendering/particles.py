"""Particle rendering shared by sph-render-particles and sph-compare-boundaries."""
from __future__ import annotations

import numpy as np

FIELDS = {
    "speed": ("speed [m/s]", "viridis"),
    "pressure": ("pressure [Pa]", "coolwarm"),
}


def particle_scalars(data: dict, field: str) -> np.ndarray:
    if field == "speed":
        return np.linalg.norm(np.asarray(data["U"], dtype=float), axis=1)
    if field == "pressure":
        return np.asarray(data["p"], dtype=float)
    raise ValueError(f"unknown field {field!r}")


def field_range(datas, field: str) -> tuple[float, float]:
    """Colour range over several frames (robust to a few extreme particles)."""
    lo, hi = np.inf, -np.inf
    for d in datas:
        v = particle_scalars(d, field)
        if len(v) == 0:
            continue
        lo = min(lo, float(np.percentile(v, 0.5)))
        hi = max(hi, float(np.percentile(v, 99.5)))
    if field == "speed":
        lo = 0.0
    if not np.isfinite(lo) or not np.isfinite(hi):
        return 0.0, 1.0
    if hi <= lo:
        hi = lo + 1.0
    return lo, hi


def add_particles(plotter, pv, data: dict, field: str, clim, radius: float,
                  name: str = "particles", scalar_bar: bool = True, bar_args=None):
    """Particles as shaded spheres (point-gaussian mapper, sphere splats).

    The splat radius is set in world units so the spheres keep the particle
    size (``radius`` ~ half the particle spacing) whatever the window size.
    """
    cloud = pv.PolyData(np.asarray(data["points"], dtype=np.float32))
    title, cmap = FIELDS[field]
    cloud.point_data[title] = particle_scalars(data, field)
    actor = plotter.add_mesh(
        cloud, scalars=title, cmap=cmap, clim=clim, style="points_gaussian",
        render_points_as_spheres=True, emissive=False, point_size=10, name=name,
        reset_camera=False, show_scalar_bar=scalar_bar, render=False,
        scalar_bar_args={**dict(title=title, vertical=True, position_x=0.88, position_y=0.15,
                                height=0.7, width=0.07, fmt="%.3g", color="black",
                                title_font_size=14, label_font_size=12), **(bar_args or {})},
    )
    actor.mapper.scale_factor = radius
    return actor
