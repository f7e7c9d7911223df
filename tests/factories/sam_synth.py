"""Tiny ONNX models with the input and output names and shapes of a SAM export.

The encoder's embedding is the mean of the normalised RGB channels (bright pixels are
positive); the decoder returns it resized as the mask logits. Nothing is downloaded:
both are built with ``onnx.helper`` into a folder as ``tiny_encoder.onnx`` and
``tiny_decoder.onnx``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

onnx = pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")
from onnx import TensorProto, helper  # noqa: E402

SIDE = 64
OPSET = [helper.make_opsetid("", 17)]


def _encoder() -> onnx.ModelProto:
    image = helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, SIDE, SIDE])
    out = helper.make_tensor_value_info("image_embeddings", TensorProto.FLOAT, [1, 1, SIDE, SIDE])
    node = helper.make_node("ReduceMean", ["images"], ["image_embeddings"], axes=[1], keepdims=1)
    graph = helper.make_graph([node], "tiny_sam_encoder", [image], [out])
    return helper.make_model(graph, opset_imports=OPSET)


def _decoder() -> onnx.ModelProto:
    f = TensorProto.FLOAT
    inputs = [
        helper.make_tensor_value_info("image_embeddings", f, [1, 1, SIDE, SIDE]),
        helper.make_tensor_value_info("point_coords", f, [1, "n", 2]),
        helper.make_tensor_value_info("point_labels", f, [1, "n"]),
        helper.make_tensor_value_info("mask_input", f, [1, 1, 256, 256]),
        helper.make_tensor_value_info("has_mask_input", f, [1]),
        helper.make_tensor_value_info("orig_im_size", f, [2]),
    ]
    outputs = [
        helper.make_tensor_value_info("masks", f, [1, 1, "h", "w"]),
        helper.make_tensor_value_info("iou_predictions", f, [1, 1]),
        helper.make_tensor_value_info("low_res_masks", f, [1, 1, 256, 256]),
    ]
    consts = [
        helper.make_tensor("ones", TensorProto.INT64, [2], [1, 1]),
        helper.make_tensor("low_size", TensorProto.INT64, [4], [1, 1, 256, 256]),
        helper.make_tensor("iou", f, [1, 1], [0.9]),
    ]
    nodes = [
        helper.make_node("Constant", [], ["ones_c"], value=consts[0]),
        helper.make_node("Constant", [], ["low_c"], value=consts[1]),
        helper.make_node("Constant", [], ["iou_predictions"], value=consts[2]),
        helper.make_node("Cast", ["orig_im_size"], ["size_i"], to=TensorProto.INT64),
        helper.make_node("Concat", ["ones_c", "size_i"], ["full_size"], axis=0),
        helper.make_node("Resize", ["image_embeddings", "", "", "low_c"], ["low_res_masks"]),
        helper.make_node("Resize", ["image_embeddings", "", "", "full_size"], ["masks"]),
    ]
    graph = helper.make_graph(nodes, "tiny_sam_decoder", inputs, outputs)
    return helper.make_model(graph, opset_imports=OPSET)


def write_models(folder: Path) -> Path:
    """The two tiny models in ``folder`` (returned, as ``--model`` takes it)."""
    folder.mkdir(parents=True, exist_ok=True)
    onnx.save(_encoder(), str(folder / "tiny_encoder.onnx"))
    onnx.save(_decoder(), str(folder / "tiny_decoder.onnx"))
    return folder


def bright_pair(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Two bright animals side by side on a dark ground, and their labels (1 left, 2 right)."""
    import cv2

    rng = np.random.default_rng(seed)
    labels = np.zeros((120, 240), np.uint8)
    cv2.ellipse(labels, (70, 60), (45, 30), 0, 0, 360, 1, -1)
    cv2.ellipse(labels, (165, 62), (45, 30), 0, 0, 360, 2, -1)
    image = np.where(labels[..., None] > 0, 210.0, 30.0) + rng.normal(0, 5, (120, 240, 3))
    return np.clip(image, 0, 255).astype(np.uint8), labels
