"""Detection backends behind one interface: boxes with class and score, scripted classes only.

- :class:`SimColorDetector` reads the built-in simulator's frames from the image alone
  (class colour and shape), robust to defocus blur and to exposure changes;
- :class:`HogPersonDetector` is OpenCV's HOG + linear SVM people detector (no download);
- :class:`YoloOnnxDetector` runs a user-supplied YOLO ONNX model with onnxruntime.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from runtime.classes import CLASS_COLORS_RGB
from runtime.frame import CameraFrame, Detection
from runtime.perception.errors import DetectorUnavailableError, PerceptionError
from shotlang.plan import Plan, TargetSpec

#: Names other detectors (COCO, VOC) give to the project's classes.
CLASS_ALIASES: dict[str, str] = {
    'airplane': 'plane',
    'aeroplane': 'plane',
    'aircraft': 'plane',
    'pedestrian': 'person',
    'people': 'person',
    'automobile': 'car',
}

YOLO_HELP = ('supply a YOLO model exported to ONNX and its class names, one per line: '
             '--yolo-model PATH --yolo-names PATH')


class Detector(Protocol):
    """Finds targets in one image."""

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Boxes (px) of the scripted targets' classes seen in ``frame``."""


def canonical_class(name: str) -> str:
    """The project's name for a detector's class name (``'airplane'`` → ``'plane'``)."""
    key = name.strip().lower()
    return CLASS_ALIASES.get(key, key)


# ---------------------------------------------------------------------------------------------
# Simulator frames: colour and shape


@dataclass(frozen=True)
class ColorSettings:
    """Thresholds of the colour segmentation (hue in degrees, saturation and value in 0..1)."""

    #: Largest hue difference to the class colour for a chromatic class.
    hue_tol_deg: float = 14.0
    #: Smallest saturation, as a fraction of the class colour's own, for a chromatic class.
    saturation_min_fraction: float = 0.35
    #: A class colour with saturation below this is treated as neutral (white, grey).
    neutral_saturation: float = 0.2
    #: Neutral classes: largest saturation (a hazy horizon is about 0.13), and smallest value
    #: relative to the image's bright end (the shaded grey parts of a white plane are about 0.45).
    neutral_saturation_max: float = 0.09
    neutral_value_min_fraction: float = 0.35
    #: Pixels darker than this (0..1, after brightness normalisation) carry no usable hue.
    value_min: float = 0.08
    #: A dominant image colour whose chroma is farther than this from a class colour is
    #: background for that class: a pixel nearer to it than to the class colour is not the class
    #: (a forest floor whose hue is close to a cactus's).
    background_chroma_min: float = 0.15
    #: Smallest blob area (px²).
    min_area_px: int = 12
    #: Largest ratio between a blob's size and the size its class should have at its depth.
    size_ratio_max: float = 3.0


def _hsv(rgb: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """Hue (deg), saturation (0..1) and brightness-normalised value (0..1) of an RGB image."""
    img = rgb.astype(np.float32) / 255.0
    # Exposure: rescale so the image's bright end (99th percentile of max(R,G,B)) is white,
    # which undoes a dark exposure; hue and saturation are unchanged by a global gain.
    vmax = img.max(axis=2)
    ref = float(np.percentile(vmax, 99.0))
    gain = 1.0 / max(ref, 1e-3)
    hsv = np.asarray(cv2.cvtColor(img, cv2.COLOR_RGB2HSV), dtype=np.float32)
    value = np.clip(hsv[..., 2] * np.float32(gain), 0.0, 1.0).astype(np.float32)
    return hsv[..., 0], hsv[..., 1], value


#: Weight of the (normalised) value against the chroma in the colour features.
_VALUE_WEIGHT = 0.5


def _features(hue: NDArray[np.float32], sat: NDArray[np.float32], val: NDArray[np.float32]) -> NDArray[np.float32]:
    """Colour features (…, 3): chroma as a 2-D vector (saturation at the hue angle) and weighted value."""
    rad = np.deg2rad(hue)
    return np.stack([sat * np.cos(rad), sat * np.sin(rad), _VALUE_WEIGHT * val], axis=-1).astype(np.float32)


def background_colours(feat: NDArray[np.float32], k: int = 4, step: int = 4,
                       min_share: float = 0.1) -> NDArray[np.float32]:
    """The dominant colours (features) of an image: the k-means centres over every ``step``-th
    pixel that hold at least ``min_share`` of the pixels (sky, ground; a target is rarely that big)."""
    sample = np.ascontiguousarray(feat[::step, ::step].reshape(-1, 3))
    if len(sample) < k:
        return np.zeros((0, 3), np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 1e-3)
    cv2.setRNGSeed(0)
    _, labels, centres = cv2.kmeans(sample, k, None, criteria, 1, cv2.KMEANS_PP_CENTERS)
    share = np.bincount(np.asarray(labels).reshape(-1), minlength=k) / len(sample)
    return np.asarray(centres, dtype=np.float32)[share >= min_share]


def _class_hsv(cls: str) -> tuple[float, float, float]:
    rgb = np.array([[CLASS_COLORS_RGB[cls]]], dtype=np.float32) / 255.0
    h, s, v = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[0, 0]
    return float(h), float(s), float(v)


class SimColorDetector:
    """Detector for the built-in simulator: segments each scripted class by its paint colour.

    Per class: a hue/saturation mask (or, for a neutral colour such as the plane's white, low
    saturation and a bright value relative to the image), a morphological opening and closing
    that also bridges the soft edges of a defocused target, connected components, and a shape
    check: a blob's size must be within ``size_ratio_max`` of the size the target should have
    at the blob's depth (when the frame has depth), which rejects ground and sky patches.
    """

    def __init__(self, targets: Sequence[TargetSpec], settings: ColorSettings = ColorSettings()) -> None:
        self.settings = settings
        self.targets = tuple(targets)
        unknown = sorted({t.cls for t in self.targets} - set(CLASS_COLORS_RGB))
        if unknown:
            msg = f'the simulator paints no class {unknown[0]!r}; known classes: {sorted(CLASS_COLORS_RGB)}'
            raise PerceptionError(msg)
        self.classes = tuple(sorted({t.cls for t in self.targets}))
        self._sizes = {c: [(t.height_m, t.width_m) for t in self.targets if t.cls == c] for c in self.classes}
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))

    def mask(self, frame: CameraFrame, cls: str) -> NDArray[np.uint8]:
        """Binary mask (0/255) of the pixels painted in ``cls``'s colour."""
        hue, sat, val = _hsv(frame.rgb)
        feat = _features(hue, sat, val)
        return self._mask(hue, sat, val, cls, frame.depth_m, feat, background_colours(feat))

    def _mask(self, hue: NDArray[np.float32], sat: NDArray[np.float32], val: NDArray[np.float32],
              cls: str, depth_m: NDArray[np.float32] | None = None, feat: NDArray[np.float32] | None = None,
              background: NDArray[np.float32] | None = None) -> NDArray[np.uint8]:
        s = self.settings
        h0, s0, v0 = _class_hsv(cls)
        if s0 < s.neutral_saturation:
            m = (sat <= s.neutral_saturation_max) & (val >= s.neutral_value_min_fraction)
            if depth_m is not None:
                # A white target against a pale or over-exposed sky differs from it only in
                # depth: the sky has none.
                m &= depth_m > 0.0
        else:
            dh = np.abs(hue - h0)
            dh = np.minimum(dh, 360.0 - dh)
            m = (dh <= s.hue_tol_deg) & (sat >= s.saturation_min_fraction * s0) & (val >= s.value_min)
            if feat is not None and background is not None and len(background):
                ref = _features(*(np.array([x], np.float32) for x in (h0, s0, v0))).reshape(3)
                far = np.linalg.norm(background[:, :2] - ref[:2], axis=1) > s.background_chroma_min
                if far.any() and m.any():
                    f = feat[m]
                    d_cls = np.linalg.norm(f - ref, axis=-1)
                    d_bg = np.min(np.linalg.norm(f[:, None, :] - background[far][None, :, :], axis=-1), axis=-1)
                    m[m] = d_cls < d_bg
        out = np.asarray(cv2.morphologyEx(m.astype(np.uint8) * 255, cv2.MORPH_OPEN, self._kernel), dtype=np.uint8)
        return np.asarray(cv2.morphologyEx(out, cv2.MORPH_CLOSE, self._kernel, iterations=2), dtype=np.uint8)

    @staticmethod
    def _blob_depth_m(frame: CameraFrame, box: tuple[int, int, int, int]) -> float | None:
        """Near depth (10th percentile of the valid readings, m) inside a blob's box."""
        if frame.depth_m is None:
            return None
        x, y, w, h = box
        patch = frame.depth_m[y:y + h, x:x + w]
        good = patch[np.isfinite(patch) & (patch > 0.0)]
        return float(np.percentile(good, 10.0)) if good.size else None

    def _size_ok(self, frame: CameraFrame, cls: str, box: tuple[int, int, int, int], rho: float | None) -> bool:
        """True when the blob's size matches a target of ``cls`` at the blob's depth ``rho`` (m)."""
        x, y, w, h = box
        H, W = frame.rgb.shape[:2]
        if frame.depth_m is None or rho is None:
            # Nothing to size it by (no depth, or beyond the depth camera's range): reject only
            # what spans the image (a horizon band) or covers a large part of it.
            spans = (x <= 1 and x + w >= W - 1) or (y <= 1 and y + h >= H - 1)
            return not spans and w * h <= 0.25 * W * H
        fx, fy = float(frame.K[0, 0]), float(frame.K[1, 1])
        r = self.settings.size_ratio_max
        for height_m, width_m in self._sizes[cls]:
            # The apparent width of a turning target lies between its width and its length: allow
            # the larger of the two in either direction.
            big = max(height_m, width_m)
            exp_w, exp_h = fx * big / rho, fy * big / rho
            cut = x <= 1 or y <= 1 or x + w >= W - 1 or y + h >= H - 1
            if w <= r * exp_w and h <= r * exp_h and (cut or max(w, h) >= fx * min(height_m, width_m) / rho / r):
                return True
        return False

    def _merge(self, frame: CameraFrame, cls: str, blobs: list[tuple[int, int, int, int, int]]
               ) -> list[tuple[int, int, int, int, int, float | None]]:
        """Blobs of one class joined when they are close in the image and in depth.

        Defocus blur washes out thin joints (the neck of a fin, a bright wing root) and splits
        one target into several blobs; two blobs closer than a third of the target's smaller
        size, at depths within its larger size, are parts of one target.
        """
        items = [(x, y, x + w, y + h, a, self._blob_depth_m(frame, (x, y, w, h))) for x, y, w, h, a in blobs]
        if frame.depth_m is None:
            return [(x0, y0, x1 - x0, y1 - y0, a, rho) for x0, y0, x1, y1, a, rho in items]
        small = min(min(hw) for hw in self._sizes[cls])
        large = max(max(hw) for hw in self._sizes[cls])
        fx = float(frame.K[0, 0])
        merged = True
        while merged and len(items) > 1:
            merged = False
            for i in range(len(items)):
                for j in range(i + 1, len(items)):
                    a, b = items[i], items[j]
                    if a[5] is None or b[5] is None or abs(a[5] - b[5]) > large:
                        continue
                    gap = max(a[0] - b[2], b[0] - a[2], a[1] - b[3], b[1] - a[3], 0)
                    if gap <= fx * small / min(a[5], b[5]) / 3.0:
                        items[i] = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]),
                                    a[4] + b[4], min(a[5], b[5]))
                        del items[j]
                        merged = True
                        break
                if merged:
                    break
        return [(x0, y0, x1 - x0, y1 - y0, a, rho) for x0, y0, x1, y1, a, rho in items]

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Boxes of every blob (or group of nearby blobs) of a scripted class's colour with a plausible size."""
        hue, sat, val = _hsv(frame.rgb)
        feat = _features(hue, sat, val)
        background = background_colours(feat)
        out: list[Detection] = []
        for cls in self.classes:
            found = self._detect_class(frame, cls, self._mask(hue, sat, val, cls, frame.depth_m, feat, background))
            if not found and frame.depth_m is not None and _class_hsv(cls)[1] < self.settings.neutral_saturation:
                # A white target beyond the depth camera's range has no depth either: colour alone.
                found = self._detect_class(frame, cls, self._mask(hue, sat, val, cls, None))
            out.extend(found)
        return out

    def _detect_class(self, frame: CameraFrame, cls: str, mask: NDArray[np.uint8]) -> list[Detection]:
        n, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        blobs = [tuple(int(v) for v in stats[k]) for k in range(1, n) if stats[k][4] >= self.settings.min_area_px]
        out = []
        for x, y, w, h, area, rho in self._merge(frame, cls, blobs):  # type: ignore[arg-type]
            if not self._size_ok(frame, cls, (x, y, w, h), rho):
                continue
            fill = area / float(w * h)
            out.append(Detection(cls, min(1.0, 0.5 + 0.5 * fill), float(x), float(y), float(x + w),
                                 float(y + h), frame.camera))
        return out


# ---------------------------------------------------------------------------------------------
# Real footage: OpenCV HOG people detector


class HogPersonDetector:
    """OpenCV's HOG + linear SVM pedestrian detector (Dalal-Triggs), class ``person``."""

    def __init__(self, upscale: float = 1.0, win_stride_px: int = 8, scale_step: float = 1.05,
                 hit_threshold: float = 0.0) -> None:
        if not hasattr(cv2, 'HOGDescriptor'):
            msg = ('this OpenCV build has no HOGDescriptor (OpenCV 5 moved it out of the main '
                   'package): install opencv-contrib-python-headless')
            raise DetectorUnavailableError(msg)
        self._hog = cv2.HOGDescriptor()
        self._hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())  # type: ignore[attr-defined]
        self.upscale = upscale
        self.win_stride_px = win_stride_px
        self.scale_step = scale_step
        self.hit_threshold = hit_threshold

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Person boxes (px) in ``frame``; the score is the SVM margin squashed to 0..1."""
        gray = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY)
        if self.upscale != 1.0:
            gray = cv2.resize(gray, None, fx=self.upscale, fy=self.upscale, interpolation=cv2.INTER_LINEAR)
        stride = (self.win_stride_px, self.win_stride_px)
        rects, weights = self._hog.detectMultiScale(gray, hitThreshold=self.hit_threshold, winStride=stride,
                                                    padding=(8, 8), scale=self.scale_step)
        out = []
        for (x, y, w, h), wt in zip(np.asarray(rects).reshape(-1, 4), np.asarray(weights).reshape(-1), strict=True):
            s = 1.0 / self.upscale
            score = 1.0 / (1.0 + math.exp(-float(wt)))
            out.append(Detection('person', score, x * s, y * s, (x + w) * s, (y + h) * s, frame.camera))
        return out


# ---------------------------------------------------------------------------------------------
# A user's YOLO model (ONNX)


def read_class_names(path: str | Path) -> list[str]:
    """Class names of a model, one per line (blank lines and ``#`` comments ignored)."""
    p = Path(path)
    if not p.is_file():
        msg = f'class names file {str(p)!r} not found; {YOLO_HELP}'
        raise DetectorUnavailableError(msg)
    names = [ln.strip() for ln in p.read_text(encoding='utf-8').splitlines()]
    names = [n for n in names if n and not n.startswith('#')]
    if not names:
        msg = f'class names file {str(p)!r} holds no names; {YOLO_HELP}'
        raise DetectorUnavailableError(msg)
    return names


@dataclass(frozen=True)
class Letterbox:
    """How an image was fitted into the network input: scale, then padding (px)."""

    scale: float
    pad_u_px: float
    pad_v_px: float

    def to_image(self, boxes_xyxy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Boxes (n, 4) from network-input pixels back to image pixels."""
        out = np.array(boxes_xyxy, dtype=float, copy=True)
        out[:, [0, 2]] = (out[:, [0, 2]] - self.pad_u_px) / self.scale
        out[:, [1, 3]] = (out[:, [1, 3]] - self.pad_v_px) / self.scale
        return out


def letterbox(rgb: NDArray[np.uint8], width_px: int, height_px: int,
              fill: int = 114) -> tuple[NDArray[np.uint8], Letterbox]:
    """Resize ``rgb`` keeping its aspect ratio to fit (width, height), centred on a grey pad."""
    h, w = rgb.shape[:2]
    scale = min(width_px / w, height_px / h)
    nw, nh = max(1, round(w * scale)), max(1, round(h * scale))
    resized = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_LINEAR)
    pad_u, pad_v = (width_px - nw) // 2, (height_px - nh) // 2
    out = np.full((height_px, width_px, 3), fill, dtype=np.uint8)
    out[pad_v:pad_v + nh, pad_u:pad_u + nw] = resized
    return out, Letterbox(scale, float(pad_u), float(pad_v))


def decode_yolo(output: NDArray[np.floating], n_classes: int
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Candidate boxes (n, 4) xyxy in input pixels, scores (n,) and class ids (n,) of a YOLO output.

    Layouts: YOLOv5/v7 (1, n, 5 + C) rows [cx, cy, w, h, objectness, C class scores] (score =
    objectness × class score); YOLOv8/v11 (1, 4 + C, n) columns [cx, cy, w, h, C class scores]
    (also accepted transposed); end-to-end exports with NMS inside (YOLOv10, ``nms=True``)
    (1, n, 6) rows [x1, y1, x2, y2, score, class id].
    """
    a = np.asarray(output, dtype=np.float64)
    if a.ndim == 3 and a.shape[0] == 1:
        a = a[0]
    if a.ndim != 2:
        msg = f'YOLO output of shape {np.shape(output)} is not (1, n, 5+C) or (1, 4+C, n)'
        raise PerceptionError(msg)
    if a.shape[1] == 6 and n_classes != 1:
        ids6 = a[:, 5].astype(np.int64)
        if np.any((ids6 < 0) | (ids6 >= n_classes)):
            msg = f'YOLO output class ids {sorted(set(ids6.tolist()))} do not fit {n_classes} class names'
            raise PerceptionError(msg)
        return a[:, :4].copy(), a[:, 4].copy(), ids6
    if a.shape[1] == 5 + n_classes:
        rows = a
        cls_scores = rows[:, 5:] * rows[:, 4:5]
    elif a.shape[0] == 4 + n_classes:
        rows = a.T
        cls_scores = rows[:, 4:]
    elif a.shape[1] == 4 + n_classes:
        rows = a
        cls_scores = rows[:, 4:]
    else:
        msg = (f'YOLO output of shape {np.shape(output)} does not fit {n_classes} class names '
               f'(expected a dimension of {4 + n_classes} or {5 + n_classes}); is the names file right?')
        raise PerceptionError(msg)
    ids = np.argmax(cls_scores, axis=1) if len(rows) else np.zeros(0, dtype=np.int64)
    scores = cls_scores[np.arange(len(rows)), ids] if len(rows) else np.zeros(0)
    cx, cy, w, h = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    boxes = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], axis=1)
    return boxes, scores, ids.astype(np.int64)


def non_max_suppression(boxes_xyxy: NDArray[np.float64], scores: NDArray[np.float64], ids: NDArray[np.int64],
                        score_threshold: float, iou_threshold: float) -> list[int]:
    """Indices kept by per-class non-maximum suppression (OpenCV's batched NMS)."""
    if len(boxes_xyxy) == 0:
        return []
    xywh = [[float(b[0]), float(b[1]), float(b[2] - b[0]), float(b[3] - b[1])] for b in boxes_xyxy]
    keep = cv2.dnn.NMSBoxesBatched(xywh, [float(s) for s in scores], [int(i) for i in ids],
                                   score_threshold, iou_threshold)
    return sorted(int(k) for k in np.asarray(keep).reshape(-1))


class YoloOnnxDetector:
    """A user's YOLO model (ONNX, run by onnxruntime) with its class-names file."""

    def __init__(self, model_path: str | Path | None, names_path: str | Path | None,
                 classes: Iterable[str] | None = None, score_threshold: float = 0.25,
                 iou_threshold: float = 0.45, input_size_px: tuple[int, int] = (640, 640)) -> None:
        if model_path is None or names_path is None:
            missing = 'model' if model_path is None else 'class names'
            msg = f'the yolo detector needs a {missing} file; {YOLO_HELP}'
            raise DetectorUnavailableError(msg)
        if not Path(model_path).is_file():
            msg = f'YOLO model {str(model_path)!r} not found; {YOLO_HELP}'
            raise DetectorUnavailableError(msg)
        self.names = read_class_names(names_path)
        try:
            import onnxruntime as ort
        except ImportError:
            msg = 'the yolo detector needs onnxruntime: pip install onnxruntime'
            raise DetectorUnavailableError(msg) from None
        try:
            self._session: Any = ort.InferenceSession(str(model_path), providers=['CPUExecutionProvider'])
        except Exception as exc:  # onnxruntime raises its own untyped errors on a bad file
            msg = f'cannot load YOLO model {str(model_path)!r}: {exc}'
            raise DetectorUnavailableError(msg) from None
        inp = self._session.get_inputs()[0]
        self._input_name = inp.name
        shape = list(inp.shape)
        # A fixed input size in the model wins over the default; dynamic axes are strings/None.
        h = shape[2] if len(shape) == 4 and isinstance(shape[2], int) else input_size_px[1]
        w = shape[3] if len(shape) == 4 and isinstance(shape[3], int) else input_size_px[0]
        self.input_size_px = (int(w), int(h))
        self.classes = None if classes is None else frozenset(classes)
        self.score_threshold = score_threshold
        self.iou_threshold = iou_threshold

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Boxes of the scripted classes after confidence filter and per-class NMS."""
        w, h = self.input_size_px
        img, lb = letterbox(frame.rgb, w, h)
        blob = (img.astype(np.float32) / 255.0).transpose(2, 0, 1)[None]
        output = self._session.run(None, {self._input_name: blob})[0]
        boxes, scores, ids = decode_yolo(output, len(self.names))
        names = [canonical_class(n) for n in self.names]
        wanted = np.array([self.classes is None or names[i] in self.classes for i in ids], dtype=bool)
        good = (scores >= self.score_threshold) & wanted
        boxes, scores, ids = boxes[good], scores[good], ids[good]
        keep = non_max_suppression(boxes, scores, ids, self.score_threshold, self.iou_threshold)
        img_boxes = lb.to_image(boxes[keep]) if keep else np.zeros((0, 4))
        H, W = frame.rgb.shape[:2]
        out = []
        for b, k in zip(img_boxes, keep, strict=True):
            u0, v0 = float(np.clip(b[0], 0, W)), float(np.clip(b[1], 0, H))
            u1, v1 = float(np.clip(b[2], 0, W)), float(np.clip(b[3], 0, H))
            if u1 > u0 and v1 > v0:
                out.append(Detection(names[ids[k]], float(scores[k]), u0, v0, u1, v1, frame.camera))
        return out


class ClassFilter:
    """Wraps a detector and keeps only the classes of the plan's targets."""

    def __init__(self, inner: Detector, classes: Iterable[str]) -> None:
        self.inner = inner
        self.classes = frozenset(classes)

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """The inner detector's boxes of a kept class."""
        return [d for d in self.inner.detect(frame) if canonical_class(d.cls) in self.classes]


def make_detector(kind: str, plan: Plan, model_path: str | Path | None = None,
                  names_path: str | Path | None = None) -> Detector:
    """The detector ``kind`` ('sim', 'hog' or 'yolo') for ``plan``, keeping only its targets' classes."""
    classes = {t.cls for t in plan.targets}
    if kind == 'sim':
        return SimColorDetector(plan.targets)
    if kind == 'hog':
        if 'person' not in classes:
            msg = f'the hog detector finds persons only; the script\'s targets are {sorted(classes)}'
            raise PerceptionError(msg)
        return ClassFilter(HogPersonDetector(), classes)
    if kind == 'yolo':
        return YoloOnnxDetector(model_path, names_path, classes=classes)
    msg = f'unknown detector {kind!r}; choose sim, hog or yolo'
    raise PerceptionError(msg)
