"""Types of penumbra's extension module (python/src/lib.rs); the package
`penumbra` re-exports every name. Each function's docstring lists its
parameters."""
import os
import pathlib
from collections.abc import Iterator, Sequence
from typing import Any, Literal, Optional, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_Image = npt.NDArray[np.float32]
_ImageLike = Union[npt.ArrayLike, _Path]
_Sampler = Literal["independent", "ldsampler"]
_Integrator = Literal["path", "direct", "opengl", "radiosity"]

class SceneError(Exception):
    """An error in penumbra's input, as the CLI reports it: str(e) is the
    CLI's text; file is None when the error names no file, line and column
    are 1-based (0: unknown)."""

    file: Optional[str]
    line: int
    column: int
    message: str

class RenderInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a render; the samples done are kept."""

    image: _Image
    """(H, W, 3) float32: the image of the samples done (black without any)."""
    variance: Optional[_Image]
    """(H, W, 3) float32: per-pixel variance of one sample (None unless the
    render kept it: `variance=True`, or a part)."""
    spp: npt.NDArray[np.uint64]
    """(H, W): samples each pixel holds."""
    part: Optional[Part]
    """The samples as a Part, for a render of a part (samples or crop)."""

class Scene:
    """A loaded scene: renders any number of times, from any thread."""

    @property
    def path(self) -> pathlib.Path: ...
    @property
    def defaults(self) -> list[tuple[str, str]]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def spp(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def sampler(self) -> _Sampler: ...
    @property
    def integrator(self) -> str: ...
    @property
    def warnings(self) -> list[str]: ...

class Part:
    """Samples samples of the pixels crop with their exact statistics."""

    @property
    def image(self) -> _Image: ...
    @property
    def variance(self) -> _Image: ...
    @property
    def spp(self) -> npt.NDArray[np.uint64]: ...
    @property
    def samples(self) -> str: ...
    @property
    def crop(self) -> tuple[int, int, int, int]: ...
    @property
    def seed(self) -> int: ...
    def write(self, path: _Path) -> None: ...

class ProgressiveRender(Iterator[tuple[Any, int, float]]):
    def __iter__(self) -> ProgressiveRender: ...
    def __next__(self) -> tuple[Any, int, float]: ...

def load_file(path: _Path, **defaults: Any) -> Scene: ...
@overload
def render(
    scene: Scene,
    spp: Optional[int] = ...,
    seed: Optional[int] = ...,
    sampler: Optional[_Sampler] = ...,
    integrator: Optional[_Integrator] = ...,
    threads: Optional[int] = ...,
    time_budget: Optional[float] = ...,
    variance: Literal[False] = ...,
    samples: None = ...,
    crop: None = ...,
) -> _Image: ...
@overload
def render(
    scene: Scene,
    spp: Optional[int] = ...,
    seed: Optional[int] = ...,
    sampler: Optional[_Sampler] = ...,
    integrator: Optional[_Integrator] = ...,
    threads: Optional[int] = ...,
    time_budget: Optional[float] = ...,
    *,
    variance: Literal[True],
    samples: None = ...,
    crop: None = ...,
) -> tuple[_Image, _Image]: ...
@overload
def render(
    scene: Scene,
    spp: Optional[int] = ...,
    seed: Optional[int] = ...,
    sampler: Optional[_Sampler] = ...,
    integrator: Optional[_Integrator] = ...,
    threads: Optional[int] = ...,
    time_budget: Optional[float] = ...,
    variance: bool = ...,
    *,
    samples: Optional[tuple[int, int]] = ...,
    crop: Optional[tuple[int, int, int, int]] = ...,
) -> Part: ...
def render_progressive(
    scene: Scene,
    spp: Optional[int] = ...,
    seed: Optional[int] = ...,
    sampler: Optional[_Sampler] = ...,
    integrator: Optional[_Integrator] = ...,
    threads: Optional[int] = ...,
    time_budget: Optional[float] = ...,
    variance: bool = ...,
) -> ProgressiveRender: ...
def merge(parts: Sequence[Union[Part, _Path]], spp: Optional[int] = ..., allow_gaps: bool = ...) -> Part: ...
def compare(
    test: _ImageLike,
    reference: _ImageLike,
    test_variance: Optional[_ImageLike] = ...,
    test_spp: Optional[float] = ...,
    reference_variance: Optional[_ImageLike] = ...,
    reference_spp: Optional[float] = ...,
    block: int = ...,
) -> dict[str, Any]: ...
def write_exr(path: _Path, image: npt.ArrayLike, attributes: Optional[dict[str, str]] = ...) -> None: ...
def read_exr(path: _Path) -> _Image: ...
