"""penumbra from Python: load Mitsuba 3 scenes, render them to numpy arrays.

    import penumbra
    scene = penumbra.load_file("scenes/cornell-box.xml", max_depth=8)
    image = penumbra.render(scene, spp=64, seed=1)          # (H, W, 3) float32
    image, variance = penumbra.render(scene, spp=64, variance=True)
    for image, spp, seconds in penumbra.render_progressive(scene, spp=256):
        ...

The calls are penumbra's library, as the `penumbra` command line makes them:
the same scene, seed and spp give the CLI's image bit for bit. Renders
release the GIL (threads render concurrently); Ctrl-C stops a render within a
second and raises RenderInterrupted, a KeyboardInterrupt holding the image of
the samples done. Each function's docstring lists its parameters; the types
are in _penumbra.pyi.
"""
from ._penumbra import (
    Part,
    RenderInterrupted,
    Scene,
    SceneError,
    compare,
    load_file,
    merge,
    read_exr,
    render,
    render_progressive,
    write_exr,
)

__all__ = [
    "Part",
    "RenderInterrupted",
    "Scene",
    "SceneError",
    "compare",
    "load_file",
    "merge",
    "read_exr",
    "render",
    "render_progressive",
    "write_exr",
]
