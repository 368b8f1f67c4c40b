#!/usr/bin/env python3
"""Sets a case's pressure solver with the sub-dictionaries that go with it (not a test).

    python3 tests/set_solver.py CASE/system/sphDict wcsph|dfsph

`dfsph` is cases/damBreak as shipped: `pressureSolver { type dfsph; holdOffWalls yes; }`,
summation density, `particleShifting lind2012`. `wcsph` is the recipe in its sphDict's header:
`pressureSolver { type wcsph; }`, `densityDiffusion fourtakas2019` (δ = 0.1) and no shifting.
The benchmarks and the MPI and fault scripts run both solvers from one shipped case through
this, so that each solver runs with its own settings whatever the case ships.
"""
import re
import sys

SETTINGS = {
    "wcsph": {
        "pressureSolver": "{ type wcsph; }",
        "densityDiffusion": "{ type fourtakas2019; delta 0.1; }",
        "particleShifting": "{ type none; }",
    },
    "dfsph": {
        "pressureSolver": "{ type dfsph; holdOffWalls yes; }",
        "densityDiffusion": "{ type none; }",
        "particleShifting": "{ type lind2012; A 1; }",
    },
}


def set_block(text: str, key: str, value: str) -> str:
    """Replaces the top-level sub-dictionary `key` (one line or several), or appends it."""
    block = re.compile(rf"^{key}\s*\{{[^{{}}]*\}}", re.M)
    if block.search(text):
        return block.sub(f"{key} {value}", text, count=1)
    return text.rstrip("\n") + f"\n{key} {value}\n"


def main() -> int:
    if len(sys.argv) != 3 or sys.argv[2] not in SETTINGS:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    path, solver = sys.argv[1], sys.argv[2]
    with open(path) as f:
        text = f.read()
    for key, value in SETTINGS[solver].items():
        text = set_block(text, key, value)
    with open(path, "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
