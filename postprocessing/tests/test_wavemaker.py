"""sph-validate --biesel (sphpost.validation.wavemaker): Biesel's transfer function, the
dispersion relation, the height estimators on synthetic records, and the command on a
synthetic waveFlume run written by the case's own makeFlume.py."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from sphpost.commands import validate
from sphpost.validation import wavemaker as wm


def test_biesel_against_hand_values_and_limits():
    # kh = 1: 2 (cosh 2 - 1)/(sinh 2 + 2) = 2 (3.7621957 - 1)/(3.6268604 + 2)
    assert wm.biesel_ratio(1.0) == pytest.approx(2 * 2.7621957 / 5.6268604, rel=1e-7)
    assert wm.biesel_ratio(1.0) == pytest.approx(0.981789, abs=1e-6)
    # kh = 0.5: 2 (cosh 1 - 1)/(sinh 1 + 1) = 2 (0.5430806)/(2.1752012)
    assert wm.biesel_ratio(0.5) == pytest.approx(0.499338, abs=1e-6)
    # shallow water: H/S -> kh; deep water: H/S -> 2
    assert wm.biesel_ratio(1e-3) == pytest.approx(1e-3, rel=1e-3)
    assert wm.biesel_ratio(20.0) == pytest.approx(2.0, rel=1e-6)


def test_dispersion_relation_and_group_velocity():
    h, T = 0.3, 1.2591
    w = 2 * math.pi / T
    k = wm.wavenumber(w, h)
    assert w * w == pytest.approx(9.81 * k * math.tanh(k * h), rel=1e-12)
    assert k * h == pytest.approx(1.0, abs=1e-4)          # makeFlume's kh = 1 flume
    # c_g = c (1 + 2kh/sinh 2kh)/2: at kh = 1 exactly, n = (1 + 2/3.6268604)/2 = 0.7757205
    k1 = 1.0 / h
    c1 = math.sqrt(9.81 * k1 * math.tanh(1.0)) / k1
    assert wm.group_velocity(k1, h) / c1 == pytest.approx(0.7757205, abs=1e-6)
    # deep water: c_g = c/2; shallow: c_g = sqrt(g h)
    assert wm.group_velocity(100.0, 1.0) == pytest.approx(0.5 * math.sqrt(9.81 / 100.0), rel=1e-6)
    assert wm.group_velocity(1e-4, 1.0) == pytest.approx(math.sqrt(9.81), rel=1e-6)


def test_height_estimators_on_synthetic_records():
    T, H = 0.8, 0.03
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 6.0, 3000))               # uneven steps, as DFSPH writes
    w = 2 * math.pi / T
    eta = 0.002 + 0.5 * H * np.cos(w * t - 0.7)
    # a pure sine with an offset: both estimators give H
    assert wm.harmonic_height(t, eta, T, 2.0, 2.0 + 3 * T) == pytest.approx(H, rel=1e-6)
    assert wm.crest_trough_height(t, eta, T, 2.0, 2.0 + 3 * T) == pytest.approx(H, rel=2e-3)
    # a second harmonic (a Stokes wave's bound one) and noise leave the first harmonic alone;
    # the noise raises the crest-to-trough height, which the harmonic fit is built to avoid
    noisy = eta + 0.2 * 0.5 * H * np.cos(2 * (w * t - 0.7)) + rng.normal(0, 0.002, t.size)
    assert wm.harmonic_height(t, noisy, T, 2.0, 2.0 + 3 * T) == pytest.approx(H, rel=0.02)
    assert wm.crest_trough_height(t, noisy, T, 2.0, 2.0 + 3 * T) > 1.1 * H
    # half the height is half the height: a wrong factor 2 would fail here
    assert wm.harmonic_height(t, 0.5 * eta, T, 2.0, 4.4) == pytest.approx(H / 2, rel=1e-6)
    with pytest.raises(ValueError):
        wm.harmonic_height(t, eta, T, 7.0, 8.0)            # no samples in the window


def synthetic_run(tmp_path, name, kh, factor):
    """A waveFlume run folder: makeFlume.py's files for ``kh`` and a height.dat whose gauges
    record a progressive wave of height ``factor`` times Biesel's, with a noisy start."""
    run = tmp_path / name
    (run / "system").mkdir(parents=True)
    subprocess.run([sys.executable, str(REPO / "cases/waveFlume/system/makeFlume.py"),
                    "--kh", str(kh), "--out", str(run / "system")], check=True,
                   capture_output=True)
    par = wm.read_parameters(run / "system" / "waveParameters")
    H = factor * wm.biesel_ratio(kh) * par["S"]
    w, k = 2 * math.pi / par["T"], par["k"]
    t = np.arange(0.0, par["t_end"] + 1e-9, par["T"] / 200)
    lines = ["# Interface height [m]: hB above the floor, hL above the location"]
    for i, g in enumerate(par["gauges"]):
        lines.append(f"# Location {i} ({g['x']:.9g} {par['h']:.9g} 0.03)")
    lines.append("#  Time " + " ".join(f"hB{i} hL{i}" for i in range(len(par["gauges"]))))
    for tt in t:
        row = [f"{tt:.9g}"]
        for g in par["gauges"]:
            front = tt - par["ramp"] - g["distance"] / par["cg"]
            amp = 0.5 * H * (1.0 if front > 0 else 0.3)    # before the window: another height
            eta = amp * math.cos(k * g["distance"] - w * tt)
            row += [f"{par['h'] + eta:.9g}", f"{eta:.9g}"]
        lines.append(" ".join(row))
    out = run / "postProcessing" / "gauges" / "0"
    out.mkdir(parents=True)
    (out / "height.dat").write_text("\n".join(lines) + "\n")
    return run


def test_biesel_command_on_synthetic_runs(tmp_path, capsys):
    synthetic_run(tmp_path / "runs", "kh2", 2.0, 0.97)
    synthetic_run(tmp_path / "runs", "kh1", 1.0, 1.02)
    rc = validate.main([str(tmp_path / "runs"), "--biesel", "--max-biesel-error", "0.05"])
    out = capsys.readouterr().out
    assert rc == 0, out
    summary = (tmp_path / "runs/postProcessing/validation/biesel_summary.csv").read_text()
    rows = [ln.split(",") for ln in summary.splitlines()[1:]]
    assert [float(r[0]) for r in rows] == [1.0, 2.0]          # sorted by kh
    assert float(rows[0][6]) == pytest.approx(0.02, abs=1e-3)  # err of kh 1
    assert float(rows[1][6]) == pytest.approx(-0.03, abs=1e-3)
    assert "PASS" in out
    assert (tmp_path / "runs/postProcessing/validation/biesel.png").stat().st_size > 10_000
    # a run 10 % low fails the 5 % target
    synthetic_run(tmp_path / "low", "kh1", 1.0, 0.90)
    assert validate.main([str(tmp_path / "low"), "--biesel", "--max-biesel-error", "0.05"]) == 1
