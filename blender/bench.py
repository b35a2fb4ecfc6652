"""Times inside Blender's Python module: the add-on's solve and its STMap at 1920 × 1080.

    python blender/bench.py [REPEATS]      (a venv with bpy 5.0.1 and mirage, as test-blender.sh)

The road scene of the tests (a 3 m box 600 m out, a 1160 mm lens) at 1920 × 1080 with its
two pairs; prints the median and range of `mirage.solve` (the operator, from the start
values each time) and of `mirage.setup_compositor` (glTF export, the STMap render and its
EXR, the node tree), and the STMap render alone.
"""

import os
import statistics
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [here, os.path.join(here, "tests")]

import bpy  # noqa: E402
import mirage_blender  # noqa: E402
from mirage_blender.properties import reset_params  # noqa: E402
from scenes import road_scene  # noqa: E402


def timed(f, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return out


def show(name, times):
    ms = [1000 * t for t in times]
    print(f"{name:<28} median {statistics.median(ms):8.1f} ms  min {min(ms):8.1f}  max {max(ms):8.1f}  (n={len(ms)})")


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    mirage_blender.register()
    scene = road_scene()
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    bpy.ops.mirage.add_pair(source=(0.0, 600.0, 1.1), destination=(0.0, 300.0, 0.15))
    bpy.ops.mirage.add_pair(source=(0.0, 600.0, 2.5), destination=(0.0, 600.0, 2.5))
    scene.mirage.stmap_dir = tempfile.mkdtemp() + os.sep

    def solve():
        reset_params(scene.mirage)
        assert bpy.ops.mirage.solve() == {"FINISHED"} and scene.mirage.converged

    show("solve (operator)", timed(solve, n))
    show("setup_compositor", timed(bpy.ops.mirage.setup_compositor, max(1, n // 2)))
    shot = mirage_blender.mirage_scene(bpy.context)
    params = {p.name: p.value for p in scene.mirage.params}
    show("STMap render alone", timed(
        lambda: shot.render(width=1920, height=1080, spp=1, aovs=("stmap",), params=params),
        max(1, n // 2)))


main()
