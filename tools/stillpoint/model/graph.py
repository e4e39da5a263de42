"""Reading an ONNX model's interface, and the OpenCV-4.6 compatibility rewrite.

OpenCV 4.6 (Debian 12) fails on a Mul of a [1, 4, N] tensor by a [1, N] constant ("Assertion
failed ... in function 'total'"): the stride multiply of the box decode in Ultralytics exports.
`tile_broadcast_constants` stores such constants at the full shape [1, 4, N] (np.tile), which
changes no value: the product is identical, only the broadcast is made explicit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnx
from onnx import numpy_helper, shape_inference

from stillpoint.errors import StillpointError


@dataclass
class Interface:
    input_name: str
    input_shape: tuple[int, ...]  # [1, 3, H, W]
    outputs: dict[str, tuple[int, ...]]

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the network input."""
        return self.input_shape[3], self.input_shape[2]

    @property
    def layout(self) -> str:
        """`seg` (boxes/scores/coefficients + prototypes) or `detect` (one output)."""
        return "seg" if len(self.outputs) == 2 else "detect"


def _shape(value_info: onnx.ValueInfoProto) -> tuple[int, ...]:
    dims = value_info.type.tensor_type.shape.dim
    return tuple(d.dim_value if d.HasField("dim_value") else -1 for d in dims)


def load(path: Path) -> onnx.ModelProto:
    path = Path(path)
    if not path.is_file():
        raise StillpointError(f"{path}: no such model file")
    try:
        return onnx.load(str(path))
    except Exception as error:  # onnx raises DecodeError and friends
        raise StillpointError(f"{path}: not an ONNX model ({error})") from None


def interface(model: onnx.ModelProto, path: Path) -> Interface:
    """The model's input and outputs, checked against the YOLO layouts Stillpoint reads."""
    initializers = {i.name for i in model.graph.initializer}
    inputs = [i for i in model.graph.input if i.name not in initializers]
    if len(inputs) != 1:
        raise StillpointError(f"{path}: has {len(inputs)} inputs; expected one image input [1, 3, H, W]")
    shape = _shape(inputs[0])
    if len(shape) != 4 or shape[0] != 1 or shape[1] != 3 or min(shape) < 1:
        raise StillpointError(
            f"{path}: input '{inputs[0].name}' has shape {list(shape)}; expected a fixed [1, 3, H, W] "
            "(export with a fixed imgsz, not dynamic axes)"
        )
    outputs = {o.name: _shape(o) for o in model.graph.output}
    if len(outputs) not in (1, 2):
        raise StillpointError(
            f"{path}: has {len(outputs)} outputs; expected YOLO-seg (output0, output1) or YOLO detect (one)"
        )
    for name, out in outputs.items():
        if not out or -1 in out:
            raise StillpointError(
                f"{path}: output '{name}' has no fixed shape ({list(out)}); OpenCV 4.x rejects such "
                "outputs (run onnx shape inference or export with simplify)"
            )
    return Interface(inputs[0].name, shape, outputs)


def tile_broadcast_constants(model: onnx.ModelProto) -> list[str]:
    """Rewrites Mul/Add/Sub/Div nodes whose constant operand [1, N] (or [1, 1, N]) is broadcast
    against a [1, C, N] tensor so that the constant has the full shape [1, C, N]. Returns the
    names of the constants rewritten. The model is changed in place."""
    inferred = shape_inference.infer_shapes(model)
    shapes = {
        v.name: _shape(v) for v in [*inferred.graph.value_info, *inferred.graph.input, *inferred.graph.output]
    }
    initializers = {i.name: i for i in model.graph.initializer}
    constants = {
        n.output[0]: n
        for n in model.graph.node
        if n.op_type == "Constant" and n.attribute and n.attribute[0].t
    }
    rewritten = []
    for node in model.graph.node:
        if node.op_type not in ("Mul", "Add", "Sub", "Div") or len(node.input) != 2:
            continue
        for constant_name, other in ((node.input[1], node.input[0]), (node.input[0], node.input[1])):
            other_shape = shapes.get(other)
            if other_shape is None or len(other_shape) != 3 or other_shape[0] != 1 or -1 in other_shape:
                continue
            if constant_name in initializers:
                tensor = initializers[constant_name]
            elif constant_name in constants:
                tensor = constants[constant_name].attribute[0].t
            else:
                continue
            value = numpy_helper.to_array(tensor)
            channels, anchors = other_shape[1], other_shape[2]
            if value.shape not in ((1, anchors), (1, 1, anchors)) or channels == 1:
                continue
            tiled = np.tile(value.reshape(1, 1, anchors), (1, channels, 1))
            tensor.CopyFrom(numpy_helper.from_array(tiled.astype(value.dtype), tensor.name))
            rewritten.append(constant_name)
    return rewritten
