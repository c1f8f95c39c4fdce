"""clraster: glTF 2.0 scenes rasterized by OpenCL kernels, rendered into NumPy arrays.

    import clraster
    scene = clraster.Scene.load("Duck.gltf")
    image = clraster.Renderer().render(scene, width=640, height=480)   # uint8 (480, 640, 4), sRGB

The images are those `clraster render` writes, bit for bit; failures raise clraster.Error (a
RuntimeError and a ValueError) with the command's one-line messages.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Optional, Sequence, Union

from ._clraster import (
    AnimationInfo,
    Camera,
    Device,
    Error,
    NativeRenderer,
    Scene,
    devices,
    render_options,
    version,
)

__all__ = [
    "AnimationInfo",
    "Camera",
    "Device",
    "Error",
    "Renderer",
    "Scene",
    "devices",
    "render",
    "render_options",
    "version",
]
__version__ = version()

CameraChoice = Union[str, int, Camera, None]


def _camera(camera: CameraChoice) -> Camera:
    if camera is None or camera == "auto":
        return Camera.auto()
    if isinstance(camera, Camera):
        return camera
    if isinstance(camera, bool) or not isinstance(camera, int):
        raise Error(f"--camera '{camera}': expected 'auto', a glTF camera index or a clraster.Camera")
    return Camera.gltf(camera)


def _option_text(value: Any) -> str:
    """A render option's value in the command line's form: on/off, 1,0,0.5, 640."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, (list, tuple)):
        return ",".join(_option_text(v) for v in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


class Renderer:
    """Renders scenes on one OpenCL device.

    device: None (the first device), an index, a part of "platform device" ("pthread"), or a
    clraster.Device. The scene and program of the last render stay on the device, so rendering the
    same scene with the same options again uploads and compiles nothing.
    """

    def __init__(self, device: Union[None, int, str, Device] = None) -> None:
        if isinstance(device, Device):
            device = device.index
        self._native = NativeRenderer("" if device is None else str(device))

    @property
    def device(self) -> Device:
        return self._native.device

    def render(
        self,
        scene: Scene,
        camera: CameraChoice = "auto",
        width: Optional[int] = None,
        height: Optional[int] = None,
        light: Optional[str] = None,
        samples: Optional[int] = None,
        aov: Union[str, Iterable[str], None] = None,
        time: Optional[float] = None,
        color: Optional[str] = "srgb8",
        stats: bool = False,
        **options: Any,
    ) -> Any:
        """Renders one frame.

        camera: "auto", a glTF camera index, or clraster.Camera.look_at(...). light: "scene" or
        "headlight". samples: 1, 4 or 16. Every other option of `clraster render` is a keyword
        (shading="flat", specular=False, filter="nearest", ambient=0.2, attenuation=(1, 0, 0),
        coverage="binned", kernels="general", shading_width=8); render_options() lists them.
        color: "srgb8" (uint8 H x W x 4), "linear" (float32 H x W x 4) or None.
        time: seconds into the scene's animations (None: the rest pose).

        Returns the colour array alone when neither aov nor stats is asked for; otherwise a dict
        with "color" and each pass: "depth" and "window_depth" (float32 H x W), "normal" (float32
        H x W x 3), "triangle", "material", "coverage" (uint32 H x W), and "stats" when stats=True.
        """
        settings = []
        for name, value in (("width", width), ("height", height), ("light", light), ("samples", samples)):
            if value is not None:
                settings.append((name, _option_text(value)))
        for name, value in options.items():
            settings.append((name.replace("_", "-"), _option_text(value)))
        if aov is None:
            aov_list = ""
        elif isinstance(aov, str):
            aov_list = aov
        else:
            aov_list = ",".join(aov)
        frame = self._native.render(scene, _camera(camera), settings, color, aov_list,
                                    None if time is None else float(time))
        if not stats:
            del frame["stats"]
            if not aov_list:
                return frame.get("color")
        return frame

    def visibility(self) -> Any:
        """The last frame's visibility keys (uint64, window rows: row 0 at the bottom)."""
        return self._native.visibility()

    def clip_positions(self) -> Any:
        """The last frame's clip-space positions (float32 N x 4)."""
        return self._native.clip_positions()


_default_renderer: Optional[Renderer] = None


def render(scene: Scene, **kwargs: Any) -> Any:
    """Renderer().render(scene, ...) on a renderer for the first device, made once."""
    global _default_renderer
    if _default_renderer is None:
        _default_renderer = Renderer()
    return _default_renderer.render(scene, **kwargs)
