"""The RGB-D frame type shared by the camera, the renderer, file I/O and task definition."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vision.camera import KinectCamera, check_pixel

__all__ = ["Frame"]


@dataclass(frozen=True)
class Frame:
    """One RGB-D frame, with optional seeds and ground truth.

    Attributes
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
        Colour image in OpenCV's BGR channel order.
    depth : ndarray, shape (H, W), float32
        Depth in millimetres along the optical axis; NaN where the sensor has no reading.
    camera : KinectCamera
        Camera model; its image size must be ``(W, H)``.
    palm_centre_px : tuple of float or None
        Pixel ``(x, y)`` of the palm centre, the origin of the palm frame.
    object_seed, target_seed : tuple of float or None
        Pixels ``(x, y)`` on the object and inside the target shape (numbers: a
        boolean, which NumPy reads as 0 or 1, is refused).
    object_mask, target_mask : ndarray of bool, shape (H, W), or None
        Ground-truth masks (pixel centres inside the true contours), when known.
    object_px, target_px : ndarray, shape (N, 2), or None
        Ground-truth contours in pixels, when known.
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: KinectCamera = field(default_factory=KinectCamera)
    palm_centre_px: tuple[float, float] | None = None
    object_seed: tuple[float, float] | None = None
    target_seed: tuple[float, float] | None = None
    object_mask: np.ndarray | None = None
    target_mask: np.ndarray | None = None
    object_px: np.ndarray | None = None
    target_px: np.ndarray | None = None

    def __post_init__(self) -> None:
        rgb = np.asarray(self.rgb)
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(
                f"rgb must be a (H, W, 3) uint8 BGR image, received {rgb.shape} {rgb.dtype}"
            )
        depth = np.asarray(self.depth)
        if not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(f"depth must be float (mm, NaN = no reading), received {depth.dtype}")
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"depth {depth.shape} and rgb {rgb.shape[:2]} must have the same size")
        h, w = rgb.shape[:2]
        if not isinstance(self.camera, KinectCamera):
            raise ValueError(f"camera must be a KinectCamera, received {type(self.camera)}")
        if (self.camera.width, self.camera.height) != (w, h):
            raise ValueError(
                f"camera is {self.camera.width} x {self.camera.height} px but the frame is "
                f"{w} x {h} px"
            )
        object.__setattr__(self, "rgb", rgb)
        object.__setattr__(self, "depth", depth.astype(np.float32, copy=False))
        for name in ("palm_centre_px", "object_seed", "target_seed"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_pixel(value, name))
        for name in ("object_mask", "target_mask"):
            value = getattr(self, name)
            if value is not None:
                m = np.asarray(value)
                if m.shape != (h, w):
                    raise ValueError(f"{name} must have shape {(h, w)}, received {m.shape}")
                object.__setattr__(self, name, m.astype(bool, copy=False))
        for name in ("object_px", "target_px"):
            value = getattr(self, name)
            if value is not None:
                c = np.asarray(value, dtype=np.float64)
                if c.ndim != 2 or c.shape[1] != 2:
                    raise ValueError(f"{name} must have shape (N, 2), received {c.shape}")
                object.__setattr__(self, name, c)

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` in pixels."""
        return (int(self.rgb.shape[0]), int(self.rgb.shape[1]))
