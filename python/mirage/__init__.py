"""mirage from Python: scenes, solves, traces and renders, numpy in and out.

The extension ``mirage._mirage`` holds the classes and functions; see ``python/README.md``
and the stubs in ``_mirage.pyi`` for every signature.
"""

from ._mirage import (
    Pair,
    PairResult,
    Path,
    RenderError,
    Scene,
    SceneError,
    Solution,
    index_gradient,
    read_exr,
    read_image,
    refractive_index,
    render_frame_files,
    warp,
    write_exr,
)

__all__ = [
    "Pair",
    "PairResult",
    "Path",
    "RenderError",
    "Scene",
    "SceneError",
    "Solution",
    "index_gradient",
    "read_exr",
    "read_image",
    "refractive_index",
    "render_frame_files",
    "warp",
    "write_exr",
]
