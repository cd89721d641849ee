"""One table per def (include/snow/param.h): snowtool's --help, Python's
help() and the docs/ tables all show the C table's bounds and defaults, and
Python keywords go through the table's checks. A stage joins by one row in
STAGES."""
import math
import pydoc

import pytest

import libsnow
from libsnow import _params
from libsnow._errors import SnowValueError
from libsnow._ffi import ffi, lib

from conftest import ROOT

# stage, snowtool command (None: no flags), flag prefix, the Python object
# whose help() lists the keywords, the docs page with its table.
STAGES = [
    ("melt", "melt", "", lambda: libsnow.melt, "melt.md"),
    ("sun", None, None, lambda: libsnow.melt.sun_position, "melt.md"),
    ("render", "render", "", lambda: libsnow.render, "render.md"),
    ("render_camera", "render", "", lambda: libsnow.render, "render.md"),
    ("export", "export", "", lambda: libsnow.export, "export.md"),
    ("flake_model", None, None, lambda: libsnow.flake, "flake.md"),
    ("flake_texel", None, None, lambda: libsnow.flake, "flake.md"),
    ("flake_render", None, None, lambda: libsnow.flake, "flake.md"),
    ("flake_grid", "render", "flake-", lambda: libsnow.flake, "flake.md"),
    ("fall", "fall", "", lambda: libsnow.fall, "fall.md"),
    ("accumulate", "accumulate", "", lambda: libsnow.accumulate, "accumulate.md"),
    ("scene", "scene", "", lambda: libsnow.Scene.builtin, "scenes.md"),
    ("mesh", "scene", "", lambda: libsnow.Scene.from_mesh, "mesh.md"),
    ("mesh_scene", "scene", "", lambda: libsnow.Scene.from_mesh, "mesh.md"),
]
IDS = [s[0] for s in STAGES]
# Rows snowtool sets through another flag (cli_params.skip, e.g. --threads,
# --sun AZ,EL, --look-at after --view): no flag shows the table's line.
FLAGLESS = {
    "render": ("sun_azimuth", "sun_elevation", "threads"),
    "render_camera": ("position", "look_at"),
    "export": ("format", "threads"),
    "flake_grid": ("threads",),
}
# Rows a command sets another way (a positional argument), so no flag.
NO_FLAG = {"scene": ("name",), "mesh_scene": ("size", "voxel_size", "snow_depth")}


@pytest.mark.parametrize("stage,command,prefix,obj,page", STAGES, ids=IDS)
def test_snowtool_help_shows_each_row_of_the_table(snowtool, stage, command, prefix, obj, page):
    if command is None:
        pytest.skip(f"{stage} has no snowtool flags")
    lines = snowtool(command, "--help", check=0).stdout.splitlines()
    for p in (p for p in _params.table(stage) if p.name not in NO_FLAG.get(stage, ())):
        flag = "--" + (prefix + p.name).replace("_", "-")
        if p.type == lib.SNOW_PARAM_BOOL:
            flag = "--[no-]" + flag[2:]
        found = [line for line in lines if line.split() and line.split()[0] == flag]
        if p.name in FLAGLESS.get(stage, ()):
            assert not any(line.rstrip().endswith(p.line()) for line in found), (flag, found)
            continue
        assert len(found) == 1, (flag, found)
        assert found[0].rstrip().endswith(p.line()), (found[0], p.line())


@pytest.mark.parametrize("stage,command,prefix,obj,page", STAGES, ids=IDS)
def test_python_help_shows_each_row_of_the_table(stage, command, prefix, obj, page):
    text = pydoc.render_doc(obj(), renderer=pydoc.plaintext)
    for p in _params.table(stage):
        assert p.line() in text, (stage, p.name, p.line())


@pytest.mark.parametrize("stage,command,prefix,obj,page", STAGES, ids=IDS)
def test_docs_table_is_the_c_table(stage, command, prefix, obj, page):
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    assert f"<!-- params:{stage}" in text, f"docs/{page} has no table for {stage}"
    assert _params.rewrite_docs(text) == text, f"docs/{page} is stale: run python -m libsnow._docs docs"
    for p in _params.table(stage):
        assert f"| `{p.name}` |" in text
        assert f"`{p.range}`".replace("|", "\\|") in text


def _outside(p):
    """Values just outside each finite bound of a number row."""
    out = []
    for end, is_open, sign in ((p.lower, p.lower_open, -1), (p.upper, p.upper_open, 1)):
        if not math.isfinite(end):
            continue
        if p.type == lib.SNOW_PARAM_DOUBLE:
            out.append(end if is_open else math.nextafter(end, sign * math.inf))
        elif p.type in (lib.SNOW_PARAM_INT, lib.SNOW_PARAM_INT64) and abs(end) < 2**31 - 1:
            out.append(int(end) + sign)
    return out


@pytest.mark.parametrize("stage", IDS)
def test_python_keywords_are_refused_just_outside_the_bounds(stage):
    for p in _params.table(stage):
        for value in _outside(p):
            d = ffi.new(f"snow_{stage}_def *", getattr(lib, f"snow_{stage}_def_default")())
            with pytest.raises(SnowValueError, match=p.name) as err:
                _params.apply(stage, d, {p.name: value}, stage)
            assert p.range in str(err.value)


@pytest.mark.parametrize("stage", IDS)
def test_python_keywords_take_the_bounds_themselves(stage):
    for p in _params.table(stage):
        if p.type not in (lib.SNOW_PARAM_DOUBLE, lib.SNOW_PARAM_INT, lib.SNOW_PARAM_INT64):
            continue
        for end, is_open in ((p.lower, p.lower_open), (p.upper, p.upper_open)):
            if is_open or not math.isfinite(end):
                continue
            d = ffi.new(f"snow_{stage}_def *", getattr(lib, f"snow_{stage}_def_default")())
            value = end if p.type == lib.SNOW_PARAM_DOUBLE else int(end)
            _params.apply(stage, d, {p.name: value}, stage)
            assert getattr(d, p.name) == value


def test_unknown_keyword_is_a_type_error_naming_the_call():
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    with pytest.raises(TypeError, match=r"melt\(\) got an unexpected keyword argument 'dtt'"):
        _params.apply("melt", d, {"dtt": 1.0}, "melt")


def test_switches_are_bools():
    d = ffi.new("snow_melt_def *", lib.snow_melt_def_default())
    _params.apply("melt", d, {"sun": False, "fresh_rays": 1}, "melt")
    assert d.sun is False and d.fresh_rays is True
    with pytest.raises(SnowValueError, match="sun"):
        _params.apply("melt", d, {"sun": 2}, "melt")


def test_melt_defaults_are_the_thesis_table_1_sun_preset():
    # Thesis Table 1 (docs/melt.md): 81 steps of 6 min, n = m = 5, sun 18 C,
    # sky and ground 1 C, air 0 C, objects 2 C, snow -20 C.
    d = libsnow.melt.defaults()
    expected = {"steps": 81, "dt": 360.0, "sky_rays": 5, "object_rays": 5, "t_sun": 18.0, "t_sky": 1.0,
                "t_ground": 1.0, "t_air": 0.0, "t_object": 2.0, "t_snow_initial": -20.0}
    assert {k: d[k] for k in expected} == expected
    assert d == libsnow.melt.defaults(preset="sun")
    radiation = libsnow.melt.defaults(preset="radiation")
    assert (radiation["steps"], radiation["dt"], radiation["object_rays"], radiation["t_sun"],
            radiation["t_object"]) == (41, 600.0, 10, 10.0, 50.0)


def test_presets_are_listed_by_name():
    assert libsnow.melt.PRESETS == ("sun", "radiation")
