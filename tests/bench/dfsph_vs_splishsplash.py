#!/usr/bin/env python3
"""Time to solution: sphwater's DFSPH and WCSPH vs SPlisHSPlasH's DFSPH, same dam break.

What a user waits for is wall time per simulated second. Runs, alternately and `--repeat`
times, on one machine:

* ours: `sph-solve` on a copy of `cases/damBreak` (28 224 particles at the shipped spacing
  0.006 m) with DFSPH as shipped (holdOffWalls, particle shifting; with `--wcsph` also
  WCSPH with its own settings, tests/set_solver.py), to
  `--end` simulated seconds, writing only the last time folder;
* SPlisHSPlasH 2.19 (the PyPI `pysplishsplash` build) with its DFSPH (`simulationMethod` 4)
  at its defaults: the tank as a UnitBox wall scaled to the domain (0.584 x 0.584 x 0.146 m,
  `mapInvert`, volume-map boundaries), the column as a fluid block (up to 0.1461 x 0.292 x
  0.146 m from the corner, starting one spacing off the walls: 22 748 particles), particle radius = spacing / 2, `cflMethod` 1; run as
  `splash --no-gui --stopAt END`.

Both sides time their stepping only: ours the time loop (the summary's `wall time`), theirs the
`Time sum: SimStep` it prints. Printed per run: particles, steps, mean step, iterations, wall
seconds, and wall s per simulated s per 1000 particles; then the medians and the ratio.

    python3 tests/bench/dfsph_vs_splishsplash.py --splash PEERS/splash-venv/bin/splash \\
        --gl-fix PEERS/splash-glfix --end 0.3 --repeat 3

With `--memory`, also the peak resident memory of `sph-solve` at two spacings (0.006 and
0.0075 m), both solvers, and the marginal bytes per particle between them.

Not a test: the name has no `test_` prefix and everything runs under `__main__`.
"""
import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

from splash_scene import column, wall_box
SPACING = 0.006
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


def set_entry(path, key, value):
    """Sets (or appends) a top-level `key value;` entry of a dictionary file (one line)."""
    text = open(path).read()
    pat = re.compile(r"^%s\s[^\n]*;[^\n]*$" % re.escape(key), re.M)
    line = "%s %s;" % (key, value)
    text = pat.sub(line, text, count=1) if pat.search(text) else text + "\n" + line + "\n"
    open(path, "w").write(text)


def our_case(workdir, name, solver, end, spacing=SPACING):
    d = os.path.join(workdir, name)
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(os.path.join(REPO, "cases", "damBreak"), d,
                    ignore=shutil.ignore_patterns("[0-9]*", "VTK", "postProcessing", "log.*"))
    cd = os.path.join(d, "system", "controlDict")
    set_entry(cd, "endTime", "%g" % end)
    set_entry(cd, "writeInterval", "%g" % end)
    sd = os.path.join(d, "system", "sphDict")
    set_entry(sd, "particleSpacing", "%g" % spacing)
    # each solver with its own settings (tests/set_solver.py; DFSPH is damBreak's as shipped)
    subprocess.run([sys.executable, os.path.join(REPO, "tests", "set_solver.py"), sd, solver],
                   check=True)
    return d


def run_ours(exe, case, threads):
    """Runs sph-solve; returns the summary's figures."""
    # the summary goes to stdout, the progress lines to stderr
    p = subprocess.run([exe, "--threads", str(threads), case],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out = p.stdout + p.stderr[-3000:]
    if p.returncode != 0:
        raise RuntimeError("sph-solve failed (rc %d):\n%s" % (p.returncode, out[-3000:]))
    get = lambda pat: re.search(pat, out, re.M)  # noqa: E731
    n = int(get(r"^\s*particles\s+(\d+)").group(1))
    steps = int(get(r"^\s*steps\s+(\d+)").group(1))
    wall = float(get(r"^\s*wall time\s+([\d.]+) s").group(1))
    dt = float(get(r"^\s*mean dt\s+([\d.e+-]+) s").group(1))
    it = get(r"pressure solver\s+([\d.]+) density \+ ([\d.]+) divergence")
    note = "mean dt %.3e s" % dt
    if it:
        note += ", %s + %s iterations" % (it.group(1), it.group(2))
    return dict(n=n, steps=steps, wall=wall, note=note)


def scene(box_obj, end):
    return {
        "Configuration": {
            "particleRadius": SPACING / 2,
            "simulationMethod": 4,  # DFSPH
            "gravitation": [0, -9.81, 0],
            "cflMethod": 1,
            "stopAt": end,
            "enableVTKExport": False,
            "enablePartioExport": False,
            "enableRigidBodyExport": False,
            "enableStateExport": False,
        },
        "Materials": [{"id": "Fluid", "density0": 1000}],
        "RigidBodies": [wall_box(box_obj)],
        # one spacing off the walls, as the reference run (22 748 particles, mean step
        # 0.52 ms): a block from the corner itself overlaps the wall's volume map and starts
        # violently (measured: 24 863 particles from r, mean step 0.16 ms, 3x the steps)
        "FluidBlocks": [column([SPACING, SPACING, SPACING])],
    }


def run_theirs(splash, glfix, workdir, end, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    if glfix:
        env["LD_LIBRARY_PATH"] = glfix + ":" + env.get("LD_LIBRARY_PATH", "")
    out_dir = os.path.join(workdir, "splash-out")
    shutil.rmtree(out_dir, ignore_errors=True)
    cmd = [splash, "--no-gui", "--stopAt", "%g" % end, "--output-dir", out_dir,
           os.path.join(workdir, "scene.json")]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       cwd=workdir, env=env)
    out = p.stdout
    m = re.search(r"Number of fluid particles:\s*(\d+)", out)
    s = re.search(r"Time sum: SimStep:\s*([\d.e+-]+) ms", out)
    if not (m and s):
        raise RuntimeError("splash failed (rc %d):\n%s" % (p.returncode, out[-3000:]))
    n, wall = int(m.group(1)), float(s.group(1)) / 1e3
    avg = re.search(r"Average time: SimStep:\s*([\d.e+-]+) ms", out)
    steps = round(wall / (float(avg.group(1)) / 1e3)) if avg else 0
    return dict(n=n, steps=steps, wall=wall, note="mean dt %.3e s" % (end / steps) if steps else "")


def per_1000(r, end):
    return r["wall"] / end / (r["n"] / 1000.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ours", default=os.path.join(REPO, "target", "release", "sph-solve"))
    ap.add_argument("--splash", default="", help="SPlisHSPlasH's `splash` (pysplishsplash venv)")
    ap.add_argument("--gl-fix", default="", help="folder for LD_LIBRARY_PATH (install-peers.sh's splash-glfix)")
    ap.add_argument("--end", type=float, default=0.3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--wcsph", action="store_true", help="also run ours with WCSPH (tests/set_solver.py)")
    ap.add_argument("--memory", action="store_true", help="peak memory per particle, marginal")
    a = ap.parse_args()

    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    print("cpus %s, load average at start %.2f, threads %d, end %g s, repeat %d"
          % (os.cpu_count(), load, a.threads, a.end, a.repeat))
    tools = ["ours dfsph"] + (["ours wcsph"] if a.wcsph else [])
    failed = False
    rows = {t: [] for t in tools}
    with tempfile.TemporaryDirectory(prefix="dfsph_bench_") as wd:
        if a.splash:
            try:
                python = os.path.join(os.path.dirname(a.splash), "python")
                code = ("import os,sys;print(os.path.join(os.path.dirname(sys.executable),"
                        "'data','models','UnitBox.obj'))")
                box = subprocess.run([python, "-c", code], stdout=subprocess.PIPE,
                                     text=True).stdout.strip()
                if not os.path.isfile(box):
                    raise RuntimeError("UnitBox.obj not found at %r" % box)
                with open(os.path.join(wd, "scene.json"), "w") as f:
                    json.dump(scene(box, a.end), f, indent=1)
                rows["SPlisHSPlasH dfsph"] = []
            except Exception as e:  # noqa: BLE001
                print("SPlisHSPlasH set-up failed: %s" % e, file=sys.stderr)
                failed = True
        for r in range(a.repeat):
            for tool in rows:
                try:
                    if tool.startswith("ours"):
                        solver = tool.split()[1]
                        case = our_case(wd, solver, solver, a.end)
                        res = run_ours(a.ours, case, a.threads)
                    else:
                        res = run_theirs(a.splash, a.gl_fix, wd, a.end, a.threads)
                except Exception as e:  # noqa: BLE001
                    print("%s, run %d: %s" % (tool, r + 1, e), file=sys.stderr)
                    failed = True
                    continue
                rows[tool].append(res)
                print("  run %d %-19s %7d particles %6d steps %8.2f s  %6.3f s/sim s/1000 p  (%s)"
                      % (r + 1, tool, res["n"], res["steps"], res["wall"], per_1000(res, a.end),
                         res["note"]), flush=True)
        print()
        print("%-19s %10s %7s %13s %22s" % ("tool", "particles", "steps", "wall s (med)",
                                             "s/sim s/1000 p (med)"))
        med = {}
        for tool, rs in rows.items():
            if not rs:
                print("%-19s %10s" % (tool, "FAILED"))
                continue
            med[tool] = statistics.median(per_1000(x, a.end) for x in rs)
            print("%-19s %10d %7d %13.2f %22.3f" % (tool, rs[0]["n"], rs[0]["steps"],
                                                     statistics.median(x["wall"] for x in rs),
                                                     med[tool]))
        for t in tools:
            if t in med and "SPlisHSPlasH dfsph" in med:
                print("ratio %s / SPlisHSPlasH dfsph (wall s per sim s per 1000 particles): %.2f"
                      % (t, med[t] / med["SPlisHSPlasH dfsph"]))
        if a.memory:
            print()
            print("peak resident memory of sph-solve (one process per size, %g s simulated)" % 0.02)
            for solver in ("wcsph", "dfsph"):
                pts = []
                for sp in (0.0075, SPACING):
                    case = our_case(wd, "mem", solver, 0.02, spacing=sp)
                    # a fresh interpreter per measurement, so ru_maxrss is this child's own
                    code = ("import resource,subprocess,sys;subprocess.run(sys.argv[1:],"
                            "stdout=subprocess.DEVNULL);print(resource.getrusage("
                            "resource.RUSAGE_CHILDREN).ru_maxrss)")
                    kb = subprocess.run([sys.executable, "-c", code, a.ours, "-q", "--threads",
                                         str(a.threads), case], stdout=subprocess.PIPE,
                                        text=True).stdout.strip()
                    n = count_particles(case)
                    pts.append((n, int(kb) * 1024))
                    print("  %-6s spacing %.4f m: %7d particles, peak RSS %7.1f MiB"
                          % (solver, sp, n, int(kb) / 1024))
                (n0, m0), (n1, m1) = pts
                print("  %-6s marginal: %.0f bytes per particle" % (solver, (m1 - m0) / (n1 - n0)))
    try:
        print("load average at end %.2f" % os.getloadavg()[0])
    except OSError:
        pass
    return 1 if failed else 0


def count_particles(case):
    """Particles in the case's first time folder (the `positions` count line)."""
    pos = os.path.join(case, "0", "lagrangian", "water", "positions")
    with open(pos, "rb") as f:
        head = f.read(4096).decode("latin-1")
    body = head[head.index("}") + 1:]
    for tok in body.split():
        if tok.isdigit():
            return int(tok)
    raise RuntimeError("no particle count in %s" % pos)


if __name__ == "__main__":
    sys.exit(main())
