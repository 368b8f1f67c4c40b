"""The measures of ``sph-validate``, one module per experiment compared with.

* :mod:`~sphpost.validation.dam_break_front`: surge front and residual column height,
  Martin & Moyce (1952);
* :mod:`~sphpost.validation.hydrostatic_pressure`: probe pressures of a column at rest
  against ``rho |g| d``;
* :mod:`~sphpost.validation.wall_pressure`: dam-break wall pressures, Lobovsky et al. (2014);
* :mod:`~sphpost.validation.wavemaker`: piston-wavemaker wave heights, Biesel (1951).
"""
