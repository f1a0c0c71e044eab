from ._penumbra import (
    Part as Part,
    RenderInterrupted as RenderInterrupted,
    Scene as Scene,
    SceneError as SceneError,
    compare as compare,
    load_file as load_file,
    merge as merge,
    read_exr as read_exr,
    render as render,
    render_progressive as render_progressive,
    write_exr as write_exr,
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
