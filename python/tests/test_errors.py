"""Errors: clraster.Error (a RuntimeError and a ValueError) with the CLI's one-line messages."""

import pytest

from conftest import scene_path


def cli_message(cli, *args):
    result = cli(*args, check=False)
    assert result.returncode == 1
    line = result.stderr.strip()
    assert line.startswith("clraster: ") and "\n" not in line
    return line[len("clraster: "):]


def test_error_is_runtime_and_value_error(clraster):
    assert issubclass(clraster.Error, RuntimeError) and issubclass(clraster.Error, ValueError)


def test_missing_file(clraster, cli, tmp_path):
    missing = tmp_path / "missing.gltf"
    with pytest.raises(clraster.Error) as raised:
        clraster.Scene.load(str(missing))
    assert str(raised.value) == cli_message(cli, "render", missing, "-o", tmp_path / "x.png")


def test_malformed_gltf(clraster, cli, tmp_path):
    bad = tmp_path / "bad.gltf"
    bad.write_text('{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": 7}}]}]}')
    with pytest.raises(clraster.Error) as raised:
        clraster.Scene.load(str(bad))
    assert str(raised.value) == cli_message(cli, "render", bad, "-o", tmp_path / "x.png")
    assert str(bad) in str(raised.value)


def test_bad_synthetic_spec(clraster, cli, tmp_path):
    with pytest.raises(clraster.Error) as raised:
        clraster.Scene.synthetic("sphere:many")
    assert str(raised.value) == cli_message(cli, "render", "--synthetic", "sphere:many", "-o", tmp_path / "x.png")


@pytest.mark.parametrize("kwargs,flags", [
    ({"shading": "glossy"}, ["--shading", "glossy"]),
    ({"samples": 3}, ["--samples", "3"]),
    ({"width": 0}, ["--width", "0"]),
    ({"samples": 16, "width": 8192}, ["--samples", "16", "--width", "8192"]),
    ({"samples": 4, "aov": "depth"}, ["--samples", "4", "--aov", "depth"]),
    ({"aov": "albedo"}, ["--aov", "albedo"]),
    ({"camera": 3}, ["--camera", "3"]),
])
def test_bad_options(clraster, renderer, cli, tmp_path, kwargs, flags):
    path = scene_path("Box")
    with pytest.raises(clraster.Error) as raised:
        renderer.render(clraster.Scene.load(str(path)), **kwargs)
    assert str(raised.value) == cli_message(cli, "render", path, "-o", tmp_path / "x.png", *flags)


def test_unknown_option_and_device(clraster, renderer):
    with pytest.raises(clraster.Error, match="'glossiness': unknown render option"):
        renderer.render(clraster.Scene.synthetic("sphere:10"), glossiness=2)
    with pytest.raises(clraster.Error, match="no-such-device"):
        clraster.Renderer("no-such-device")


def test_renderer_usable_after_an_error(clraster, renderer):
    scene = clraster.Scene.load(str(scene_path("Box")))
    with pytest.raises(clraster.Error):
        renderer.render(scene, camera=5)
    assert renderer.render(scene, width=16, height=16).shape == (16, 16, 4)
