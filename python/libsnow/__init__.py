"""libsnow: visual simulation of snow landscapes (Python bindings).

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=4)
    scene.material[0]          # numpy view of the C grid, [z, y, x]
    scene.save("lantern.h5")
"""
from ._errors import (SnowError, SnowFormatError, SnowInternalError, SnowIOError, SnowLimitError,
                      SnowMemoryError, SnowStateError, SnowUnstableError, SnowValueError)
from ._ffi import ffi as _ffi
from ._ffi import lib as _lib
from .scene import AIR, GROUND, OBJECT, SNOW, Scene
from .accumulate import accumulate
from .fall import FallResult, Snowfall, fall, fall_animation, fall_preset
from .melt import melt
from .render import render, render_image, render_montage
from .flake import Texel, render_flakes, render_scene_flakes
from .export import export, height_map, object_mesh, snow_mesh

__version__ = _ffi.string(_lib.snow_version()).decode()


def builtin_scenes():
    """{name: description} of the built-in scenes."""
    return {
        _ffi.string(_lib.snow_scene_name(i)).decode(): _ffi.string(_lib.snow_scene_description(i)).decode()
        for i in range(_lib.snow_scene_count())
    }


__all__ = [
    "AIR", "SNOW", "OBJECT", "GROUND", "Scene", "builtin_scenes", "accumulate", "melt",
    "fall", "fall_animation", "fall_preset", "Snowfall", "FallResult",
    "render", "render_image", "render_montage",
    "Texel", "render_flakes", "render_scene_flakes",
    "export", "snow_mesh", "object_mesh", "height_map",
    "SnowError", "SnowValueError", "SnowFormatError", "SnowLimitError", "SnowUnstableError",
    "SnowIOError", "SnowMemoryError", "SnowStateError", "SnowInternalError",
]
