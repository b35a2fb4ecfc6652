"""The Python package against independent expectations: the command line's own output, hand
computations of the field, the camera's geometry, and a round trip through files."""

import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import mirage

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def cli():
    """The `mirage` binary the test script built (MIRAGE_BIN), for side-by-side runs."""
    path = os.environ.get("MIRAGE_BIN")
    if not path:
        pytest.fail("MIRAGE_BIN must name the mirage binary (scripts/test.sh sets it)")
    return path


def sea():
    return mirage.Scene.load(EXAMPLES / "sea-superior.toml")


def test_a_scene_reads_its_model_params_and_pairs():
    s = sea()
    assert s.model == "logistic"
    assert set(s.params) == {
        "n_bg", "n_inv", "n_hotspot", "h_ciso", "a_bg", "a_inv", "a_hotspot", "k_s",
    }
    names = [p.name for p in s.pairs]
    assert names == ["ship lifted", "buoy anchor"]
    assert not s.pairs[0].anchor and s.pairs[1].anchor
    again = mirage.Scene.from_toml(s.to_toml(), base_dir=str(EXAMPLES))
    assert again.params == s.params


def test_the_solution_is_the_command_lines_json_but_for_its_time():
    s = sea()
    sol = s.solve()
    assert sol.converged and sol.termination == "converged"
    assert sol.stopped_by == "met" and sol.model == "logistic"
    assert sol.max_residual_m < 1e-3
    assert all(p.met for p in sol.pairs)
    assert sol.physical["plausible"] is True
    ours = json.loads(sol.to_json())
    out = subprocess.run(
        [cli(), "solve", str(EXAMPLES / "sea-superior.toml"), "--json"],
        capture_output=True, text=True, check=True,
    )
    theirs = json.loads(out.stdout)
    for d in (ours, theirs):
        d.pop("solve_ms")
        d.pop("scene")
    assert ours == theirs


def test_an_unmeetable_lift_is_held_back_by_a_limit():
    s = sea()
    pairs = s.pairs
    pairs[0] = mirage.Pair(pairs[0].source, [0.0, 150.0, 3000.0], "too high")
    s.pairs = pairs
    sol = s.solve()
    assert not sol.converged
    assert sol.physical["plausible"] is True
    assert sol.physical["binding"], sol.physical


def test_bad_input_raises_scene_error_with_its_location(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera]\nposition = [0.0, 2.0]\n")
    with pytest.raises(mirage.SceneError) as e:
        mirage.Scene.load(bad)
    assert isinstance(e.value, ValueError)
    assert e.value.path == str(bad)
    assert e.value.line == 2
    assert e.value.field == "camera.position"  # table and key, as every other error names it
    assert e.value.column == 12
    assert str(bad) in str(e.value)
    s = sea()
    with pytest.raises(mirage.SceneError) as e:
        s.pairs = [mirage.Pair([0.0, -5.0, 100.0], [0.0, 1.0, 100.0])]
    assert "pairs[0].source" in e.value.field
    # A pair set from Python has no line in the file: the error names the field alone.
    assert e.value.line is None and ":0:" not in str(e.value), str(e.value)
    with pytest.raises(mirage.SceneError):
        s.params = {"k_s": 1.0}


def test_the_index_matches_eq_4_3_written_out():
    s = sea()
    p = dict(s.params, n_bg=1.5, n_inv=0.7, n_hotspot=0.4, h_ciso=12.0, a_bg=80.0,
             a_inv=2.0, a_hotspot=0.5, k_s=2.5e-4)
    heights = np.array([0.0, 0.4, 3.0, 12.0, 50.0])
    pts = np.stack([np.zeros_like(heights), heights, np.full_like(heights, 100.0)], axis=1)
    n = mirage.refractive_index(s, pts, params=p)

    def f(level, k, x0, h):
        return level / (1.0 + math.exp((x0 - h) / k))

    for h, got in zip(heights, n):
        want = 2.5e-4 / 2.6 * (f(1.5, 80.0, 0.0, h) + f(0.7, -2.0, 12.0, h)
                               + f(0.4, 0.5, 0.0, h)) + 1.0
        assert abs(got - want) < 1e-15
    # The gradient points up, by the central difference of n.
    g = mirage.index_gradient(s, pts, params=p)
    dh = 1e-4
    up = mirage.refractive_index(s, pts + [0.0, dh, 0.0], params=p)
    down = mirage.refractive_index(s, pts - [0.0, dh, 0.0], params=p)
    np.testing.assert_allclose(g[:, 1], (up - down) / (2 * dh), rtol=1e-5, atol=1e-12)
    assert np.all(g[:, 0] == 0.0) and np.all(g[:, 2] == 0.0)


def test_projection_puts_the_look_at_point_in_the_middle():
    s = sea()
    # The sea camera looks at [0, 4, 3000] from [0, 2, 0], 1280 × 720.
    assert "look_at  = [0.0, 4.0, 3000.0]" in s.to_toml()
    xy = s.project(np.array([[0.0, 4.0, 3000.0], [0.0, 2.0, -10.0]]))
    np.testing.assert_allclose(xy[0], [640.0, 360.0], atol=1e-9)
    assert np.all(np.isnan(xy[1]))


def test_projection_at_a_frame_follows_the_camera_path_and_the_lens_shift():
    text = (
        "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\nfov_y_deg = 10.0\n"
        "width = 200\nheight = 100\nshift_y = 0.1\n[atmosphere]\nmodel = \"logistic\"\n"
        "[[camera_path]]\nframe = 1\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\n"
        "[[camera_path]]\nframe = 11\nposition = [10.0, 2.0, 0.0]\nlook_at = [10.0, 2.0, 100.0]\n"
    )
    s = mirage.Scene.from_toml(text)
    # Half-way the camera is at x = 5, so a point straight ahead of it lands on the axis,
    # which the shift puts 0.1 × 200 = 20 rows below the middle.
    xy = s.project(np.array([[5.0, 2.0, 50.0]]), frame=6)
    np.testing.assert_allclose(xy[0], [100.0, 70.0], atol=1e-9)
    assert abs(s.project(np.array([[5.0, 2.0, 50.0]]))[0][0] - 100.0) > 1.0


def test_a_keyed_shot_solves_frame_by_frame_as_the_command_line_does():
    s = mirage.Scene.load(EXAMPLES / "sea-rising.toml")
    frames = s.solve_frames(1, 48)
    assert [f.frame for f in frames] == list(range(1, 49))
    assert all(f.converged for f in frames)
    out = subprocess.run(
        [cli(), "solve", str(EXAMPLES / "sea-rising.toml"), "--frames", "24-25", "--json"],
        capture_output=True, check=True,
    )
    cli_frames = json.loads(out.stdout)
    assert [f["params"] for f in cli_frames] == [frames[23].params, frames[24].params]
    with pytest.raises(ValueError):
        s.solve_frames(5, 1)


def test_traces_are_the_pairs_paths_and_lines_of_sight():
    s = sea()
    sol = s.solve()
    paths = s.trace(params=sol.params, rays=5)
    kinds = [p.kind for p in paths]
    assert kinds.count("light") == 2 and kinds.count("sight") == 2
    assert kinds.count("fan") == 5
    light = [p for p in paths if p.kind == "light" and p.pair == 0][0]
    pts = light.points
    assert pts.dtype == np.float64 and pts.shape[1] == 3
    # The solved path passes through the ship's source: the distance from the source to
    # the path's chords, which cut the curve between the adaptive steps by millimetres.
    src = np.array(s.pairs[0].source)
    a, b = pts[:-1], pts[1:]
    t = np.clip(np.sum((src - a) * (b - a), axis=1) / np.sum((b - a) ** 2, axis=1), 0.0, 1.0)
    closest = a + (b - a) * t[:, None]
    assert np.min(np.linalg.norm(closest - src, axis=1)) < 0.02
    assert np.allclose(pts[0], [0.0, 2.0, 0.0])


def test_a_render_holds_the_command_lines_planes_bit_for_bit(tmp_path):
    s = mirage.Scene.load(EXAMPLES / "demo-road.toml")
    calls = []
    planes = s.render(width=48, height=27, spp=1, aovs=("depth", "stmap"),
                      progress=lambda done, total: calls.append((done, total)))
    rgba, depth, stmap = planes["rgba"], planes["depth"], planes["stmap"]
    assert rgba.shape == (27, 48, 4) and rgba.dtype == np.float32
    assert depth.shape == (27, 48) and stmap.shape == (27, 48, 4)
    assert np.all(np.isfinite(rgba)) and np.all(rgba[..., 3] == 1.0)
    # Rows finish on several threads, so their reports may arrive out of order; every row
    # is reported, the last count being all of them.
    assert calls and max(calls) == (27, 27) and all(t == 27 for _, t in calls)
    out = tmp_path / "road.exr"
    subprocess.run(
        [cli(), "render", str(EXAMPLES / "demo-road.toml"), "--width", "48", "--height", "27",
         "--spp", "1", "--aov", "depth", "--aov", "stmap", "--out", str(out)],
        capture_output=True, check=True,
    )
    theirs = mirage.read_exr(out)
    for k, c in enumerate("RGB"):
        assert np.array_equal(theirs[c], rgba[..., k]), c
    assert np.array_equal(mirage.read_image(out), rgba[..., :3])
    their_depth = mirage.read_exr(tmp_path / "road.depth.exr")
    assert np.array_equal(their_depth["Z"], depth)
    their_stmap = mirage.read_exr(tmp_path / "road.stmap.exr")
    for k, c in enumerate("RGBA"):
        assert np.array_equal(their_stmap[c], stmap[..., k]), c
    # Our own writer round-trips through the reader.
    mirage.write_exr(tmp_path / "ours.exr", {"rgba": rgba, "depth": depth})
    ours = mirage.read_exr(tmp_path / "ours.exr")
    assert np.array_equal(ours["A"], rgba[..., 3]) and np.array_equal(ours["depth.Z"], depth)


def test_warping_by_the_identity_stmap_gives_the_image_back():
    h, w = 9, 16
    rng = np.random.default_rng(3)
    image = rng.random((h, w, 3), dtype=np.float32)
    ys, xs = np.mgrid[0:h, 0:w]
    # An STMap's (u, v) of pixel centres: u = (x + 0.5)/w, v = 1 − (y + 0.5)/h (origin at
    # the bottom left, as Nuke's).
    u = (xs + 0.5) / w
    v = 1.0 - (ys + 0.5) / h
    stmap = np.stack([u, v, np.zeros_like(u), np.ones_like(u)], axis=2).astype(np.float32)
    out = mirage.warp(image, stmap)
    assert out.shape == (h, w, 4)
    np.testing.assert_allclose(out[..., :3], image, atol=1e-5)
    assert np.all(out[..., 3] == 1.0)
    # A map of another size is refused, as `mirage warp` refuses it, unless resampling.
    big = np.repeat(np.repeat(image, 2, axis=0), 2, axis=1)
    with pytest.raises(ValueError, match="16×9 but the plate is 32×18"):
        mirage.warp(big, stmap)
    assert mirage.warp(big, stmap, resample=True).shape == (h, w, 4)
    # A picture passed as the map is refused: its red does not grow along rows.
    with pytest.raises(ValueError, match="not an STMap"):
        mirage.warp(image, np.concatenate([image, np.ones((h, w, 1), np.float32)], axis=2))


def test_writing_a_nan_is_refused_and_writes_nothing(tmp_path):
    bad = np.zeros((4, 4, 4), dtype=np.float32)
    bad[1, 1, 0] = np.nan
    with pytest.raises(ValueError):
        mirage.write_exr(tmp_path / "nan.exr", {"rgba": bad})
    assert not (tmp_path / "nan.exr").exists()
    with pytest.raises(mirage.RenderError):
        mirage.read_image(tmp_path / "missing.exr")


def test_a_render_in_a_thread_lets_python_run():
    import threading
    s = mirage.Scene.load(EXAMPLES / "demo-road.toml")
    ticks = []
    done = threading.Event()

    def work():
        s.render(width=320, height=180, spp=2)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks.append(1)
        done.wait(0.005)
    t.join()
    # The main thread ran while the render held no GIL.
    assert len(ticks) > 5


def cli_frames(tmp_path, frames):
    """The road demo's shimmering frames as `mirage render --frames` writes them."""
    out = tmp_path / "cli" / "f.####.exr"
    out.parent.mkdir()
    subprocess.run(
        [cli(), "render", str(EXAMPLES / "demo-road.toml"), "--frames", frames, "--width", "40",
         "--height", "24", "--spp", "1", "--aov", "stmap", "--out", str(out)],
        capture_output=True, check=True,
    )
    return out.parent


def test_frames_on_local_processes_are_the_command_lines_files(tmp_path):
    from mirage.farm import parse_frames, render_frames
    assert parse_frames("3-5") == [3, 4, 5] and parse_frames("7") == [7]
    with pytest.raises(ValueError):
        parse_frames("5-3")
    out = tmp_path / "py" / "f.####.exr"
    out.parent.mkdir()
    paths = render_frames(EXAMPLES / "demo-road.toml", "1-4", out, chunk=2, width=40,
                          height=24, spp=1, aovs=("stmap",))
    assert [pathlib.Path(p).name for p in paths] == [f"f.{i:04}.exr" for i in range(1, 5)]
    theirs = cli_frames(tmp_path, "1-4")
    names = sorted(p.name for p in theirs.iterdir())
    assert names == sorted(p.name for p in out.parent.iterdir())
    assert len(names) == 8  # the image and its STMap per frame
    for name in names:
        assert (out.parent / name).read_bytes() == (theirs / name).read_bytes(), name
    # The shimmer moves: frames differ.
    assert (out.parent / "f.0001.exr").read_bytes() != (out.parent / "f.0002.exr").read_bytes()


def test_frames_on_a_dask_cluster_are_the_command_lines_files(tmp_path):
    import distributed
    from mirage.farm import render_frames
    out = tmp_path / "dask" / "f.####.exr"
    out.parent.mkdir()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        paths = render_frames(str(EXAMPLES / "demo-road.toml"), [1, 2, 3, 4], str(out),
                              client=client, width=40, height=24, spp=1, aovs=["stmap"])
    assert len(paths) == 4
    theirs = cli_frames(tmp_path, "1-4")
    for name in sorted(p.name for p in theirs.iterdir()):
        assert (out.parent / name).read_bytes() == (theirs / name).read_bytes(), name


def test_ctrl_c_stops_a_long_render_soon():
    import signal
    import sys
    import time
    child = subprocess.Popen(
        [sys.executable, "-c",
         "import mirage, sys\n"
         f"s = mirage.Scene.load({str(EXAMPLES / 'demo-road.toml')!r})\n"
         "print('rendering', flush=True)\n"
         "s.render(width=3840, height=2160, spp=16)\n"
         "print('finished', flush=True)\n"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    assert child.stdout.readline().strip() == "rendering"
    time.sleep(0.5)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=60)
    stopped_after = time.monotonic() - sent
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
    # The whole 4K frame takes minutes here; the interrupt stops it at once.
    assert stopped_after < 5.0, stopped_after


def test_a_scene_of_segments_lists_them():
    s = mirage.Scene.load(EXAMPLES / "sea-lighthouse.toml")
    assert s.pairs == []
    names = [g["name"] for g in s.segments]
    assert names == ["tower lifted", "inverted copy"]
    inverted = s.segments[1]
    assert inverted["destination"] == [[0.0, 75.0, 12000.0], [0.0, 41.5, 12000.0]]
    assert inverted["samples"] == 5


def test_a_scene_built_from_a_dict_is_the_scene_of_its_file():
    import tomllib
    text = (EXAMPLES / "sea-superior.toml").read_text()
    data = tomllib.loads(text)
    from_dict = mirage.Scene.from_dict(data, base_dir=str(EXAMPLES))
    from_file = mirage.Scene.load(EXAMPLES / "sea-superior.toml")
    wishes = lambda s: [(p.source, p.destination, p.name) for p in s.pairs]  # noqa: E731
    assert from_dict.params == from_file.params and wishes(from_dict) == wishes(from_file)
    assert from_dict.solve().params == from_file.solve().params
    a = from_dict.render(width=24, height=16, spp=1)["rgba"]
    b = from_file.render(width=24, height=16, spp=1)["rgba"]
    assert np.array_equal(a, b)
    # A bad value: the file's field and message, without a line.
    data["camera"]["fov_y_deg"] = -3.0
    bad_text = text.replace("fov_y_deg = ", "fov_y_deg = -3.0 #", 1)
    with pytest.raises(mirage.SceneError) as from_data:
        mirage.Scene.from_dict(data)
    with pytest.raises(mirage.SceneError) as from_text:
        mirage.Scene.from_toml(bad_text)
    assert from_data.value.field == from_text.value.field == "camera.fov_y_deg"
    assert from_data.value.line is None and from_text.value.line is not None
    message = str(from_text.value).split("`camera.fov_y_deg`: ")[1]
    assert str(from_data.value).endswith(message), (str(from_data.value), message)
