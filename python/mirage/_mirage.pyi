"""Stubs of the extension `mirage._mirage` (the Rust bindings of mirage's core and renderer)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

StrPath = Union[str, PathLike]
Vec3 = Tuple[float, float, float]

class SceneError(ValueError):
    """A scene, or a value set on one, that mirage refuses. `str(e)` is the command line's
    message (`FILE:LINE:COLUMN: `field`: why`)."""

    path: str
    line: Optional[int]
    column: Optional[int]
    field: str

class RenderError(RuntimeError):
    """A render, an image or a file that failed."""

class Pair:
    """The object at `source` must appear at `destination` (metres, y up); an anchor where
    they are equal."""

    source: Vec3
    destination: Vec3
    name: Optional[str]
    def __init__(self, source: Sequence[float], destination: Sequence[float], name: Optional[str] = None) -> None: ...
    @property
    def anchor(self) -> bool: ...

class PairResult:
    """One pair's outcome in a solution."""

    index: int
    name: Optional[str]
    anchor: bool
    residual_m: float
    residual_px: float
    met: bool

class Solution:
    """A finished solve: the same report as `mirage solve --json`."""
    @property
    def frame(self) -> Optional[int]:
        """The shot's frame (`Scene.solve_frames`), else None."""

    @property
    def params(self) -> Dict[str, float]: ...
    @property
    def converged(self) -> bool: ...
    @property
    def max_residual_m(self) -> float: ...
    @property
    def pairs(self) -> List[PairResult]: ...
    @property
    def unreachable(self) -> List[int]: ...
    @property
    def conflicts(self) -> List[Tuple[int, int]]: ...
    @property
    def unresolved(self) -> List[int]: ...
    @property
    def messages(self) -> List[str]: ...
    @property
    def solve_ms(self) -> float: ...
    @property
    def termination(self) -> str:
        """`converged`, `stalled`, `max_iterations`, `max_evaluations`, `nothing_to_solve`,
        `model_degenerate` or `time_limit`."""
    @property
    def physical(self) -> Dict[str, Any]:
        """The field read as temperatures: `surface_excess_k`, `max_gradient_k_per_m`,
        `max_gradient_height_m`, `inversion_k`, `inversion_thickness_m`, `plausible`,
        `binding`, `exceeded`, `top_m`."""
    def to_json(self) -> str:
        """The command line's JSON for this solve; every field but `solve_ms` as
        `mirage solve --json` prints it for the same scene."""

class Path:
    """A traced light path: `kind` is `"light"` (a pair's), `"sight"` (its straight line of
    sight) or `"fan"`."""

    kind: str
    pair: Optional[int]
    @property
    def points(self) -> npt.NDArray[np.float64]:
        """Float64 `(N, 3)`."""

class Scene:
    """A mirage scene: camera, air, pairs, world (the TOML format of docs/scene-file.md)."""

    @staticmethod
    def load(path: StrPath) -> "Scene": ...
    @staticmethod
    def from_toml(text: str, base_dir: Optional[StrPath] = None) -> "Scene": ...
    @staticmethod
    def from_dict(data: Mapping[str, Any], base_dir: Optional[StrPath] = None) -> "Scene":
        """The scene file's tables as a dict, checked as the file is (errors without a line)."""
    def to_toml(self) -> str: ...
    @property
    def model(self) -> str: ...
    @property
    def params(self) -> Dict[str, float]:
        """Effective parameter values by name; set a dict (some or all names) to change them."""
    @params.setter
    def params(self, values: Mapping[str, float]) -> None: ...
    @property
    def pairs(self) -> List[Pair]:
        """A copy; set a list to replace them (checked as the file's are)."""
    @pairs.setter
    def pairs(self, pairs: Sequence[Pair]) -> None: ...
    @property
    def segments(self) -> List[Dict[str, Any]]:
        """The segment pairs (`[[segments]]`): `name`, `source` and `destination` (each its
        two ends), `samples`; their samples are solved with the pairs."""
    def solve(self, solver: str = "lm", time_limit_ms: Optional[float] = None, params: Optional[Mapping[str, float]] = None) -> Solution: ...
    def solve_frames(self, first: int, last: int) -> List[Solution]:
        """Frames `first`–`last` of a keyed shot, each from its neighbour's field, as `mirage
        solve --frames`; each solution's `frame` is set."""
    def trace(self, params: Optional[Mapping[str, float]] = None, rays: int = 0) -> List[Path]: ...
    def render(
        self,
        width: Optional[int] = None,
        height: Optional[int] = None,
        spp: Optional[int] = None,
        straight: bool = False,
        aovs: Sequence[str] = (),
        params: Optional[Mapping[str, float]] = None,
        frame: Optional[int] = None,
        camera: Optional[str] = None,
        progress: Optional[Callable[[int, int], Any]] = None,
        dispersion: bool = False,
    ) -> Dict[str, npt.NDArray[np.float32]]:
        """`"rgba"` float32 `(H, W, 4)` scene-linear (linear Rec.709), and with
        `aovs=("depth", "stmap")` `"depth"` `(H, W)` metres and `"stmap"` `(H, W, 4)`: the
        values of the command line's EXR planes. `progress(done, total)` gets rows.
        `frame` is that frame of the shot as `mirage render --frames` draws it (its camera,
        time, keyed parameters and plate photograph); `dispersion` traces red, green and blue
        at their own wavelengths."""
    def project(self, points: npt.NDArray[np.float64], frame: Optional[int] = None) -> npt.NDArray[np.float64]:
        """Straight pinhole pixel coordinates `(N, 2)` (x right, y down, pixel centres at
        +0.5) in the camera (at `frame` of its camera path or track); NaN behind the camera."""

def refractive_index(scene: Scene, points: npt.NDArray[np.float64], params: Optional[Mapping[str, float]] = None) -> npt.NDArray[np.float64]: ...
def index_gradient(scene: Scene, points: npt.NDArray[np.float64], params: Optional[Mapping[str, float]] = None) -> npt.NDArray[np.float64]: ...
def warp(image: npt.NDArray[np.float32], stmap: npt.NDArray[np.float32], resample: bool = False) -> npt.NDArray[np.float32]:
    """Bilinear, as `mirage warp`: RGBA float32, alpha 0 where the map is undefined; a map
    of another size than the image is refused (`ValueError`) unless `resample`."""
def write_exr(path: StrPath, planes: Mapping[str, npt.NDArray[np.float32]], half: bool = False) -> None:
    """`rgba`/`rgb` `(H, W, 3|4)`, `depth` `(H, W)`, `stmap` `(H, W, 4)` into one OpenEXR
    file, atomically; NaN or infinity refused."""
def read_exr(path: StrPath) -> Dict[str, npt.NDArray[np.float32]]:
    """Every channel of an OpenEXR file as float32 `(H, W)` by name (`R`, `depth.Z`, …)."""
def read_image(path: StrPath) -> npt.NDArray[np.float32]:
    """OpenEXR, PNG, JPEG or Radiance HDR as float32 linear RGB `(H, W, 3)`."""
def render_frame_files(
    scene_path: StrPath,
    frames: Sequence[int],
    out: StrPath,
    width: Optional[int] = None,
    height: Optional[int] = None,
    spp: Optional[int] = None,
    straight: bool = False,
    aovs: Sequence[str] = (),
    dispersion: bool = False,
    solve: bool = False,
    params: Optional[StrPath] = None,
) -> List[str]:
    """Frames of a scene file into the files `mirage render --frames … --out OUT` writes,
    through the same code: `solve=True` as `--solve`, `params=` as `--params` (a solution, or
    a sequence's solutions from `mirage solve --frames --json`). The images' paths."""
