"""sensor_msgs/Image and CompressedImage payloads to numpy arrays.

Colour comes out as BGR uint8 (what OpenCV writes to PNG), grey as uint8, depth as raw integers
in a known unit: 16UC1/mono16 depth keeps its millimetres (factor 1000 per metre), 32FC1 metres
become 1/5000 m units (TUM's factor), NaN/inf/negative depth becomes 0 (no measurement).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import cv2
import numpy as np

from stillpoint.errors import StillpointError

COLOUR_ENCODINGS = {
    "rgb8": (3, cv2.COLOR_RGB2BGR),
    "bgr8": (3, None),
    "rgba8": (4, cv2.COLOR_RGBA2BGR),
    "bgra8": (4, cv2.COLOR_BGRA2BGR),
    "mono8": (1, None),
    "8UC1": (1, None),
    "8UC3": (3, None),
}
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
MILLIMETRE_FACTOR = 1000.0
TUM_FACTOR = 5000.0
UINT16_MAX = 65535
COMPRESSED_DEPTH_HEADER = 12  # bytes: int32 format, float32 depthQuantA, float32 depthQuantB


class EncodingError(StillpointError):
    pass


@dataclass
class Depth:
    raw: np.ndarray  # uint16
    factor: float  # raw units per metre
    clipped: int  # pixels beyond the uint16 range, set to 0


def _image_array(message) -> np.ndarray:
    encoding = message.encoding
    height, width, step = int(message.height), int(message.width), int(message.step)
    data = np.frombuffer(bytes(message.data), np.uint8)
    if data.size < height * step:
        raise EncodingError(f"image data is {data.size} bytes, expected {height} rows of {step} bytes")
    rows = data[: height * step].reshape(height, step)
    if encoding in COLOUR_ENCODINGS:
        channels = COLOUR_ENCODINGS[encoding][0]
        return (
            rows[:, : width * channels].reshape(height, width, channels) if channels > 1 else rows[:, :width]
        )
    if encoding in ("16UC1", "mono16"):
        dtype = np.dtype(">u2" if message.is_bigendian else "<u2")
        return rows[:, : width * 2].copy().view(dtype).reshape(height, width).astype(np.uint16)
    if encoding == "32FC1":
        dtype = np.dtype(">f4" if message.is_bigendian else "<f4")
        return rows[:, : width * 4].copy().view(dtype).reshape(height, width).astype(np.float32)
    raise EncodingError(
        f"unsupported image encoding '{encoding}'; supported: "
        f"{', '.join([*COLOUR_ENCODINGS, *DEPTH_ENCODINGS])}"
    )


def decode_colour(message) -> np.ndarray:
    """An Image or CompressedImage as BGR (or grey) uint8."""
    if hasattr(message, "format"):  # CompressedImage
        image = cv2.imdecode(np.frombuffer(bytes(message.data), np.uint8), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise EncodingError(f"compressed image (format '{message.format}') cannot be decoded")
        if image.ndim == 3 and image.shape[2] == 4:
            image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
        return image
    if message.encoding not in COLOUR_ENCODINGS:
        raise EncodingError(
            f"image encoding '{message.encoding}' is not a colour or grey encoding "
            f"({', '.join(COLOUR_ENCODINGS)})"
        )
    image = _image_array(message)
    conversion = COLOUR_ENCODINGS[message.encoding][1]
    return cv2.cvtColor(image, conversion) if conversion is not None else np.ascontiguousarray(image)


def _from_metres(metres: np.ndarray) -> Depth:
    valid = np.isfinite(metres) & (metres > 0)
    scaled = np.where(valid, np.round(np.where(valid, metres, 0) * TUM_FACTOR), 0)
    clipped = int(np.count_nonzero(scaled > UINT16_MAX))
    scaled[scaled > UINT16_MAX] = 0
    return Depth(scaled.astype(np.uint16), TUM_FACTOR, clipped)


def decode_depth(message) -> Depth:
    """An Image (16UC1/mono16 in mm, 32FC1 in m) or a compressedDepth CompressedImage."""
    if hasattr(message, "format"):
        return _decode_compressed_depth(message)
    if message.encoding in ("16UC1", "mono16"):
        return Depth(_image_array(message), MILLIMETRE_FACTOR, 0)
    if message.encoding == "32FC1":
        return _from_metres(_image_array(message))
    raise EncodingError(
        f"depth image encoding '{message.encoding}'; expected one of {', '.join(DEPTH_ENCODINGS)}"
    )


def _decode_compressed_depth(message) -> Depth:
    """image_transport's compressedDepth: "16UC1; compressedDepth png" (raw mm after a 12-byte
    header) or "32FC1; compressedDepth png" (inverse depth quantised: d = A / (q - B))."""
    fmt = str(message.format)
    if "compressedDepth" not in fmt:
        raise EncodingError(
            f"compressed depth format '{fmt}'; expected '16UC1; compressedDepth' or '32FC1; compressedDepth'"
        )
    data = bytes(message.data)
    if len(data) <= COMPRESSED_DEPTH_HEADER:
        raise EncodingError("compressedDepth message too short")
    _, quant_a, quant_b = struct.unpack("<iff", data[:COMPRESSED_DEPTH_HEADER])
    image = cv2.imdecode(np.frombuffer(data[COMPRESSED_DEPTH_HEADER:], np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None or image.dtype != np.uint16:
        raise EncodingError(f"compressedDepth payload ({fmt}) is not a 16-bit PNG")
    if fmt.startswith("16UC1"):
        return Depth(image, MILLIMETRE_FACTOR, 0)
    quantised = image.astype(np.float64)
    metres = np.where(quantised > 0, quant_a / np.where(quantised > 0, quantised - quant_b, 1.0), np.nan)
    return _from_metres(metres)
