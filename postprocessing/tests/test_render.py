"""Rendering scripts: images exist, have the right size, are not blank; videos
have the expected frame count.  Small sizes keep this fast on 2 cores."""
from __future__ import annotations

import re
import shutil
import sys

import numpy as np
import pytest

from sphpost.commands import compare_boundaries, render_particles, render_photoreal, render_surface
from sphpost.rendering import luxcore_scene
from helpers import assert_image_ok, mp4_frames

SIZE = (320, 240)


def test_render_particles_speed(synthetic_copy, capsys):
    rc = render_particles.main([str(synthetic_copy), "--size", *map(str, SIZE), "--frames", "0:11:5"])
    assert rc == 0, capsys.readouterr()
    out = synthetic_copy / "render" / "particles"
    for i in (0, 5, 10):
        assert_image_ok(out / f"particles_{i:04d}.png", SIZE)
    assert mp4_frames(synthetic_copy / "render" / "particles.mp4") == 3


@pytest.mark.parametrize("command,stem", [(render_particles, "particles"), (render_surface, "surface")])
def test_each_frame_of_a_series_is_its_own(synthetic_copy, tmp_path, capsys, command, stem):
    """The loop draws without rendering and renders once per frame: frame 10 of a run of
    three frames is pixel for pixel frame 10 rendered alone (a screenshot of the last
    render would show frame 5 again)."""
    import imageio.v3 as iio
    size = ["--size", *map(str, SIZE), "--no-video", "-q"]
    assert command.main([str(synthetic_copy), *size, "--frames", "0:11:5",
                         "--out", str(tmp_path / "run")]) == 0, capsys.readouterr()
    assert command.main([str(synthetic_copy), *size, "--frames", "10",
                         "--out", str(tmp_path / "alone")]) == 0, capsys.readouterr()
    name = f"{stem}_0010.png"
    in_run, alone = (iio.imread(tmp_path / d / name) for d in ("run", "alone"))
    before = iio.imread(tmp_path / "run" / f"{stem}_0005.png")
    differing = int((in_run != alone).any(axis=-1).sum())
    print(f"{stem}: frame 10 in the run against alone: {differing} pixels differ (expected 0); "
          f"against frame 5: {int((in_run != before).any(axis=-1).sum())}")
    assert differing == 0
    assert (in_run != before).any(), "frames 5 and 10 of the synthetic case differ"


def test_render_particles_pressure(synthetic_copy):
    rc = render_particles.main([str(synthetic_copy), "--field", "pressure", "--size", "240", "180",
                                "--frames", "2", "--no-video"])
    assert rc == 0
    assert_image_ok(synthetic_copy / "render" / "particles" / "particles_0002.png", (240, 180))
    assert not (synthetic_copy / "render" / "particles.mp4").exists()


def test_render_particles_bad_case(tmp_path, capsys):
    assert render_particles.main([str(tmp_path)]) == 1
    assert "error" in capsys.readouterr().err


def test_render_surface(synthetic_copy, capsys):
    rc = render_surface.main([str(synthetic_copy), "--size", *map(str, SIZE), "--frames", "0:11:5"])
    assert rc == 0, capsys.readouterr()
    out = synthetic_copy / "render" / "surface"
    for i in (0, 5, 10):
        assert_image_ok(out / f"surface_{i:04d}.png", SIZE)
    assert mp4_frames(out / "surface.mp4") == 3


def test_render_surface_side_by_side(make_synthetic, capsys):
    case = make_synthetic("sbs", extra_surfaces=("surfaceIsotropic",), times=[0.0, 0.05, 0.1])
    rc = render_surface.main([str(case), "--side-by-side", "surfaceIsotropic", "surface",
                              "--size", "480", "200"])
    assert rc == 0, capsys.readouterr()
    out = case / "render" / "surface"
    for i in range(3):
        assert_image_ok(out / f"surfaceIsotropic_vs_surface_{i:04d}.png", (480, 200))
    assert mp4_frames(out / "surfaceIsotropic_vs_surface.mp4") == 3


def test_compare_boundaries(synthetic_case, tmp_path, capsys):
    cases = []
    for name in ("elastic", "inelastic", "damped"):
        shutil.copytree(synthetic_case, tmp_path / name)
        cases.append(str(tmp_path / name))
    rc = compare_boundaries.main([*cases, "--labels", "elastic", "inelastic", "damped",
                                  "--size", "480", "160", "--frames", "0:3"])
    assert rc == 0, capsys.readouterr()
    out = tmp_path / "render" / "compare_boundaries"
    for i in range(3):
        assert_image_ok(out / f"compare_{i:04d}.png", (480, 160))
    assert mp4_frames(out / "compare_boundaries.mp4") == 3


def test_photoreal_without_pyluxcore(synthetic_copy, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pyluxcore", None)  # makes `import pyluxcore` fail
    rc = render_photoreal.main([str(synthetic_copy), "--size", "64", "48"])
    assert rc == 1
    assert "setup_venv.sh --photoreal" in capsys.readouterr().err


def test_photoreal_scene_files(synthetic_copy):
    rc = render_photoreal.main([str(synthetic_copy), "--frames", "3", "--scene-only"])
    assert rc == 0
    out = synthetic_copy / "render" / "photoreal"
    scn = (out / "frame_0003.scn").read_text()
    cfg = (out / "frame_0003.cfg").read_text()
    assert "interiorior = 1.333" in scn and '"water_0003.ply"' in scn and "metal2" in scn
    assert 'scene.file = "frame_0003.scn"' in cfg and "photongi.caustic.enabled = 1" in cfg
    assert 'volume.interior = "water_vol"' in scn and "scene.lights.sun.relsize = 4" in scn
    assert "path.clamping.variance.maxvalue = 100000" in cfg
    for ply in ("water_0003.ply", "tank.ply", "tank_floor.ply", "obstacles.ply", "ground.ply"):
        assert (out / ply).stat().st_size > 100


def test_photoreal_camera_frames_view_box(synthetic_case):
    """The camera sees the whole view box, and the view box is capped by --view-height."""
    from sphpost.readers.case import Case

    geo = Case(synthetic_case).geometry
    lo, hi = luxcore_scene.view_box(geo)
    top = max(f.max[1] for f in geo.fluid)
    assert hi[1] == pytest.approx(min(geo.domain.max[1], geo.domain.min[1] + 1.5 * top))
    lo2, hi2 = luxcore_scene.view_box(geo, view_height=0.05)
    assert hi2[1] == pytest.approx(geo.domain.min[1] + 0.05)
    w, h, fov = 640, 360, 35.0
    orig, target = luxcore_scene.camera((lo, hi), w, h, fov, 0.0, 30.0)
    d = (target - orig) / np.linalg.norm(target - orig)
    r = np.cross(d, [0, 1, 0]); r /= np.linalg.norm(r)
    u = np.cross(r, d)
    th = np.tan(np.radians(fov) / 2)
    tv = th * h / w
    for x in (lo[0], hi[0]):
        for y in (lo[1], hi[1]):
            for z in (lo[2], hi[2]):
                v = np.array([x, y, z]) - orig
                depth = v @ d
                assert depth > 0
                assert abs(v @ r) / depth <= th * 1.0001 and abs(v @ u) / depth <= tv * 1.0001


def test_photoreal_render(synthetic_copy, capsys):
    pytest.importorskip("pyluxcore")
    rc = render_photoreal.main([str(synthetic_copy), "--frames", "10", "--size", "64", "48",
                                "--halttime", "5", "--photons", "100000"])
    assert rc == 0, capsys.readouterr()
    out = synthetic_copy / "render" / "photoreal"
    assert_image_ok(out / "frame_0010.png", (64, 48), min_std=3.0, min_colours=8)
    assert (out / "frame_0010.scn").is_file() and (out / "frame_0010.cfg").is_file()


@pytest.mark.solver
def test_solved_case_renders(solved_case, tmp_path):
    out = tmp_path / "particles"
    assert render_particles.main([str(solved_case), "--size", *map(str, SIZE), "--frames", "-1",
                                  "--out", str(out)]) == 0
    assert_image_ok(out / "particles_0003.png", SIZE)
    assert mp4_frames(tmp_path / "particles.mp4") == 1
    out = tmp_path / "surface"
    assert render_surface.main([str(solved_case), "--size", *map(str, SIZE), "--frames", "-1",
                                "--out", str(out), "--zoom", "1.5"]) == 0
    assert_image_ok(out / "surface_0003.png", SIZE)


@pytest.mark.solver
def test_solved_case_side_by_side(solved_case, tmp_path, capsys):
    """The real isotropic and anisotropic series rendered next to each other."""
    rc = render_surface.main([str(solved_case), "--side-by-side", "surfaceIsotropic", "surface",
                              "--size", "480", "200", "--frames", "0,-1", "--out", str(tmp_path),
                              "--titles", "isotropic", "anisotropic"])
    assert rc == 0, capsys.readouterr()
    for i in (0, 3):
        assert_image_ok(tmp_path / f"surfaceIsotropic_vs_surface_{i:04d}.png", (480, 200))
    assert mp4_frames(tmp_path / "surfaceIsotropic_vs_surface.mp4") == 2


@pytest.mark.solver
def test_solved_case_photoreal(solved_case, tmp_path, capsys):
    """The real PLY through LuxCore (tiny and short; only where pyluxcore imports)."""
    pytest.importorskip("pyluxcore")
    rc = render_photoreal.main([str(solved_case), "--frames", "-1", "--size", "64", "36",
                                "--halttime", "6", "--photons", "50000", "--out", str(tmp_path)])
    assert rc == 0, capsys.readouterr()
    assert_image_ok(tmp_path / "frame_0003.png", (64, 36), min_std=3.0, min_colours=8)
    assert (tmp_path / "water_0003.ply").stat().st_size > 1000


class FakeLux:
    """Stands in for pyluxcore: writes a PNG of the cfg's film size and counts the renders."""

    def __init__(self):
        self.rendered: list[str] = []

    def __call__(self, _pyluxcore, cfg, verbose=False):
        import imageio.v3 as iio

        text = cfg.read_text()
        w = int(re.search(r"film.width = (\d+)", text).group(1))
        h = int(re.search(r"film.height = (\d+)", text).group(1))
        png = re.search(r'film.outputs.0.filename = "([^"]+)"', text).group(1)
        img = np.zeros((h, w, 3), dtype=np.uint8)
        img[..., 0] = len(self.rendered) * 20
        iio.imwrite(cfg.parent / png, img)
        self.rendered.append(cfg.name)
        return 0.0


@pytest.fixture()
def fake_lux(monkeypatch):
    fake = FakeLux()
    monkeypatch.setattr(render_photoreal, "have_pyluxcore", lambda: True)
    monkeypatch.setattr(render_photoreal, "import_pyluxcore", lambda: object())
    monkeypatch.setattr(render_photoreal, "render", fake)
    return fake


def test_photoreal_parts_resume_and_movie(synthetic_copy, fake_lux, capsys):
    base = [str(synthetic_copy), "--frames", "0:6", "--size", "64", "48"]
    out = synthetic_copy / "render" / "photoreal"
    assert render_photoreal.main(base + ["--part", "0/2"]) == 0
    assert fake_lux.rendered == ["frame_0000.cfg", "frame_0002.cfg", "frame_0004.cfg"]
    assert "3 of 6 frames not rendered yet" in capsys.readouterr().out
    assert not (out / "photoreal.mp4").exists()
    assert render_photoreal.main(base + ["--part", "1/2"]) == 0
    assert fake_lux.rendered[3:] == ["frame_0001.cfg", "frame_0003.cfg", "frame_0005.cfg"]
    assert mp4_frames(out / "photoreal.mp4") == 6
    # a rerun renders nothing; a PNG cut short by a kill, or a changed setting, renders again
    (out / "frame_0003.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert render_photoreal.main(base) == 0
    assert fake_lux.rendered[6:] == ["frame_0003.cfg"]
    assert "up to date, skipped" in capsys.readouterr().out
    assert render_photoreal.main(base + ["--halttime", "9", "--frames", "1"]) == 0
    assert fake_lux.rendered[7:] == ["frame_0001.cfg"]
    capsys.readouterr()
    assert render_photoreal.main(base + ["--frames", "1", "--halttime", "9", "--force", "-q"]) == 0
    assert fake_lux.rendered[8:] == ["frame_0001.cfg"] and capsys.readouterr().out == ""


@pytest.mark.parametrize("part", ["2/2", "1", "a/b", "0/0"])
def test_photoreal_bad_part(synthetic_copy, fake_lux, capsys, part):
    assert render_photoreal.main([str(synthetic_copy), "--part", part]) == 1
    assert "--part" in capsys.readouterr().err and fake_lux.rendered == []


def test_side_by_side(tmp_path, capsys):
    import imageio.v3 as iio

    from sphpost.commands import side_by_side

    for name, frames, (h, w) in (("a", range(0, 4), (40, 60)), ("b", range(1, 5), (30, 50))):
        (tmp_path / name).mkdir()
        for k in frames:
            img = np.zeros((h, w, 3), dtype=np.uint8)
            img[:, : 10 * k] = 200
            iio.imwrite(tmp_path / name / f"frame_{k:04d}.png", img)
    mp4 = tmp_path / "ab.mp4"
    rc = side_by_side.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(mp4),
                            "--labels", "A", "B", "--png", str(tmp_path / "png")])
    assert rc == 0, capsys.readouterr()
    assert mp4_frames(mp4) == 3  # frames 1..3 are on both sides
    img = iio.imread(tmp_path / "png" / "side_by_side_0002.png")
    assert img.shape[:2] == (40 + 28, 60 + 50)  # the taller side plus the label strip
    assert "2 frame(s) only on one side" in capsys.readouterr().out
    (tmp_path / "c").mkdir()
    iio.imwrite(tmp_path / "c" / "frame_0009.png", np.zeros((4, 4, 3), dtype=np.uint8))
    assert side_by_side.main([str(tmp_path / "a"), str(tmp_path / "c"), "-o", str(mp4)]) == 1
    assert "no frame number in common" in capsys.readouterr().err
    assert side_by_side.main([str(tmp_path / "a"), str(tmp_path / "none"), "-o", str(mp4)]) == 1


def test_render_quiet_and_progress(synthetic_copy, capsys):
    rc = render_particles.main([str(synthetic_copy), "--size", "64", "48", "--frames", "0:3",
                                "--no-video"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "[1/3] frame 0" in out and "[3/3] frame 2" in out and "left)" in out
    rc = render_particles.main([str(synthetic_copy), "--size", "64", "48", "--frames", "0:3",
                                "--no-video", "-q"])
    assert rc == 0 and capsys.readouterr().out == ""


def test_no_frames_selected_is_an_error(synthetic_copy, capsys):
    assert render_particles.main([str(synthetic_copy), "--frames", "99"]) == 1
    assert "no frames selected (11 in the series, --frames 99)" in capsys.readouterr().err
    assert render_surface.main([str(synthetic_copy), "--frames", "5:5"]) == 1
    assert "no frames selected" in capsys.readouterr().err
