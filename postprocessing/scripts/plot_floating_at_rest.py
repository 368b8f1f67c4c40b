"""Plots the floating-at-rest validation runs (docs/validation.md, section 6): the centre height
of the boxes of density 500 and 1200 against time, both solvers, with Archimedes' height and
the resting height one particle spacing above the floor.

    SPHWATER_VALIDATION_OUT=floating cargo test --release --test floating_bodies -- --ignored --nocapture
    .venv/bin/python postprocessing/scripts/plot_floating_at_rest.py floating docs/images/validation_floating_at_rest.png

Reads floating_<solver>_<density>.csv (t, y, tilt_deg) from the folder given first.
"""

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DX = 0.01  # particle spacing [m]
EXPECTED = {"500": 0.085, "1200": 0.03}  # Archimedes' height; H/2 + Δx on the floor [m]
TITLES = {"500": "density 500: floats", "1200": "density 1200: sinks to the floor"}
LIMITS = {"500": (-1.0, 2.0), "1200": (-0.5, 7.5)}


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [float(r["t"]) for r in rows], [float(r["y"]) for r in rows]


def main():
    folder, out = Path(sys.argv[1]), Path(sys.argv[2])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, density in zip(axes, ["500", "1200"]):
        want = EXPECTED[density]
        for solver, colour in (("wcsph", "tab:blue"), ("dfsph", "tab:orange")):
            t, y = read(folder / f"floating_{solver}_{density}.csv")
            ax.plot(t, [(v - want) / DX for v in y], color=colour, lw=1, label=solver)
        ax.axhline(0.0, color="k", lw=0.8, label="expected")
        for s in (-0.15, 0.15):
            ax.axhline(s, color="k", lw=0.6, ls=":")
        ax.set_title(TITLES[density])
        ax.set_xlabel("t [s]")
        ax.set_ylabel("centre − expected height [Δx]")
        ax.set_ylim(*LIMITS[density])
        ax.legend(loc="upper right")
    fig.suptitle("Floating at rest: 10 × 4 × 10 cm box on 8 cm of water, Δx = 1 cm (±0.15 Δx dotted)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
