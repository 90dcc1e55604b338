"""The exported actor as an ONNX graph (inputs: the three observation arrays, output: action)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from dasmr.deploy.input_features import GOAL_FRAME_OBSTACLE, GoalFrameLayout
from dasmr.deploy.numpy_policy import NumpyPolicy

OPSET = 17


def _goal_frame_nodes(
    layout: GoalFrameLayout, source: str, target: str, obstacle_distances: bool
) -> tuple[list, list]:
    """Nodes (and constants) appending :func:`~dasmr.deploy.input_features.goal_frame_features`
    to the (batch, inputs) tensor ``source`` as ``target``, operation for operation."""
    nodes, constants = [], []

    def column(name: str, index: int) -> str:
        constants.append(numpy_helper.from_array(np.array([index], np.int64), f"{name}_index"))
        nodes.append(helper.make_node("Gather", [source, f"{name}_index"], [name], axis=1))
        return name

    def op(kind: str, inputs: list[str], name: str) -> str:
        nodes.append(helper.make_node(kind, inputs, [name]))
        return name

    heading = column("gf_heading", layout.heading)
    cos, sin = op("Cos", [heading], "gf_cos"), op("Sin", [heading], "gf_sin")
    x_c, y_c = column("gf_xc", layout.position), column("gf_yc", layout.position + 1)

    def robot_frame(prefix: str, first: int) -> tuple[str, str]:
        dx = op("Sub", [column(f"{prefix}_x", first), x_c], f"{prefix}_dx")
        dy = op("Sub", [column(f"{prefix}_y", first + 1), y_c], f"{prefix}_dy")
        ahead = op(
            "Add",
            [op("Mul", [cos, dx], f"{prefix}_cdx"), op("Mul", [sin, dy], f"{prefix}_sdy")],
            f"{prefix}_ahead",
        )
        left = op(
            "Sub",
            [op("Mul", [cos, dy], f"{prefix}_cdy"), op("Mul", [sin, dx], f"{prefix}_sdx")],
            f"{prefix}_left",
        )
        return ahead, left

    goal_ahead, goal_left = robot_frame("gf_goal", layout.goal)
    obstacle_ahead, obstacle_left = robot_frame("gf_obstacle", layout.obstacle)

    def norm(prefix: str, dx: str, dy: str) -> str:
        squares = op(
            "Add",
            [op("Mul", [dx, dx], f"{prefix}_dx2"), op("Mul", [dy, dy], f"{prefix}_dy2")],
            f"{prefix}_d2",
        )
        return op("Sqrt", [squares], prefix)

    distance = norm("gf_distance", goal_ahead, goal_left)
    parts = [source, cos, sin, goal_ahead, goal_left, distance, obstacle_ahead, obstacle_left]
    if obstacle_distances:
        # The goal's and the obstacle's columns, gathered by robot_frame above.
        goal_dx = op("Sub", ["gf_goal_x", "gf_obstacle_x"], "gf_goal_obstacle_dx")
        goal_dy = op("Sub", ["gf_goal_y", "gf_obstacle_y"], "gf_goal_obstacle_dy")
        parts += [
            norm("gf_obstacle_distance", obstacle_ahead, obstacle_left),
            norm("gf_goal_obstacle_distance", goal_dx, goal_dy),
        ]
    nodes.append(helper.make_node("Concat", parts, [target], axis=1))
    return nodes, constants


def to_onnx(policy: NumpyPolicy) -> onnx.ModelProto:
    """Build the ONNX model: Concat [-> input features] -> (MatMul, Add, Relu)* -> MatMul,
    Add -> Tanh -> scale."""
    inputs = [
        helper.make_tensor_value_info(k, TensorProto.FLOAT, ["batch", size])
        for k, size in zip(policy.observation_keys, policy.observation_sizes, strict=True)
    ]
    nodes = [helper.make_node("Concat", list(policy.observation_keys), ["x0"], axis=1)]
    initializers = []
    current = "x0"
    if policy.input_features is not None:
        feature_nodes, initializers = _goal_frame_nodes(
            policy.layout, current, "x0_features", policy.input_features == GOAL_FRAME_OBSTACLE
        )
        nodes += feature_nodes
        current = "x0_features"
    for i, (w, b) in enumerate(zip(policy.weights, policy.biases, strict=True)):
        initializers += [numpy_helper.from_array(w, f"W_{i}"), numpy_helper.from_array(b, f"b_{i}")]
        nodes += [
            helper.make_node("MatMul", [current, f"W_{i}"], [f"m_{i}"]),
            helper.make_node("Add", [f"m_{i}", f"b_{i}"], [f"a_{i}"]),
        ]
        current = f"a_{i}"
        if i < len(policy.weights) - 1:
            nodes.append(helper.make_node("Relu", [current], [f"r_{i}"]))
            current = f"r_{i}"
    half_range = (0.5 * (policy.action_high - policy.action_low)).astype(np.float32)
    middle = (policy.action_low + half_range).astype(np.float32)
    initializers += [
        numpy_helper.from_array(half_range, "half_range"),
        numpy_helper.from_array(middle, "middle"),
    ]
    nodes += [
        helper.make_node("Tanh", [current], ["squashed"]),
        helper.make_node("Mul", ["squashed", "half_range"], ["scaled"]),
        helper.make_node("Add", ["scaled", "middle"], ["action"]),
    ]
    output = helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", len(middle)])
    graph = helper.make_graph(nodes, "dasmr_policy", inputs, [output], initializers)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)])
    model.doc_string = "dasmr deterministic actor; metadata: " + repr(policy.metadata)
    onnx.checker.check_model(model)
    return model


def save_onnx(policy: NumpyPolicy, path: Path) -> Path:
    """Write the policy as an .onnx file."""
    onnx.save(to_onnx(policy), str(path))
    return Path(path)


class OnnxPolicy:
    """Runs an exported .onnx policy with onnxruntime, with the SB3 ``predict`` signature."""

    def __init__(self, path: Path) -> None:
        import onnxruntime

        if not Path(path).is_file():
            raise FileNotFoundError(f"no ONNX policy at {path}")
        self.session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        self.input_names = [i.name for i in self.session.get_inputs()]

    def predict(
        self, observation: dict[str, np.ndarray], deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        single = np.asarray(observation[self.input_names[0]]).ndim == 1
        feeds = {k: np.atleast_2d(np.asarray(observation[k], np.float32)) for k in self.input_names}
        action = self.session.run(["action"], feeds)[0]
        return (action[0] if single else action), None
