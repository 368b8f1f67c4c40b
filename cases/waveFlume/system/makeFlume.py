#!/usr/bin/env python3
"""Writes system/geometryDict, system/controlDict and system/sphDict of the wave flume for one
kh: a piston paddle (``motion { type rampedOscillating; }``) in a quasi-2-D flume of depth h, a
row of wave gauges (``interfaceHeight``) 0.5-1 wavelengths from the paddle, and a far end long
enough that the reflection from it does not return to any gauge within its measuring window.

    python3 system/makeFlume.py                 # the shipped case: kh = 1
    python3 system/makeFlume.py --kh 0.5        # another wave (Allrun-biesel runs 0.5, 1, 2)
    python3 system/makeFlume.py --kh 2 --dx 0.02 --end-time 1 --solver wcsph

Linear theory (the numbers are printed and written into the files' comments):
    omega^2 = g k tanh(kh)                      dispersion relation: k for T, or T for k
    H/S = 2 (cosh 2kh - 1)/(sinh 2kh + 2kh)    Biesel (1951), piston wavemaker, stroke S
    c_g = (omega/k) (1 + 2kh/sinh 2kh)/2       group velocity
The stroke is chosen for a target height H = --height h. The amplitude rises over two periods
(``ramp``); the wave front then travels at c_g, so a gauge at distance x from the paddle sees
the full wave from t_r + x/c_g on. The measuring window of each gauge, fixed here before any
run, is [t_r + x/c_g + T, (2 L_f - x)/c_g - T] (one period of margin at each end for the
spreading of the front; L_f the paddle-to-far-wall distance) cut at endTime, in whole periods.
L_f is chosen so that the farthest gauge (one wavelength) gets --periods whole periods, and
endTime ends that gauge's window.

Standard library only. The committed case files are the output of the default call; the
variables of the run are also written to system/waveParameters (read by sph-validate --biesel).
"""
import argparse
import math
import pathlib

G = 9.81
SYSTEM = pathlib.Path(__file__).resolve().parent
HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
  sphwater: SPH water in OpenFOAM-style cases
\\*---------------------------------------------------------------------------*/
FoamFile
{{
    version     2.0;
    format      ascii;
    class       dictionary;
    location    "system";
    object      {object};
}}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //
"""
FOOTER = "\n// ************************************************************************* //\n"
GAUGES = (0.5, 0.625, 0.75, 0.875, 1.0)    # gauge distances from the paddle, in wavelengths


def wavenumber(omega, h):
    """k of omega^2 = g k tanh(kh) (Newton on kh, from the deep-water guess)."""
    x = max(omega * omega * h / G, math.sqrt(omega * omega * h / G))
    for _ in range(100):
        f = x * math.tanh(x) - omega * omega * h / G
        d = math.tanh(x) + x / math.cosh(x) ** 2
        x -= f / d
    return x / h


def biesel(kh):
    """H/S of a piston wavemaker, Biesel (1951)."""
    return 2.0 * (math.cosh(2 * kh) - 1.0) / (math.sinh(2 * kh) + 2 * kh)


def group_velocity(kh, h):
    k = kh / h
    omega = math.sqrt(G * k * math.tanh(kh))
    return omega / k * 0.5 * (1.0 + 2 * kh / math.sinh(2 * kh))


def design(kh, h, dx, height, width, periods, ramp_periods):
    """Every number of the flume (a dict), lengths on the lattice of spacing dx."""
    k = kh / h
    omega = math.sqrt(G * k * math.tanh(kh))
    T = 2 * math.pi / omega
    L = 2 * math.pi / k
    cg = group_velocity(kh, h)
    ratio = biesel(kh)
    H = height * h
    S = H / ratio
    ramp = ramp_periods * T
    snap = lambda x: math.ceil(x / dx - 1e-9) * dx
    paddle_t = 3 * dx                             # the paddle plate, 3 spacings thick
    x_p = snap(paddle_t + 0.5 * S + 2 * dx)       # its wet face at rest, on a lattice plane
    # farthest gauge (x = L): window [t_r + L/cg + T, t_r + L/cg + (1 + periods) T] must end
    # before the reflection, (2 L_f - L)/cg - T
    t_end = ramp + L / cg + (1 + periods) * T
    lf = snap(0.5 * (cg * (t_end + T) + L))
    gauges = []
    for f in GAUGES:
        x = f * L
        t0 = ramp + x / cg + T
        t1 = min(t_end, (2 * lf - x) / cg - T)
        n = math.floor((t1 - t0) / T + 1e-9)
        gauges.append(dict(fraction=f, x=x_p + x, distance=x, t0=t0, t1=t0 + n * T, periods=n))
    return dict(kh=kh, h=h, dx=dx, k=k, omega=omega, T=T, L=L, cg=cg, biesel=ratio, H=H, S=S,
                amplitude=0.5 * S, ramp=ramp, x_p=x_p, paddle_t=paddle_t, lf=lf,
                length=x_p + lf, top=snap(1.5 * h), width=width * dx, t_end=t_end,
                gauges=gauges)


def geometry_dict(d):
    g = lambda x: f"{x:.6g}"
    return HEADER.format(object="geometryDict") + f"""// Wave flume, written by system/makeFlume.py --kh {g(d['kh'])} (edit that script, not this file).
// x along the flume, y up, z across; quasi-2-D: {round(d['width'] / d['dx'])} spacings wide between slip side walls.
// Linear theory: T = {d['T']:.4f} s, L = {d['L']:.4f} m, c_g = {d['cg']:.4f} m/s, Biesel H/S = {d['biesel']:.4f}.

depth           {g(d['h'])};     // m, still-water depth h
width           {g(d['width'])};
top             {g(d['top'])};
paddleFace      {g(d['x_p'])};   // m, the paddle's wet face at rest
length          {g(d['length'])};

domain
{{
    min     (0 0 0);
    max     ($length $top $width);
}}

fluid
{{
    water
    {{
        type        box;
        min         ($paddleFace 0 0);
        max         ($length $depth $width);
    }}
}}

obstacles
{{
    // a piston: a plate over the whole width and height, moving along x with stroke
    // S = 2 |amplitude| = {d['S'] * 1000:.3f} mm for H = {d['H'] * 1000:.2f} mm, its amplitude raised over {d['ramp'] / d['T']:g} periods
    paddle
    {{
        type        box;
        min         ({g(d['x_p'] - d['paddle_t'])} 0 0);
        max         ($paddleFace $top $width);
        motion
        {{
            type        rampedOscillating;
            amplitude   ({d['amplitude']:.6g} 0 0);   // m
            period      {d['T']:.6g};              // s
            ramp        {d['ramp']:.6g};              // s
        }}
    }}
}}
""" + FOOTER


def control_dict(d, end_time, every, write_interval):
    locs = "\n".join(f"            ({gg['x']:.6g} {d['h']:.6g} {0.5 * d['width']:.6g})"
                     f"   // {gg['fraction']:g} L from the paddle"
                     for gg in d["gauges"])
    return HEADER.format(object="controlDict") + f"""// Wave flume, written by system/makeFlume.py --kh {d['kh']:g}: gauges at 0.5-1 wavelengths from the
// paddle; each gauge's location is on the still-water level, so its hL is the elevation eta.

application     sph-solve;
startFrom       startTime;
startTime       0;
stopAt          endTime;
endTime         {end_time:.6g};     // s; the farthest gauge's measuring window ends here

deltaT          1e-3;
writeControl    adjustableRunTime;
writeInterval   {write_interval:.6g};
purgeWrite      0;
writeFormat     binary;
writePrecision  6;
timePrecision   6;
adjustTimeStep  yes;
maxCo           0.4;
maxDeltaT       {d['T'] / 200:.4g};   // s; T/200

functions
{{
    gauges
    {{
        type            interfaceHeight;    // postProcessing/gauges/0/height.dat
        writeInterval   {every};
        locations
        (
{locs}
        );
    }}
}}
""" + FOOTER


def sph_dict(d, solver):
    if solver == "dfsph":
        ps = "pressureSolver   { type dfsph; }\ndensityDiffusion { type none; }                     // DFSPH uses summation density"
    else:
        ps = "pressureSolver   { type wcsph; }\ndensityDiffusion { type fourtakas2019; delta 0.1; }"
    return HEADER.format(object="sphDict") + f"""// Wave flume, written by system/makeFlume.py ({solver}).

particleSpacing {d['dx']:.6g};         // m; h/{round(d['h'] / d['dx'])}, the wave height {d['H'] / d['dx']:.2g} spacings
supportFactor   2;

{ps}
kernel           {{ type cubicSpline; }}
equationOfState  {{ type tait; gamma 7; }}            // c = 10 sqrt(2 g h)
viscosity        {{ type artificial; alpha 0.01; }}  // small: it damps the waves
surfaceTension   {{ type none; }}
boundary         {{ type akinci2012; }}
wallFriction     {{ type slip; }}
timeIntegration  {{ type symplecticEuler; }}
""" + FOOTER


def parameters(d):
    lines = [f"{k} {v!r}" for k, v in d.items() if k != "gauges"]
    for i, gg in enumerate(d["gauges"]):
        lines.append(f"gauge{i} " + " ".join(f"{k}={v!r}" for k, v in gg.items()))
    return "# written by system/makeFlume.py; read by sph-validate --biesel\n" + "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--kh", type=float, default=1.0, help="k h of the wave (default 1)")
    ap.add_argument("--depth", type=float, default=0.3, help="still-water depth h [m] (0.3)")
    ap.add_argument("--dx", type=float, default=None, help="particle spacing [m] (h/15)")
    ap.add_argument("--height", type=float, default=0.1, help="target wave height H/h (0.1)")
    ap.add_argument("--width", type=int, default=3, help="flume width in spacings (3)")
    ap.add_argument("--periods", type=int, default=3,
                    help="whole periods in the farthest gauge's window (3)")
    ap.add_argument("--ramp", type=float, default=2.0, help="ramp in periods (2)")
    ap.add_argument("--solver", choices=["dfsph", "wcsph"], default="dfsph")
    ap.add_argument("--end-time", type=float, default=None, help="override endTime [s]")
    ap.add_argument("--every", type=int, default=None,
                    help="gauge rows every N steps (default: about T/200 apart)")
    ap.add_argument("--out", type=pathlib.Path, default=SYSTEM, help="system/ folder to write")
    a = ap.parse_args(argv)
    dx = a.dx if a.dx else a.depth / 15
    d = design(a.kh, a.depth, dx, a.height, a.width, a.periods, a.ramp)
    end = a.end_time if a.end_time is not None else d["t_end"]
    # DFSPH's step is maxDeltaT = T/200; WCSPH's the acoustic 0.4 dx/c, c = 10 sqrt(2 g h)
    dt = d["T"] / 200 if a.solver == "dfsph" else 0.4 * dx / (10 * math.sqrt(2 * G * a.depth))
    every = a.every if a.every else max(1, round(d["T"] / 200 / dt))
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "geometryDict").write_text(geometry_dict(d))
    (a.out / "controlDict").write_text(control_dict(d, end, every, min(d["T"], end)))
    (a.out / "sphDict").write_text(sph_dict(d, a.solver))
    (a.out / "waveParameters").write_text(parameters(d))
    print(f"kh {a.kh:g}: h {d['h']:g} m, T {d['T']:.4f} s, L {d['L']:.4f} m, c_g {d['cg']:.4f} m/s, "
          f"H/S {d['biesel']:.4f}, S {d['S'] * 1000:.2f} mm, H {d['H'] * 1000:.2f} mm, "
          f"flume {d['lf']:.3f} m past the paddle, endTime {end:.4g} s")
    for gg in d["gauges"]:
        print(f"  gauge {gg['fraction']:g} L at x = {gg['x']:.4f} m: window {gg['t0']:.3f}-{gg['t1']:.3f} s "
              f"({gg['periods']} periods)")


if __name__ == "__main__":
    main()
