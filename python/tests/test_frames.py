"""One frame, one path: each kind of shot a TD farms — a plate sequence, a moving camera over a
plate, a keyed shot rendered with its solved fields, a shimmer shot, a dispersion frame —
gives the same frames from `mirage render --frames`, from `mirage.farm.render_frames` (local
processes, one and two frames a task) and from `Scene.render(frame=…)`."""

import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import mirage
from mirage.farm import render_frames

from test_mirage import EXAMPLES, cli

SIZE = ["--width", "40", "--height", "24", "--spp", "1"]
OPTIONS = dict(width=40, height=24, spp=1)


def tinted_plates(tmp_path: pathlib.Path) -> pathlib.Path:
    """`plate-road.toml` over a sequence of three tinted copies of its photograph."""
    photo = mirage.read_image(EXAMPLES / "plate-road.jpg")
    for f, tint in enumerate([(1.0, 0.4, 0.4), (0.4, 1.0, 0.4), (0.4, 0.4, 1.0)], start=1):
        planes = {"rgb": (photo * np.array(tint, dtype=np.float32)).astype(np.float32)}
        mirage.write_exr(tmp_path / f"plate.{f:04}.exr", planes)
    text = (EXAMPLES / "plate-road.toml").read_text()
    text = text.replace('image = "plate-road.jpg"', 'image = "plate.####.exr"')
    scene = tmp_path / "plates.toml"
    scene.write_text(text)
    return scene


def moving_plate(tmp_path: pathlib.Path) -> pathlib.Path:
    """`plate-road.toml` seen by a camera that dollies and pans over frames 1–3."""
    shutil.copy(EXAMPLES / "plate-road.jpg", tmp_path / "plate-road.jpg")
    text = (EXAMPLES / "plate-road.toml").read_text() + """
[[camera_path]]
frame = 1
position = [0.0, 1.5, 0.0]
look_at = [0.0, 1.2, 500.0]

[[camera_path]]
frame = 3
position = [0.6, 1.6, 20.0]
look_at = [8.0, 1.2, 500.0]
"""
    scene = tmp_path / "dolly.toml"
    scene.write_text(text)
    return scene


def cli_render(scene: pathlib.Path, frames: str, out: pathlib.Path, *flags: str) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([cli(), "render", str(scene), "--frames", frames, "--out", str(out), *SIZE,
                    *flags], capture_output=True, check=True)


def frames_agree(tmp_path, scene, frames, flags=(), farm=None, render=None):
    """The command line's EXRs, the farm's at chunks 1 and 2, and `Scene.render`'s arrays."""
    theirs = tmp_path / "cli" / "f.####.exr"
    cli_render(scene, f"{frames[0]}-{frames[-1]}", theirs, *flags)
    for chunk in (1, 2):
        ours = tmp_path / f"farm{chunk}" / "f.####.exr"
        ours.parent.mkdir()
        paths = render_frames(scene, frames, ours, chunk=chunk, **OPTIONS, **(farm or {}))
        assert [pathlib.Path(p).name for p in paths] == [f"f.{f:04}.exr" for f in frames]
        for f in frames:
            name = f"f.{f:04}.exr"
            assert (ours.parent / name).read_bytes() == (theirs.parent / name).read_bytes(), \
                (chunk, name)
    s = mirage.Scene.load(scene)
    for f in frames:
        rgba = s.render(frame=f, **OPTIONS, **(render(s, f) if render else {}))["rgba"]
        exr = mirage.read_exr(theirs.parent / f"f.{f:04}.exr")
        for k, c in enumerate("RGB"):
            assert np.array_equal(exr[c], rgba[..., k]), (f, c)
    return [mirage.read_image(theirs.parent / f"f.{f:04}.exr") for f in frames]


def test_a_plate_sequence_shows_each_frames_own_photograph(tmp_path):
    images = frames_agree(tmp_path, tinted_plates(tmp_path), [1, 2, 3])
    # Tinted red, green, blue: each frame's strongest channel is its own photograph's.
    means = [img.reshape(-1, 3).mean(axis=0) for img in images]
    assert [int(np.argmax(m)) for m in means] == [0, 1, 2], means


def test_a_moving_camera_over_a_plate_projects_each_frame_from_its_camera(tmp_path):
    images = frames_agree(tmp_path, moving_plate(tmp_path), [1, 2, 3])
    assert not np.array_equal(images[0], images[2])


def test_a_keyed_shot_renders_its_solved_fields(tmp_path):
    scene = EXAMPLES / "sea-rising.toml"
    s = mirage.Scene.load(scene)
    solved = {sol.frame: sol.params for sol in s.solve_frames(20, 22)}
    images = frames_agree(tmp_path, scene, [20, 21, 22], flags=["--solve"],
                          farm={"solve": True}, render=lambda _, f: {"params": solved[f]})
    assert not np.array_equal(images[0], images[2])
    # And from the sequence's saved solutions, solved once (`--params`).
    saved = tmp_path / "solved.json"
    out = subprocess.run([cli(), "solve", str(scene), "--frames", "20-22", "--json"],
                         capture_output=True, check=False, text=True).stdout
    saved.write_text(out)
    ours = tmp_path / "saved" / "f.####.exr"
    ours.parent.mkdir()
    render_frames(scene, [20, 21, 22], ours, chunk=2, params=saved, **OPTIONS)
    for f in (20, 21, 22):
        name = f"f.{f:04}.exr"
        assert (ours.parent / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_a_shimmer_shot_moves_with_each_frames_time(tmp_path):
    images = frames_agree(tmp_path, EXAMPLES / "demo-road.toml", [1, 2, 3])
    assert not np.array_equal(images[0], images[1])


def test_a_dispersion_frame_traces_each_channel_at_its_wavelength(tmp_path):
    scene = EXAMPLES / "demo-sunset.toml"
    frames_agree(tmp_path, scene, [1], flags=["--dispersion"], farm={"dispersion": True},
                 render=lambda _, f: {"dispersion": True})
    # A model without a wavelength is refused, as the command line refuses it.
    with pytest.raises(ValueError, match="dispersion"):
        mirage.Scene.load(EXAMPLES / "demo-road.toml").render(dispersion=True, **OPTIONS)


def test_farming_from_a_script_without_a_main_guard_says_what_to_add(tmp_path):
    script = tmp_path / "farm_it.py"
    script.write_text(
        "from mirage.farm import render_frames\n"
        f"render_frames({str(EXAMPLES / 'demo-road.toml')!r}, '1-2', "
        f"{str(tmp_path / 'f.####.exr')!r}, width=8, height=8, spp=1)\n"
    )
    import sys
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode != 0
    assert 'if __name__ == "__main__":' in run.stderr, run.stderr[-2000:]
