#!/usr/bin/env python3
"""Generate the tiny ONNX policy fixture used by robot/tests/policy_onnx.rs.

The fixture stands in for a policy trained and exported by Isaac Lab / rsl_rl:

    obs [1, 48] --(obs - mean) / std--> Gemm 48->16 --> Elu --> Gemm 16->12 --> actions [1, 12]

- Input and output names and shapes follow Isaac Lab's exporter
  (`export_policy_as_onnx`): input `obs` [1, N], output `actions` [1, M].
- The first stage mimics rsl_rl's empirical observation normaliser, which the
  exporter folds into the graph as Sub + Div.
- Linear layers are written as Gemm with transB = 1 and weights of shape
  [out, in], the way torch.onnx exports `nn.Linear`; the hidden activation is
  ELU (alpha = 1), the activation of Isaac Lab's default actor.
- Weights come from numpy's PCG64 generator with a fixed seed, stored as float32.

The reference outputs are computed here by plain numpy matrix arithmetic in
float64 from the float32 weights and inputs; no ONNX runtime is involved, so
the Rust runner (tract) is checked against an independent computation.

Made with: Python 3.11.7, numpy 2.4.6, onnx 1.23.2 (`pip install onnx numpy`).
Run from the repository root:

    python3 tools/make_policy_fixture.py

It writes robot/tests/fixtures/tiny_policy.onnx and tiny_policy_reference.json.
Re-running it reproduces both files byte for byte.
"""

import json
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OBS_DIM = 48
HIDDEN_DIM = 16
ACTION_DIM = 12
SEED = 20240605
OPSET = 17
IR_VERSION = 8

OUT_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "robot", "tests", "fixtures")


def make_weights(rng):
    """Fixed, seeded float32 parameters of the tiny actor."""
    mean = rng.normal(0.0, 0.3, size=OBS_DIM).astype(np.float32)
    std = rng.uniform(0.5, 2.0, size=OBS_DIM).astype(np.float32)
    w1 = (rng.normal(0.0, 1.0, size=(HIDDEN_DIM, OBS_DIM)) / np.sqrt(OBS_DIM)).astype(np.float32)
    b1 = rng.normal(0.0, 0.1, size=HIDDEN_DIM).astype(np.float32)
    w2 = (rng.normal(0.0, 1.0, size=(ACTION_DIM, HIDDEN_DIM)) / np.sqrt(HIDDEN_DIM)).astype(np.float32)
    b2 = rng.normal(0.0, 0.1, size=ACTION_DIM).astype(np.float32)
    return mean, std, w1, b1, w2, b2


def reference_actions(obs, mean, std, w1, b1, w2, b2):
    """The actor by plain matrix arithmetic, in float64."""
    x = (obs.astype(np.float64) - mean.astype(np.float64)) / std.astype(np.float64)
    h = w1.astype(np.float64) @ x + b1.astype(np.float64)
    h = np.where(h > 0.0, h, np.expm1(h))  # ELU, alpha = 1
    return w2.astype(np.float64) @ h + b2.astype(np.float64)


def make_model(mean, std, w1, b1, w2, b2):
    inits = [
        numpy_helper.from_array(mean.reshape(1, OBS_DIM), "obs_mean"),
        numpy_helper.from_array(std.reshape(1, OBS_DIM), "obs_std"),
        numpy_helper.from_array(w1, "actor.0.weight"),
        numpy_helper.from_array(b1, "actor.0.bias"),
        numpy_helper.from_array(w2, "actor.2.weight"),
        numpy_helper.from_array(b2, "actor.2.bias"),
    ]
    nodes = [
        helper.make_node("Sub", ["obs", "obs_mean"], ["obs_centred"], name="normalizer_sub"),
        helper.make_node("Div", ["obs_centred", "obs_std"], ["obs_normalized"], name="normalizer_div"),
        helper.make_node(
            "Gemm", ["obs_normalized", "actor.0.weight", "actor.0.bias"], ["hidden_pre"], name="actor_0", transB=1
        ),
        helper.make_node("Elu", ["hidden_pre"], ["hidden"], name="actor_1", alpha=1.0),
        helper.make_node("Gemm", ["hidden", "actor.2.weight", "actor.2.bias"], ["actions"], name="actor_2", transB=1),
    ]
    graph = helper.make_graph(
        nodes,
        "tiny_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, OBS_DIM])],
        [helper.make_tensor_value_info("actions", TensorProto.FLOAT, [1, ACTION_DIM])],
        initializer=inits,
    )
    model = helper.make_model(
        graph,
        producer_name="offload-twin tools/make_policy_fixture.py",
        opset_imports=[helper.make_opsetid("", OPSET)],
    )
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    return model


def make_cases(rng):
    """Inputs that exercise both branches of the ELU."""
    cases = [
        ("zeros", np.zeros(OBS_DIM, dtype=np.float32)),
        ("ramp", np.linspace(-1.0, 1.0, OBS_DIM).astype(np.float32)),
        ("standing", standing_obs()),
    ]
    for i in range(3):
        cases.append((f"random_{i}", rng.normal(0.0, 1.5, size=OBS_DIM).astype(np.float32)))
    cases.append(("large", (rng.normal(0.0, 1.0, size=OBS_DIM) * 8.0).astype(np.float32)))
    return cases


def standing_obs():
    """A plausible flat-task observation of a robot standing still, flat base."""
    obs = np.zeros(OBS_DIM, dtype=np.float32)
    obs[8] = -1.0  # projected_gravity z (base_lin_vel 0:3, base_ang_vel 3:6, projected_gravity 6:9)
    return obs


def main():
    rng = np.random.Generator(np.random.PCG64(SEED))
    params = make_weights(rng)
    model = make_model(*params)
    os.makedirs(OUT_DIR, exist_ok=True)
    onnx_path = os.path.join(OUT_DIR, "tiny_policy.onnx")
    with open(onnx_path, "wb") as f:
        f.write(model.SerializeToString())

    cases = []
    for name, obs in make_cases(rng):
        actions = reference_actions(obs, *params)
        cases.append(
            {
                "name": name,
                "obs": [float(v) for v in obs],
                "actions": [float(v) for v in actions],
            }
        )
    reference = {
        "description": "Reference outputs of tiny_policy.onnx computed by plain numpy float64 arithmetic",
        "generator": "tools/make_policy_fixture.py",
        "seed": SEED,
        "numpy_version": np.__version__,
        "onnx_version": onnx.__version__,
        "opset": OPSET,
        "input_name": "obs",
        "output_name": "actions",
        "obs_dim": OBS_DIM,
        "hidden_dim": HIDDEN_DIM,
        "action_dim": ACTION_DIM,
        "cases": cases,
    }
    with open(os.path.join(OUT_DIR, "tiny_policy_reference.json"), "w") as f:
        json.dump(reference, f, indent=1)
        f.write("\n")
    print(f"wrote {onnx_path} ({os.path.getsize(onnx_path)} bytes) and {len(cases)} reference cases")


if __name__ == "__main__":
    main()
