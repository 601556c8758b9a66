"""A safetensors MLP policy (:class:`pushlab.control.mlp_policy.MLPPolicy`) as an ONNX graph,
so any ONNX runtime runs it and pushlab's ONNX path can be checked against the original.

The graph takes the raw observation ``obs`` [batch, OBS_DIM] (float32) and does what
:meth:`MLPPolicy.act` does: the VecNormalize transform (subtract the mean, divide by
sqrt(var + eps), clip), the hidden layers with their activation, the linear head and the
clip to [-1, 1]; its output is ``action`` [batch, N_JOINTS]. ``metadata_props`` carry the
control period and action scale (:mod:`pushlab.control.policy`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

from pushlab.atomic import atomic_path
from pushlab.control.mlp_policy import MLPPolicy

OPSET = 17
_ACTIVATION_OPS = {"tanh": "Tanh", "relu": "Relu"}


def policy_to_onnx(policy: MLPPolicy) -> onnx.ModelProto:
    """The ONNX model of ``policy`` (module doc)."""
    std = np.sqrt(policy.obs_var + policy.obs_epsilon).astype(np.float32)
    clip = np.float32(min(policy.clip_obs, np.finfo(np.float32).max))
    inits = [numpy_helper.from_array(policy.obs_mean.astype(np.float32), "obs_mean"),
             numpy_helper.from_array(std, "obs_std"),
             numpy_helper.from_array(np.array(-clip, np.float32), "clip_lo"),
             numpy_helper.from_array(np.array(clip, np.float32), "clip_hi"),
             numpy_helper.from_array(np.array(-1.0, np.float32), "one_lo"),
             numpy_helper.from_array(np.array(1.0, np.float32), "one_hi")]
    nodes = [helper.make_node("Sub", ["obs", "obs_mean"], ["centred"]),
             helper.make_node("Div", ["centred", "obs_std"], ["scaled"]),
             helper.make_node("Clip", ["scaled", "clip_lo", "clip_hi"], ["x0"])]
    x = "x0"
    layers = [*policy.hidden, policy.head]
    for i, (w, b) in enumerate(layers):
        inits += [numpy_helper.from_array(w.T.astype(np.float32), f"w{i}"),
                  numpy_helper.from_array(b.astype(np.float32), f"b{i}")]
        nodes.append(helper.make_node("Gemm", [x, f"w{i}", f"b{i}"], [f"z{i}"]))
        x = f"z{i}"
        if i < len(layers) - 1:
            nodes.append(helper.make_node(_ACTIVATION_OPS[policy.activation], [x], [f"h{i}"]))
            x = f"h{i}"
    nodes.append(helper.make_node("Clip", [x, "one_lo", "one_hi"], ["action"]))
    obs_dim, act_dim = layers[0][0].shape[1], layers[-1][0].shape[0]
    graph = helper.make_graph(
        nodes, "pushlab_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", obs_dim])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", act_dim])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="pushlab")
    helper.set_model_props(model, {"pushlab.control_dt_s": str(policy.control_dt_s),
                                   "pushlab.action_scale_rad": str(policy.action_scale_rad)})
    onnx.checker.check_model(model)
    return model


def export_onnx(policy_dir: str | Path, out_path: str | Path) -> Path:
    """Write the policy directory's MLP as ONNX to ``out_path`` (atomically); returns it."""
    with atomic_path(out_path) as tmp:
        onnx.save(policy_to_onnx(MLPPolicy.load(policy_dir)), str(tmp))
    return Path(out_path)
