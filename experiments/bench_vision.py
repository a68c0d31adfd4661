"""Benchmark of the vision front end (``shapegrasp bench vision``).

Figures of issue 5, measured in one process on rendered 640 x 480 Kinect frames:

- ``detect_contour`` (log-polar coarse level set + full-resolution level set + sub-pixel
  edges) median time per frame, with the paper's region model (the default) and with the
  mixture model (``region_model="mixture"``, issue 13);
- ``track_contour`` median time per control step, the object pushed by 1 mm a frame;
- side by side on the same frames, scikit-image's ``morphological_chan_vese`` (a
  benchmark-only dependency) at its best IoU: best over the input channel (L*a*b* a* and
  b*, HSV saturation; the grey level alone does not separate these sponges from the
  palm) and over its iterations (chosen with the ground truth, which favours it),
  started from a disc at the same seed, keeping the connected region under the seed; its
  time is that of the iterations up to the best one. Ours must be at least 50 x faster
  at an equal or better IoU (mean over the frames).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import cv2
import numpy as np

from experiments.timing import median_time, timed
from vision import (
    SceneLayout,
    detect_contour,
    ellipse,
    fill_contour,
    random_blob,
    render_scene,
    rounded_rectangle,
    track_contour,
)

__all__ = ["bench_frames", "iou", "run"]


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two masks.

    Parameters
    ----------
    a, b : ndarray of bool, shape (H, W)
        Masks of the same shape.

    Returns
    -------
    float
        ``|a & b| / |a | b|`` (1 when both are empty).
    """
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 1.0


def bench_frames():
    """The benchmark scenes: four sponges of different colours, shapes and sizes.

    Returns
    -------
    list of vision.Frame
        640 x 480 frames with clutter, a target card, uneven light, blur and noise
        sigma = 6 grey levels.
    """
    target = ellipse(55.0, 30.0)
    objects = [
        (rounded_rectangle(110.0, 70.0, 12.0, angle=0.4), "red"),
        (random_blob(50.0, seed=4, roughness=0.2), "green"),
        (ellipse(60.0, 38.0, angle=-0.7), "blue"),
        (rounded_rectangle(80.0, 55.0, 20.0, angle=1.1), "yellow"),
    ]
    return [
        render_scene(obj, target, layout=SceneLayout(colour=colour, target_rotation=0.5), seed=k)
        for k, (obj, colour) in enumerate(objects)
    ]


def _skimage_best(frame, max_iter: int) -> tuple[float, float, str, int]:
    """Best IoU of morphological Chan-Vese over channels and iterations, and its time."""
    try:
        from skimage.segmentation import disk_level_set, morphological_chan_vese
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError(
            "the comparison needs scikit-image (a benchmark-only dependency): "
            "pip install 'shapegrasp[bench]'"
        ) from exc
    rgb = frame.rgb
    lab = cv2.cvtColor(rgb, cv2.COLOR_BGR2Lab)
    channels = {
        "Lab a*": lab[..., 1],
        "Lab b*": lab[..., 2],
        "HSV saturation": cv2.cvtColor(rgb, cv2.COLOR_BGR2HSV)[..., 1],
    }
    sx, sy = (int(round(v)) for v in frame.object_seed)
    best = (-1.0, math.inf, "", 0)
    for name, channel in channels.items():
        image = channel.astype(np.float64) / 255.0
        init = disk_level_set(image.shape, center=(sy, sx), radius=10)
        scores: list[float] = []
        stamps: list[float] = []
        overhead = [0.0]

        def score(level_set, scores=scores, stamps=stamps, overhead=overhead) -> None:
            enter = time.perf_counter()
            stamps.append(enter - overhead[0])
            _, labels = cv2.connectedComponents(level_set.astype(np.uint8), connectivity=4)
            label = labels[sy, sx]
            mask = labels == label if label else np.zeros(labels.shape, dtype=bool)
            scores.append(iou(mask, frame.object_mask))
            overhead[0] += time.perf_counter() - enter

        start = time.perf_counter()
        morphological_chan_vese(image, max_iter, init_level_set=init, iter_callback=score)
        k = int(np.argmax(scores))
        elapsed = stamps[k] - start
        if scores[k] > best[0]:
            best = (scores[k], elapsed, name, k)
    return best


def run(
    report: Callable[[str], object] = print,
    repeats: int = 20,
    *,
    compare: bool = True,
    skimage_iter: int = 100,
    track_steps: int = 20,
) -> dict:
    """Measure the vision figures of issue 5 and print them.

    Parameters
    ----------
    report : callable
        Where the lines go (``print`` by default).
    repeats : int
        Timed repetitions of ``detect_contour`` per frame.
    compare : bool
        Whether to run the scikit-image comparison (the slow part, about 30 s).
    skimage_iter : int
        Iterations given to ``morphological_chan_vese`` (it keeps its best one).
    track_steps : int
        Frames of the tracking sequence (the object pushed by 1 mm each).

    Returns
    -------
    dict
        ``detect_ms`` (median over all frames), ``track_ms`` (median step),
        ``ours_iou`` and ``track_iou`` (worst frame), ``mixture_detect_ms`` and
        ``mixture_iou`` (the same for ``region_model="mixture"``), and with ``compare``:
        ``skimage_ms`` (median), ``skimage_iou`` and ``ours_mean_iou`` (means over the
        frames), ``speedup`` (``skimage_ms / detect_ms``), ``iou_equal_or_better`` and
        ``per_frame``.
    """
    frames = bench_frames()
    out: dict = {"frames": len(frames), "size": frames[0].rgb.shape[1::-1]}
    for frame in frames:  # warm caches and imports outside the timings
        detect_contour(frame.rgb, frame.object_seed)
    detect_ms, ours_iou = [], []
    for frame in frames:
        contour = detect_contour(frame.rgb, frame.object_seed)
        ours_iou.append(iou(fill_contour(contour, frame.rgb.shape), frame.object_mask))
        detect_ms.append(
            1e3
            * median_time(
                lambda frame=frame: detect_contour(frame.rgb, frame.object_seed),
                repeats,
                warm_up=False,
            )[0]
        )
    out["detect_ms"] = float(np.median(detect_ms))
    out["ours_iou"] = float(min(ours_iou))
    w, h = out["size"]
    report(f"vision bench: {len(frames)} rendered {w} x {h} frames, noise 6 grey levels")
    report(
        f"  detect_contour: median {out['detect_ms']:.1f} ms per frame "
        f"(target <= 30 ms); IoU {', '.join(f'{v:.4f}' for v in ours_iou)}"
    )
    mixture_ms, mixture_iou = [], []
    for frame in frames:

        def mixture(frame=frame):
            return detect_contour(frame.rgb, frame.object_seed, region_model="mixture")

        contour = mixture()  # also warms the mixture path's caches
        mixture_iou.append(iou(fill_contour(contour, frame.rgb.shape), frame.object_mask))
        mixture_ms.append(1e3 * median_time(mixture, repeats, warm_up=False)[0])
    out["mixture_detect_ms"] = float(np.median(mixture_ms))
    out["mixture_iou"] = float(min(mixture_iou))
    report(
        f"  detect_contour, region_model='mixture': median {out['mixture_detect_ms']:.1f} ms "
        f"per frame (target <= 30 ms); IoU {', '.join(f'{v:.4f}' for v in mixture_iou)}"
    )

    base = rounded_rectangle(100.0, 65.0, 12.0, angle=0.3)
    seq = [render_scene(base + [float(k), 0.5 * k], seed=100 + k) for k in range(track_steps)]
    previous = detect_contour(seq[0].rgb, seq[0].object_seed)
    step_ms, track_iou = [], []
    for frame in seq[1:]:
        seconds, previous = timed(
            lambda frame=frame, previous=previous: track_contour(frame.rgb, previous)
        )
        step_ms.append(1e3 * seconds)
        track_iou.append(iou(fill_contour(previous, frame.rgb.shape), frame.object_mask))
    out["track_ms"] = float(np.median(step_ms))
    out["track_iou"] = float(min(track_iou))
    report(
        f"  track_contour: median {out['track_ms']:.1f} ms per step over {len(step_ms)} "
        f"steps of 1 mm (target <= 10 ms); worst IoU {out['track_iou']:.4f}"
    )
    if not compare:
        return out

    per_frame = []
    for frame, ms, ours in zip(frames, detect_ms, ours_iou, strict=True):
        sk_iou, sk_s, channel, k = _skimage_best(frame, skimage_iter)
        per_frame.append(
            {
                "ours_ms": ms,
                "ours_iou": ours,
                "skimage_ms": 1e3 * sk_s,
                "skimage_iou": sk_iou,
                "skimage_channel": channel,
                "skimage_iter": k,
                "speedup": 1e3 * sk_s / ms,
            }
        )
        report(
            f"  frame {len(per_frame)}: ours {ms:.1f} ms IoU {ours:.4f} | "
            f"morphological_chan_vese ({channel}, best at iteration {k}) {1e3 * sk_s:.0f} ms "
            f"IoU {sk_iou:.4f} | {1e3 * sk_s / ms:.0f} x faster"
        )
    out["per_frame"] = per_frame
    out["skimage_ms"] = float(np.median([p["skimage_ms"] for p in per_frame]))
    out["skimage_iou"] = float(np.mean([p["skimage_iou"] for p in per_frame]))
    out["ours_mean_iou"] = float(np.mean(ours_iou))
    out["speedup"] = out["skimage_ms"] / out["detect_ms"]
    better = out["ours_mean_iou"] >= out["skimage_iou"]
    report(
        f"  ours {out['detect_ms']:.1f} ms, mean IoU {out['ours_mean_iou']:.4f} | "
        f"morphological_chan_vese {out['skimage_ms']:.0f} ms, mean IoU "
        f"{out['skimage_iou']:.4f} | ratio {out['speedup']:.0f} x (target >= 50 x at equal "
        f"or better IoU: {'met' if better and out['speedup'] >= 50 else 'NOT met'})"
    )
    out["iou_equal_or_better"] = better
    return out


if __name__ == "__main__":
    run()
