#!/usr/bin/env python3
"""Side-by-side solver benchmark: sphwater vs SPlisHSPlasH's WCSPH, same dam-break set-up.

Runs, alternately and `--repeat` times, our `solver_bench` example on the damBreak case at
particle spacing 0.006 m (~28 k particles) and SPlisHSPlasH (the PyPI `pysplishsplash`
build, driven headless from a child Python) on an equivalent scene: the same box domain
(0.584 x 0.584 x 0.146 m, corner at the origin), the same water column (0.1461 x 0.292 x
0.146 m in that corner), particle radius 0.003 m (spacing 0.006 m), WCSPH
(`simulationMethod` 0), cubic spline kernel, fixed time step 1e-4 s (`cflMethod` 0),
Standard viscosity, no surface tension, no export, SPlisHSPlasH's default boundary handling
(Bender et al. 2019 volume maps). Prints, per run, the particles, steps, wall seconds of
stepping and particle-steps per second, then the medians and the ratio ours/theirs.

    python3 tests/bench/solver_vs_splishsplash.py \
        --python .peers-venv/bin/python --steps 300 --repeat 3 --threads 2

Only the stepping is timed on both sides: ours times its step loop itself (after seeding and
a first density pass); for SPlisHSPlasH a per-step callback (`setTimeStepCB`) stamps the
time after each step, and the first `--warmup` steps (which include the lazy start-up) are
left out. Start-up, boundary sampling / volume-map generation are not timed.

Not a test: the name has no `test_` prefix and everything runs under `__main__`.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap

from splash_scene import column, wall_box

# The damBreak set-up (cases/damBreak), in metres.
SPACING = 0.006
DT = 1e-4

# pysplishsplash 2.19.0's wheel vendors libGLdispatch but links the system libGLX, which then
# calls into the vendored copy and segfaults at import (__glDispatchInit, null function).
# Preloading the system libGLdispatch makes both resolve to one copy.
GL_DISPATCH_CANDIDATES = (
    "/lib/x86_64-linux-gnu/libGLdispatch.so.0",
    "/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0",
    "/usr/lib64/libGLdispatch.so.0",
)


def scene_json(box_obj):
    """SPlisHSPlasH scene equivalent to cases/damBreak at spacing 0.006 m."""
    return {
        "Configuration": {
            "particleRadius": SPACING / 2,
            "simulationMethod": 0,  # WCSPH
            "gravitation": [0, -9.81, 0],
            "timeStepSize": DT,
            "cflMethod": 0,  # fixed time step
            "kernel": 0,  # cubic spline
            "gradKernel": 0,  # cubic spline
            "numberOfStepsPerRenderUpdate": 1,
            "enableVTKExport": False,
            "enablePartioExport": False,
            "enableRigidBodyExport": False,
            "enableRigidBodyVTKExport": False,
            "enableStateExport": False,
            "enableAsyncExport": False,
            # WCSPH defaults, spelled out
            "stiffness": 50000,
            "exponent": 7,
            # no "boundaryHandlingMethod": SPlisHSPlasH's default (Bender2019 volume maps)
        },
        "Materials": [
            {
                "id": "Fluid",
                "density0": 1000,
                "viscosityMethod": 1,  # Standard
                "viscosity": 0.01,
                "surfaceTensionMethod": 0,  # none
            }
        ],
        "RigidBodies": [wall_box(box_obj)],
        "FluidBlocks": [column([0.0, 0.0, 0.0])],
    }


# Child program run with the pysplishsplash venv's python: argv = scene, steps, warmup, outdir.
DRIVER = textwrap.dedent(
    r"""
    import os, sys, time
    import pysplishsplash as sph
    scene, steps, warmup, outdir = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    base = sph.Exec.SimulatorBase()
    # stopAt far away: the callback ends the process after the timed steps
    base.init(sceneFile=scene, useCache=False, useGui=False, initialPause=False,
              outputDir=outdir, stopAt=1e3)
    stamps = []
    def cb():
        stamps.append(time.perf_counter())
        if len(stamps) == warmup + steps:
            sim = sph.Simulation.getCurrent()
            n = sim.getFluidModel(0).numActiveParticles()
            wall = stamps[-1] - stamps[warmup - 1]
            print("@@RESULT %d %d %.6f %s %s %s %.3e" % (
                n, steps, wall, sim.getSimulationMethod(), sim.getBoundaryHandlingMethod(),
                sim.getValueInt(sim.KERNEL_METHOD),
                sph.TimeManager.getCurrent().getTimeStepSize()), flush=True)
            sys.stdout.flush()
            # run()'s own shutdown in this build can segfault after the loop; we have what
            # we need, so leave without it
            os._exit(0)
    base.setTimeStepCB(cb)
    base.run()
    print("@@ERROR simulation ended after %d steps" % len(stamps), flush=True)
    sys.exit(3)
    """
)


def run_ours(exe, steps, threads):
    cmd = [exe, "--steps", str(steps), "--sizes", str(SPACING), "--threads", str(threads)]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        raise RuntimeError("ours failed (rc %d):\n%s" % (p.returncode, p.stdout[-3000:]))
    for line in p.stdout.splitlines():
        f = line.split()
        if len(f) == 6 and f[0] == str(SPACING):
            n, k, ms = int(f[1]), int(f[2]), float(f[4])
            wall = ms * k / 1e3
            return dict(n=n, steps=k, wall=wall, rate=n * k / wall, note="peak %s B/part." % f[5])
    raise RuntimeError("ours: no result row in output:\n%s" % p.stdout[-3000:])


def run_theirs(python, workdir, steps, warmup, threads, preload):
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    if preload:
        env["LD_PRELOAD"] = (preload + " " + env.get("LD_PRELOAD", "")).strip()
    outdir = os.path.join(workdir, "out")
    cmd = [python, os.path.join(workdir, "driver.py"), os.path.join(workdir, "scene.json"),
           str(steps), str(warmup), outdir]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       cwd=workdir, env=env)
    for line in p.stdout.splitlines():
        if line.startswith("@@RESULT"):
            f = line.split()
            n, k, wall = int(f[1]), int(f[2]), float(f[3])
            note = "method %s, boundary %s, kernel %s, dt %s" % (f[4], f[5], f[6], f[7])
            return dict(n=n, steps=k, wall=wall, rate=n * k / wall, note=note)
    raise RuntimeError("SPlisHSPlasH failed (rc %d):\n%s" % (p.returncode, p.stdout[-3000:]))


def find_box_obj(python):
    """UnitBox.obj shipped with the pysplishsplash wheel (<venv>/bin/data/models)."""
    code = ("import os,sys;print(os.path.join(os.path.dirname(sys.executable),"
            "'data','models','UnitBox.obj'))")
    path = subprocess.run([python, "-c", code], stdout=subprocess.PIPE, text=True).stdout.strip()
    if not os.path.isfile(path):
        raise RuntimeError("UnitBox.obj not found at %r (pysplishsplash package data)" % path)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ours", default="target/release/examples/solver_bench")
    ap.add_argument("--python", default=".peers-venv/bin/python",
                    help="python of a venv with pysplishsplash")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=2,
                    help="SPlisHSPlasH steps left out of the timing (at least 1)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--preload", default="auto",
                    help="library to LD_PRELOAD for pysplishsplash ('auto': the system "
                         "libGLdispatch if present, 'none': nothing)")
    a = ap.parse_args()
    a.warmup = max(1, a.warmup)
    if a.preload == "auto":
        a.preload = next((p for p in GL_DISPATCH_CANDIDATES if os.path.exists(p)), "")
    elif a.preload == "none":
        a.preload = ""

    try:
        load = os.getloadavg()[0]
    except OSError:
        load = float("nan")
    print("cpus %s, load average at start %.2f, threads %d, steps %d, repeat %d"
          % (os.cpu_count(), load, a.threads, a.steps, a.repeat))

    failed = False
    rows = {"ours": [], "SPlisHSPlasH": []}
    with tempfile.TemporaryDirectory(prefix="sph_vs_splish_") as wd:
        try:
            box = find_box_obj(a.python)
            with open(os.path.join(wd, "scene.json"), "w") as f:
                json.dump(scene_json(box), f, indent=1)
            with open(os.path.join(wd, "driver.py"), "w") as f:
                f.write(DRIVER)
        except Exception as e:  # noqa: BLE001
            print("SPlisHSPlasH set-up failed: %s" % e, file=sys.stderr)
            rows.pop("SPlisHSPlasH")
            failed = True
        for r in range(a.repeat):
            for tool in list(rows):
                try:
                    if tool == "ours":
                        res = run_ours(a.ours, a.steps, a.threads)
                    else:
                        res = run_theirs(a.python, wd, a.steps, a.warmup, a.threads, a.preload)
                except Exception as e:  # noqa: BLE001
                    print("%s, run %d: %s" % (tool, r + 1, e), file=sys.stderr)
                    failed = True
                    continue
                rows[tool].append(res)
                print("  run %d %-13s %8d particles %5d steps %8.2f s  %.3e p-steps/s  (%s)"
                      % (r + 1, tool, res["n"], res["steps"], res["wall"], res["rate"],
                         res["note"]), flush=True)

    print()
    print("%-13s %10s %7s %14s %16s" % ("tool", "particles", "steps", "wall s (med)",
                                         "p-steps/s (med)"))
    med = {}
    for tool, rs in rows.items():
        if not rs:
            print("%-13s %10s" % (tool, "FAILED"))
            continue
        med[tool] = statistics.median(x["rate"] for x in rs)
        print("%-13s %10d %7d %14.2f %16.3e" % (tool, rs[0]["n"], rs[0]["steps"],
                                                 statistics.median(x["wall"] for x in rs),
                                                 med[tool]))
    if "ours" in med and "SPlisHSPlasH" in med:
        print("ratio ours/SPlisHSPlasH (medians of particle-steps/s): %.2f"
              % (med["ours"] / med["SPlisHSPlasH"]))
    try:
        print("load average at end %.2f" % os.getloadavg()[0])
    except OSError:
        pass
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
