"""Vision front end: Kinect model, contour detection and tracking, task definition, scenes.

The package exports what a user of the pipeline needs: the camera and its palm-frame
mapping (:class:`KinectCamera`, :class:`PalmView`), frames and their I/O, contour
detection and tracking, the definition of the task from a frame, and the synthetic
scene renderer with its shapes. The building blocks (the log-polar transform in
``vision.logpolar``, the fast level set in ``vision.levelset``, image moments in
``vision.moments``) are public in their own modules.
"""

from vision.camera import KinectCamera, PalmView
from vision.frame import Frame
from vision.io import load_frame, read_depth, read_rgb, save_frame
from vision.mixture import TrackingOptions, TrackState
from vision.moments import ShapeMoments, contour_moments, fill_contour
from vision.observer import ContourObserver
from vision.scene import (
    FINGERTIP_COLOUR,
    FINGERTIP_HEIGHT,
    SPONGE_COLOURS,
    SceneLayout,
    SensorModel,
    ellipse,
    random_blob,
    render_scene,
    rounded_rectangle,
    silhouette,
)
from vision.segment import DetectionDetails, detect_contour, track_contour
from vision.task import TaskDetails, align_target, contour_depth, define_task

__all__ = [
    "FINGERTIP_COLOUR",
    "FINGERTIP_HEIGHT",
    "SPONGE_COLOURS",
    "DetectionDetails",
    "Frame",
    "KinectCamera",
    "PalmView",
    "SceneLayout",
    "SensorModel",
    "ShapeMoments",
    "TaskDetails",
    "TrackState",
    "TrackingOptions",
    "ContourObserver",
    "align_target",
    "contour_depth",
    "contour_moments",
    "define_task",
    "detect_contour",
    "ellipse",
    "fill_contour",
    "load_frame",
    "random_blob",
    "read_depth",
    "read_rgb",
    "render_scene",
    "rounded_rectangle",
    "save_frame",
    "silhouette",
    "track_contour",
]
