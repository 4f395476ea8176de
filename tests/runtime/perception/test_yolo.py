"""YOLO backend: letterbox, output decoding, NMS and class filter, on a tiny ONNX model built here."""

from __future__ import annotations

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

from runtime.frame import CameraFrame
from runtime.perception import (
    DetectorUnavailableError,
    PerceptionError,
    YoloOnnxDetector,
    decode_yolo,
    letterbox,
    make_detector,
    non_max_suppression,
)
from tests.plans import cowboy_shot_plan

NAMES = ['person', 'airplane', 'dog']

# Candidates in a 64×64 network input, YOLOv5 rows [cx, cy, w, h, objectness, p(person), p(airplane), p(dog)].
CANDIDATES_V5 = np.array([
    [32.0, 32.0, 10.0, 20.0, 1.0, 0.9, 0.05, 0.05],   # person
    [32.5, 32.0, 10.0, 20.0, 1.0, 0.8, 0.10, 0.10],   # the same person again: NMS removes it
    [10.0, 25.0, 8.0, 4.0, 0.9, 0.1, 0.80, 0.10],     # airplane → plane, score 0.72
    [50.0, 40.0, 6.0, 6.0, 1.0, 0.0, 0.05, 0.95],     # dog: not a scripted class
    [20.0, 40.0, 6.0, 6.0, 0.1, 0.9, 0.05, 0.05],     # person below the score threshold (0.09)
], dtype=np.float32)


def _model(path, output):
    """An ONNX graph whose output is ``output`` (+ 0 × the input's mean) for a 1×3×64×64 input."""
    images = helper.make_tensor_value_info('images', TensorProto.FLOAT, [1, 3, 64, 64])
    out = helper.make_tensor_value_info('output0', TensorProto.FLOAT, list(output.shape))
    nodes = [
        helper.make_node('ReduceMean', ['images'], ['mean'], keepdims=0),
        helper.make_node('Mul', ['mean', 'zero'], ['nothing']),
        helper.make_node('Add', ['boxes', 'nothing'], ['output0']),
    ]
    inits = [numpy_helper.from_array(output.astype(np.float32), 'boxes'),
             numpy_helper.from_array(np.array(0.0, np.float32), 'zero')]
    graph = helper.make_graph(nodes, 'tiny-yolo', [images], [out], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid('', 17)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


@pytest.fixture()
def names_file(tmp_path):
    p = tmp_path / 'coco.names'
    p.write_text('\n'.join(NAMES) + '\n')
    return p


def _frame():
    return CameraFrame(0.0, 'perception', np.zeros((360, 640, 3), np.uint8), None, np.eye(3), np.eye(3), np.zeros(3))


def test_letterbox_fits_a_wide_image_in_the_middle_of_a_square_input():
    img, lb = letterbox(np.full((360, 640, 3), 200, np.uint8), 64, 64)
    assert img.shape == (64, 64, 3)
    assert (lb.scale, lb.pad_u_px, lb.pad_v_px) == (0.1, 0.0, 14.0)
    assert img[0, 0, 0] == 114 and img[32, 32, 0] == 200


def test_letterbox_maps_input_boxes_back_to_image_pixels():
    _, lb = letterbox(np.zeros((360, 640, 3), np.uint8), 64, 64)
    np.testing.assert_allclose(lb.to_image(np.array([[27.0, 22.0, 37.0, 42.0]])), [[270.0, 80.0, 370.0, 280.0]])


def test_decode_yolov5_scores_are_objectness_times_class():
    boxes, scores, ids = decode_yolo(CANDIDATES_V5[None], 3)
    np.testing.assert_allclose(scores, [0.9, 0.8, 0.72, 0.95, 0.09], rtol=1e-6)
    assert ids.tolist() == [0, 0, 1, 2, 0]
    np.testing.assert_allclose(boxes[0], [27.0, 22.0, 37.0, 42.0])


def test_decode_yolov8_layout_gives_the_same_boxes():
    v8 = np.concatenate([CANDIDATES_V5[:, :4], CANDIDATES_V5[:, 5:] * CANDIDATES_V5[:, 4:5]], axis=1).T[None]
    boxes, scores, ids = decode_yolo(v8, 3)
    np.testing.assert_allclose(boxes[2], [6.0, 23.0, 14.0, 27.0])
    np.testing.assert_allclose(scores[:3], [0.9, 0.8, 0.72], rtol=1e-6)
    assert ids.tolist() == [0, 0, 1, 2, 0]


def test_decode_end_to_end_layout_reads_corners_score_and_class():
    e2e = np.array([[[27.0, 22.0, 37.0, 42.0, 0.9, 0.0], [6.0, 23.0, 14.0, 27.0, 0.7, 1.0]]])
    boxes, scores, ids = decode_yolo(e2e, 3)
    np.testing.assert_allclose(boxes[1], [6.0, 23.0, 14.0, 27.0])
    np.testing.assert_allclose(scores, [0.9, 0.7])
    assert ids.tolist() == [0, 1]


def test_decode_end_to_end_rejects_class_ids_beyond_the_names():
    with pytest.raises(PerceptionError, match=r'class ids \[7\] do not fit 3'):
        decode_yolo(np.array([[[0.0, 0.0, 1.0, 1.0, 0.9, 7.0]]]), 3)


def test_decode_rejects_an_output_that_does_not_fit_the_names():
    with pytest.raises(PerceptionError, match='does not fit 80 class names'):
        decode_yolo(CANDIDATES_V5[None], 80)


def test_nms_keeps_the_best_of_overlapping_boxes_of_one_class():
    boxes, scores, ids = decode_yolo(CANDIDATES_V5[None], 3)
    assert non_max_suppression(boxes, scores, ids, 0.25, 0.45) == [0, 2, 3]


def test_yolo_detector_returns_scripted_classes_in_image_pixels(tmp_path, names_file):
    model = _model(tmp_path / 'tiny.onnx', CANDIDATES_V5[None])
    det = YoloOnnxDetector(model, names_file, classes={'person', 'plane'})
    assert det.input_size_px == (64, 64)
    out = det.detect(_frame())
    assert [(d.cls, round(d.score, 2)) for d in out] == [('person', 0.9), ('plane', 0.72)]
    p = out[0]
    assert (p.u_min_px, p.v_min_px, p.u_max_px, p.v_max_px) == pytest.approx((270.0, 80.0, 370.0, 280.0), abs=1e-3)


def test_yolo_detector_reads_the_yolov8_layout(tmp_path, names_file):
    v8 = np.concatenate([CANDIDATES_V5[:, :4], CANDIDATES_V5[:, 5:] * CANDIDATES_V5[:, 4:5]], axis=1).T[None]
    det = YoloOnnxDetector(_model(tmp_path / 'v8.onnx', v8), names_file, classes={'person'})
    assert [d.cls for d in det.detect(_frame())] == ['person']


def test_yolo_without_a_model_says_how_to_supply_one():
    with pytest.raises(DetectorUnavailableError, match='--yolo-model PATH --yolo-names PATH'):
        make_detector('yolo', cowboy_shot_plan())


def test_yolo_with_a_missing_model_file_names_it(tmp_path, names_file):
    with pytest.raises(DetectorUnavailableError, match="not-there.onnx' not found"):
        YoloOnnxDetector(tmp_path / 'not-there.onnx', names_file)


def test_yolo_with_an_empty_names_file_is_an_error(tmp_path):
    model = _model(tmp_path / 'tiny.onnx', CANDIDATES_V5[None])
    empty = tmp_path / 'empty.names'
    empty.write_text('\n# nothing\n')
    with pytest.raises(DetectorUnavailableError, match='holds no names'):
        YoloOnnxDetector(model, empty)
