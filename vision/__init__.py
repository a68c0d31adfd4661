"""Vision front end: Kinect model, log-polar fast level set, contours, task definition."""

from vision.camera import KinectCamera
from vision.frame import Frame
from vision.io import load_frame, read_depth, read_rgb, save_frame
from vision.levelset import LevelSetResult, RegionModel, fast_level_set
from vision.logpolar import LogPolar
from vision.moments import ShapeMoments, contour_moments, fill_contour, mask_moments
from vision.scene import (
    SPONGE_COLOURS,
    demo_scene,
    ellipse,
    random_blob,
    render_scene,
    rounded_rectangle,
    silhouette,
)
from vision.segment import (
    DetectionDetails,
    check_image,
    colour_features,
    detect_contour,
    track_contour,
)
from vision.task import TaskDetails, align_target, contour_depth, define_task

__all__ = [
    "SPONGE_COLOURS",
    "DetectionDetails",
    "Frame",
    "KinectCamera",
    "LevelSetResult",
    "LogPolar",
    "RegionModel",
    "ShapeMoments",
    "TaskDetails",
    "align_target",
    "check_image",
    "colour_features",
    "contour_depth",
    "contour_moments",
    "define_task",
    "demo_scene",
    "detect_contour",
    "ellipse",
    "fast_level_set",
    "fill_contour",
    "load_frame",
    "mask_moments",
    "random_blob",
    "read_depth",
    "read_rgb",
    "render_scene",
    "rounded_rectangle",
    "save_frame",
    "silhouette",
    "track_contour",
]
