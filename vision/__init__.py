"""Vision front end: Kinect model, log-polar fast level set, contours, task definition."""

from vision.camera import KinectCamera

__all__ = ["KinectCamera"]
