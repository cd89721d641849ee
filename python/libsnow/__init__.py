"""libsnow: visual simulation of snow landscapes (Python bindings).

    import libsnow
    scene = libsnow.Scene.builtin("lantern", size=128, snow_depth=4)
    scene.material[0]          # numpy view of the C grid, [z, y, x]
    scene.save("lantern.h5")

The stages are functions: ``libsnow.fall``, ``libsnow.accumulate``,
``libsnow.melt``, ``libsnow.render``. Each is also the module of the same
name (``import libsnow.melt as m; m.defaults()``): the module is callable
and calling it calls the function (docs/conventions.md).
"""
import inspect as _inspect
import sys as _sys
import types as _types

from ._errors import (SnowError, SnowFormatError, SnowInternalError, SnowIOError, SnowLimitError,
                      SnowMemoryError, SnowStateError, SnowUnstableError, SnowValueError, SnowWarning)
from ._ffi import ffi as _ffi
from ._ffi import lib as _lib
from .scene import AIR, GROUND, OBJECT, SNOW, Scene
from . import accumulate, fall, melt, render
from .fall import FallResult, Snowfall, fall_animation, fall_preset
from .render import render_image, render_montage
from .flake import Texel, render_flakes, render_scene_flakes
from .export import export, height_map, object_mesh, snow_mesh, xdmf_series

__version__ = _ffi.string(_lib.snow_version()).decode()


class _StageModule(_types.ModuleType):
    """A stage's module that is also its function: ``libsnow.melt(scene)``
    calls ``libsnow.melt.melt(scene)``; attributes are the module's."""

    def __call__(self, *args, **kwargs):
        return getattr(self, self.__name__.rpartition(".")[2])(*args, **kwargs)


for _module in (accumulate, fall, melt, render):
    _function = getattr(_module, _module.__name__.rpartition(".")[2])
    _module.__class__ = _StageModule
    _module.__signature__ = _inspect.signature(_function)   # inspect.signature(libsnow.melt) is melt's
del _module, _function


def builtin_scenes() -> "dict[str, str]":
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
    "export", "snow_mesh", "object_mesh", "height_map", "xdmf_series",
    "SnowError", "SnowValueError", "SnowFormatError", "SnowLimitError", "SnowUnstableError",
    "SnowIOError", "SnowMemoryError", "SnowStateError", "SnowInternalError", "SnowWarning",
]
