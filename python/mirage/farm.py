"""Frame ranges on a cluster: each chunk of frames one task, the files byte-identical to
``mirage render --frames``.

>>> from mirage.farm import render_frames
>>> render_frames("shot.toml", "1-24", "out/shot.####.exr", chunk=4, aovs=("stmap",))

With a ``dask.distributed.Client`` the chunks are tasks on its cluster (the scene and the
files it names must be at a path every worker sees); without one, local processes.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Iterable, List, Optional, Sequence, Union

from concurrent.futures.process import BrokenProcessPool

from ._mirage import render_frame_files

Frames = Union[str, Iterable[int]]


def parse_frames(frames: Frames) -> List[int]:
    """``"A-B"`` (inclusive, A ≤ B), ``"A"``, or an iterable of frame numbers."""
    if isinstance(frames, str):
        text = frames.strip()
        first, sep, last = text.partition("-")
        if text.startswith("-") or not first.strip().lstrip("-").isdigit():
            raise ValueError(f"frames `{frames}`: expected A-B or A")
        a = int(first)
        b = int(last) if sep else a
        if b < a:
            raise ValueError(f"frames `{frames}`: the range ends before it starts")
        return list(range(a, b + 1))
    out = [int(f) for f in frames]
    if not out:
        raise ValueError("frames: no frame given")
    return out


def _render_chunk(scene_path: str, frames: Sequence[int], out_pattern: str,
                  options: dict) -> List[str]:
    """One task: the chunk's frames in turn, as ``mirage render --frames`` writes them."""
    return render_frame_files(scene_path, list(frames), out_pattern, **options)


_MAIN_GUARD = ("render_frames starts worker processes, which import the calling script again: "
               "put the call under `if __name__ == \"__main__\":`")


def render_frames(scene_path: Union[str, os.PathLike], frames: Frames, out_pattern: Union[str, os.PathLike],
                  client: Optional[Any] = None, chunk: int = 1, **render_options: Any) -> List[str]:
    """Renders ``frames`` of the scene file at ``scene_path`` to ``out_pattern`` (``####``
    is the frame number; planes go beside each image, as the command line writes them) and
    returns the images' paths in frame order. ``render_options`` are ``scene.render``'s
    ``width``, ``height``, ``spp``, ``straight``, ``aovs`` and ``dispersion``, and the
    command line's ``solve=True`` (``--solve``: each chunk solves the frames it renders as
    a sequence, the same field per frame whatever the chunking) or ``params=PATH``
    (``--params``: a solution, or ``mirage solve --frames --json``'s, solved once)."""
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise RuntimeError(_MAIN_GUARD)
    allowed = {"width", "height", "spp", "straight", "aovs", "dispersion", "solve", "params"}
    unknown = set(render_options) - allowed
    if unknown:
        raise TypeError(f"render_frames: unknown options {sorted(unknown)}; takes {sorted(allowed)}")
    if chunk < 1:
        raise ValueError("chunk must be at least 1")
    if "aovs" in render_options:
        render_options["aovs"] = list(render_options["aovs"])
    if render_options.get("params") is not None:
        render_options["params"] = os.fspath(render_options["params"])
    numbers = parse_frames(frames)
    chunks = [numbers[i:i + chunk] for i in range(0, len(numbers), chunk)]
    scene, out = os.fspath(scene_path), os.fspath(out_pattern)
    if client is not None:
        futures = [client.submit(_render_chunk, scene, c, out, render_options, pure=False)
                   for c in chunks]
        results = client.gather(futures)
    else:
        workers = min(len(chunks), os.cpu_count() or 1)
        # Spawned, not forked: a fork would copy this process's renderer threads' locks
        # without the threads.
        spawn = multiprocessing.get_context("spawn")
        try:
            with ProcessPoolExecutor(max_workers=workers, mp_context=spawn) as pool:
                results = list(pool.map(_render_chunk, [scene] * len(chunks), chunks,
                                        [out] * len(chunks), [render_options] * len(chunks)))
        except BrokenProcessPool as e:
            raise RuntimeError(f"a render worker died ({e}); if the script calls render_frames "
                               f"outside `if __name__ == \"__main__\":`, {_MAIN_GUARD[_MAIN_GUARD.index('put'):]}") from e
    return [path for paths in results for path in paths]
