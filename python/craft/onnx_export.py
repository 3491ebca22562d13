"""ONNX files of a bundle's networks, for `craft export --onnx` (docs/export.md).

The C++ export writes the weights (named-tensor files) and, per model, a probe: random inputs
and the C++ forward's outputs on them. This script loads the weights into the PyTorch mirror of
the network (torch_nets.py), refuses to go on unless the mirror reproduces the probe's outputs,
traces the mirror with torch.onnx.export (batch dimension dynamic) and checks the file with
onnx.checker. The C++ checkpoint stays the one source of the weights.

  onnx_export.py --spec SPEC.json --result RESULT.json

SPEC: {"opset": 17, "tolerance": 1e-4, "models": [{"name", "type" ("cwt_cnn", "seq_mlp",
"act"), "options", "weights", "weights_prefix", "probe", "input_name", "out"}]}
RESULT: {"models": [{"name", "file", "opset", "inputs": [{"name", "shape"}], "outputs": [...],
"mirror_max_abs_err"}]}. Errors go to stderr as one line, exit 1.

Needs Debian's python3-torch and python3-onnx (/usr/bin/python3), not the craft extension.
"""
import argparse
import json
import os
import re
import sys
import warnings

import onnx
import torch
from torch import nn

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_nets  # noqa: E402

MIN_OPSET = 13


class ExportError(Exception):
    """What the user reads: names the file or the module and what is wrong."""


def load_weights(module, path, prefix):
    state = torch.load(path)
    if not isinstance(state, dict):
        raise ExportError(f"{path}: expected a named-tensor file, found {type(state).__name__}")
    state = {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}
    missing, unexpected = module.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise ExportError(f"{path}: the weights do not fit the {type(module).__name__} mirror: "
                          f"missing {sorted(missing)[:5]}, unexpected {sorted(unexpected)[:5]}")


class PolicyGraph(nn.Module):
    """The policy's ONNX interface: normalized qpos (qvel, SA images, z) and one [B, 3, H, W]
    image per camera in, the normalized action chunk [B, k, action_dim] out; latent 0."""

    def __init__(self, net, input_names, cameras):
        super().__init__()
        self.net = net
        self.input_names = input_names
        self.cameras = cameras

    def forward(self, *args):
        named = dict(zip(self.input_names, args))
        images = None
        if self.cameras:
            images = torch.stack([named["image_" + c] for c in self.cameras], 1)
        actions, _, _, _ = self.net(named["qpos"], images=images, qvel=named.get("qvel"),
                                    sa=named.get("sa"), affordance=named.get("affordance"))
        return actions


def estimator_graph(spec):
    o = spec["options"]
    if spec["type"] == "cwt_cnn":
        net = torch_nets.CwtCnn(o["in_channels"], o["in_height"], o["channels"],
                                o["stem_stride"], o["num_classes"])
    elif spec["type"] == "seq_mlp":
        net = torch_nets.SeqMlp(o["in_channels"], o["in_samples"], o["hidden"], o["num_classes"])
    else:
        raise ExportError(f"estimator type '{spec['type']}': no ONNX mirror (cwt_cnn, seq_mlp)")
    load_weights(net, spec["weights"], spec.get("weights_prefix", ""))
    probe = torch.load(spec["probe"])
    return net, [spec["input_name"]], [probe["input"]], ["logits"], probe["logits"]


def policy_graph(spec):
    o = spec["options"]
    net = torch_nets.DETRVAE(o)
    load_weights(net, spec["weights"], spec.get("weights_prefix", ""))
    probe = torch.load(spec["probe"])
    names = ["qpos"] + [k for k in ("qvel", "sa", "affordance") if k in probe]
    inputs = [probe[k] for k in names]
    for i, camera in enumerate(o["cameras"]):
        names.append("image_" + camera)
        inputs.append(probe["images"][:, i].contiguous())
    return PolicyGraph(net, names, o["cameras"]), names, inputs, ["actions"], probe["actions"]


def refusal(graph, inputs, opset, error, label):
    """The export error as the user reads it: the module (from the traced graph's scopes) and
    the operation ONNX cannot express at `opset`, instead of torch's internals."""
    found = re.search(r"'((?:aten|prim)::\w+)'", str(error))
    if not found:
        return ExportError(f"{label}: torch.onnx.export failed at opset {opset}: {error}")
    op = found.group(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(graph, tuple(inputs), check_trace=False)
    scope = "(top level)"
    for node in traced.inlined_graph.nodes():
        if node.kind() == op:
            scope = node.scopeName().split("/")[-1].replace("__module.", "") or scope
            break
    return ExportError(f"{label}: module {scope}: operation {op} cannot be expressed in ONNX "
                       f"opset {opset}")


def export_graph(graph, input_names, inputs, output_names, expected, out, opset, tolerance,
                 label):
    """Checks `graph` (eval mode) against `expected` on `inputs`, traces it into `out` (written
    atomically, batch dimension dynamic) and runs onnx.checker. Returns the result entry."""
    graph.eval()
    with torch.no_grad():
        mirrored = graph(*inputs)
    if mirrored.shape != expected.shape:
        raise ExportError(f"{label}: the PyTorch mirror ({type(graph).__name__}) gives "
                          f"{list(mirrored.shape)}, the C++ forward {list(expected.shape)}")
    err = float((mirrored - expected).abs().max())
    if not err <= tolerance:
        raise ExportError(f"{label}: the PyTorch mirror ({type(graph).__name__}) differs from "
                          f"the C++ forward by {err:.3g} (tolerance {tolerance:g}); the mirror "
                          "is out of date with the C++ network")
    dynamic = {name: {0: "batch"} for name in input_names + output_names}
    tmp = out + ".tmp"
    try:
        with warnings.catch_warnings(), torch.no_grad():
            warnings.simplefilter("ignore")
            torch.onnx.export(graph, tuple(inputs), tmp, input_names=input_names,
                              output_names=output_names, dynamic_axes=dynamic,
                              opset_version=opset, do_constant_folding=True)
        model = onnx.load(tmp)
        # The tracer leaves some fixed output sizes symbolic (the chunk length of ACT's queries);
        # state them, so that the manifest and TensorRT see [batch, k, action_dim].
        for value, traced in zip(model.graph.output, [mirrored]):
            for d, size in zip(value.type.tensor_type.shape.dim[1:], traced.shape[1:]):
                d.ClearField("dim_param")
                d.dim_value = size
        onnx.save(model, tmp)
        onnx.checker.check_model(model, full_check=True)
    except BaseException as e:
        if os.path.exists(tmp):
            os.remove(tmp)  # never a partial file
        if isinstance(e, torch.onnx.errors.OnnxExporterError):
            raise refusal(graph, inputs, opset, e, label) from None
        if isinstance(e, (onnx.checker.ValidationError, onnx.shape_inference.InferenceError)):
            raise ExportError(f"{label}: onnx.checker refused the traced graph: {e}") from None
        raise
    os.replace(tmp, out)

    def shapes(values):
        return [{"name": v.name,
                 "shape": [-1 if d.dim_param else d.dim_value
                           for d in v.type.tensor_type.shape.dim]}
                for v in values]
    return {"name": label, "file": os.path.basename(out), "opset": opset,
            "inputs": shapes(model.graph.input), "outputs": shapes(model.graph.output),
            "mirror_max_abs_err": err}


def export_model(spec, opset, tolerance):
    make = policy_graph if spec["type"] == "act" else estimator_graph
    graph, input_names, inputs, output_names, expected = make(spec)
    return export_graph(graph, input_names, inputs, output_names, expected, spec["out"], opset,
                        tolerance, spec["name"])


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spec", required=True)
    ap.add_argument("--result", required=True)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    try:
        with open(args.spec) as f:
            spec = json.load(f)
        opset = int(spec.get("opset", 17))
        if opset < MIN_OPSET:
            raise ExportError(f"{args.spec}: opset: expected {MIN_OPSET} or newer, found {opset}")
        results = []
        for m in spec["models"]:
            try:
                results.append(export_model(m, opset, float(spec.get("tolerance", 1e-4))))
            except ExportError:
                raise
            except Exception as e:  # a missing file, weights of another shape: one line, named
                raise ExportError(f"{m.get('name', '?')}: {type(e).__name__}: {e}") from None
    except ExportError as e:
        print(f"onnx export: {e}", file=sys.stderr)
        return 1
    with open(args.result + ".tmp", "w") as f:
        json.dump({"models": results}, f, indent=1)
    os.replace(args.result + ".tmp", args.result)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
