"""A Segment Anything model as ONNX files: an image encoder and a prompt decoder.

The layout is the one of the common exporters (segment-anything's ``export_onnx_model``
for the decoder; samexporter and the MobileSAM/EfficientSAM exports for the encoder):

- encoder: one input, either (1, 3, S, S) float (RGB resized so its longer side is S,
  normalised with ImageNet's mean and deviation, padded right and bottom) or (H, W, 3)
  float RGB (the preprocessing inside the model); its first output is the embedding.
- decoder inputs ``image_embeddings``, ``point_coords`` (1, N, 2) in the resized frame,
  ``point_labels`` (1, N) (1 animal, 0 background, 2 and 3 the box's corners, -1 none),
  ``mask_input`` (1, 1, 256, 256), ``has_mask_input`` (1,), ``orig_im_size`` (2,);
  outputs ``masks`` (1, K, H, W) logits, ``iou_predictions`` (1, K), and optionally
  ``low_res_masks`` (1, K, 256, 256), which is preferred (exact for any aspect ratio).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from herdstudio.core.errors import InputFileError

DECODER_INPUTS = (
    "image_embeddings",
    "point_coords",
    "point_labels",
    "mask_input",
    "has_mask_input",
    "orig_im_size",
)
DEFAULT_SIZE = 1024
MEAN = np.array([123.675, 116.28, 103.53], np.float32)
STD = np.array([58.395, 57.12, 57.375], np.float32)


def model_files(path: Path) -> tuple[Path, Path]:
    """The encoder and decoder files named by ``path`` (checked to exist, not opened).

    Parameters
    ----------
    path : Path
        A folder holding one file with 'encoder' and one with 'decoder' in its name,
        'ENC.onnx,DEC.onnx', or either file (the other is its sibling with the word
        swapped).

    Returns
    -------
    tuple of Path
        The encoder and the decoder.

    Raises
    ------
    InputFileError
        One line naming what is missing.
    """
    text = str(path)
    if "," in text:
        encoder, decoder = (Path(p) for p in text.split(",", 1))
    elif path.is_dir():
        found = {
            word: sorted(p for p in path.glob("*.onnx") if word in p.name.lower())
            for word in ("encoder", "decoder")
        }
        if len(found["encoder"]) != 1 or len(found["decoder"]) != 1:
            raise InputFileError(
                f"--model {path}: the folder must hold one *encoder*.onnx and one "
                "*decoder*.onnx file"
            )
        encoder, decoder = found["encoder"][0], found["decoder"][0]
    elif "encoder" in path.name.lower():
        encoder, decoder = path, path.with_name(path.name.lower().replace("encoder", "decoder"))
    elif "decoder" in path.name.lower():
        encoder, decoder = path.with_name(path.name.lower().replace("decoder", "encoder")), path
    else:
        raise InputFileError(
            f"--model {path}: give the folder of the SAM encoder and decoder, "
            "ENCODER.onnx,DECODER.onnx, or a file with 'encoder' or 'decoder' in its name"
        )
    for file in (encoder, decoder):
        if not file.is_file():
            raise InputFileError(f"--model {path}: no such file {file}")
    return encoder, decoder


def _session(file: Path) -> Any:
    try:
        import onnxruntime
    except ImportError:
        raise InputFileError(
            "the SAM engine needs onnxruntime: pip install 'herdstudio[sam]'"
        ) from None
    try:
        return onnxruntime.InferenceSession(str(file), providers=["CPUExecutionProvider"])
    except Exception as error:  # onnxruntime raises its own types for every bad file
        first = str(error).strip().splitlines()[0][:160] if str(error).strip() else type(error)
        raise InputFileError(f"{file}: not an ONNX model onnxruntime can run ({first})") from None


@dataclass
class SamModel:
    """The two onnxruntime sessions and the encoder's input size ``size``.

    Attributes
    ----------
    encoder, decoder : onnxruntime.InferenceSession
    size : int
        The encoder's input side in pixels (``DEFAULT_SIZE`` when the model does not fix it).
    rank : int
        The encoder input's number of dimensions: 4 for (1, 3, S, S), 3 for (H, W, 3).
    """

    encoder: Any
    decoder: Any
    size: int
    rank: int

    @classmethod
    def load(cls, path: Path) -> SamModel:
        """Open and check the model files (``model_files``); InputFileError, one line, if not."""
        encoder_file, decoder_file = model_files(path)
        encoder, decoder = _session(encoder_file), _session(decoder_file)
        inputs = encoder.get_inputs()
        if len(inputs) != 1 or len(inputs[0].shape) not in (3, 4):
            raise InputFileError(
                f"{encoder_file}: not a SAM image encoder (one (1, 3, S, S) or (H, W, 3) input)"
            )
        names = {i.name for i in decoder.get_inputs()}
        missing = [n for n in DECODER_INPUTS if n not in names]
        if missing or "masks" not in {o.name for o in decoder.get_outputs()}:
            raise InputFileError(
                f"{decoder_file}: not a SAM decoder (needs inputs {', '.join(DECODER_INPUTS)} "
                "and a 'masks' output)"
            )
        side = inputs[0].shape[-1]
        size = side if len(inputs[0].shape) == 4 and isinstance(side, int) else DEFAULT_SIZE
        return cls(encoder, decoder, size, len(inputs[0].shape))

    def resized(self, shape: tuple[int, int]) -> tuple[int, int]:
        """(h, w) of a crop of ``shape`` resized so its longer side is ``size``."""
        scale = self.size / max(shape)
        return int(shape[0] * scale + 0.5), int(shape[1] * scale + 0.5)

    def encode(self, rgb: np.ndarray) -> np.ndarray:
        """The embedding of an RGB crop (uint8, H x W x 3)."""
        h, w = self.resized(rgb.shape[:2])
        pixels = cv2.resize(np.ascontiguousarray(rgb), (w, h), interpolation=cv2.INTER_LINEAR)
        pixels = pixels.astype(np.float32)
        if self.rank == 4:
            pixels = ((pixels - MEAN) / STD).transpose(2, 0, 1)
            pixels = np.pad(pixels, ((0, 0), (0, self.size - h), (0, self.size - w)))[None]
        name = self.encoder.get_inputs()[0].name
        return self.encoder.run(None, {name: np.ascontiguousarray(pixels, np.float32)})[0]

    def decode(
        self,
        embedding: np.ndarray,
        shape: tuple[int, int],
        corners: np.ndarray,
        points: np.ndarray,
        labels: np.ndarray,
    ) -> np.ndarray:
        """Mask logits (H, W) for a crop of ``shape``: the box ``corners`` (2, 2) and
        point prompts (crop x, y) with their labels."""
        scale = np.array([self.resized(shape)[1] / shape[1], self.resized(shape)[0] / shape[0]])
        coords = np.concatenate([corners, points.reshape(-1, 2)]) * scale
        kinds = np.concatenate([[2.0, 3.0], labels]).astype(np.float32)
        feeds = {
            "image_embeddings": embedding.astype(np.float32),
            "point_coords": coords[None].astype(np.float32),
            "point_labels": kinds[None],
            "mask_input": np.zeros((1, 1, 256, 256), np.float32),
            "has_mask_input": np.zeros(1, np.float32),
            "orig_im_size": np.array(shape, np.float32),
        }
        names = [o.name for o in self.decoder.get_outputs()]
        outputs = dict(zip(names, self.decoder.run(None, feeds), strict=True))
        best = 0
        if "iou_predictions" in outputs:
            best = int(np.argmax(np.asarray(outputs["iou_predictions"]).reshape(-1)))
        if "low_res_masks" in outputs:
            low = np.asarray(outputs["low_res_masks"], np.float32)[0, best]
            up = cv2.resize(low, (self.size, self.size), interpolation=cv2.INTER_LINEAR)
            h, w = self.resized(shape)
            return cv2.resize(up[:h, :w], (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)
        masks = np.asarray(outputs["masks"], np.float32)[0, best]
        if masks.shape != tuple(shape):
            masks = cv2.resize(masks, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)
        return masks
