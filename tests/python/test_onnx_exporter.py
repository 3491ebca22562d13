"""The ONNX exporter's refusals (python/craft/onnx_export.py; `craft export --onnx` runs it and
tests/export/test_onnx_export.cpp checks its files against ONNX Runtime): an operation ONNX
cannot express is named with its module, a mirror that drifted from the C++ forward is refused,
and neither leaves a file behind."""
import json

import pytest
import torch
from torch import nn

from craft import onnx_export


class Spectrum(nn.Module):
    def forward(self, x):
        return torch.linalg.svd(x).S  # aten::linalg_svd has no ONNX mapping in torch 1.13


class Net(nn.Module):
    def __init__(self):
        super().__init__()
        self.proj = nn.Linear(4, 4)
        self.spectrum = Spectrum()

    def forward(self, x):
        return self.spectrum(self.proj(x))


def export(tmp_path, graph, x, expected):
    return onnx_export.export_graph(graph, ["x"], [x], ["y"], expected, str(tmp_path / "m.onnx"),
                                    17, 1e-4, "estimator")


def test_an_operation_onnx_cannot_express_is_named_with_its_module(tmp_path):
    net = Net().eval()
    x = torch.randn(2, 4, 4)
    with torch.no_grad():
        expected = net(x)
    with pytest.raises(onnx_export.ExportError) as e:
        export(tmp_path, net, x, expected)
    assert "module spectrum" in str(e.value)
    assert "aten::linalg_svd" in str(e.value)
    assert "opset 17" in str(e.value)
    assert list(tmp_path.iterdir()) == []


def test_a_mirror_that_differs_from_the_cpp_forward_is_refused(tmp_path):
    net = nn.Linear(4, 3).eval()
    x = torch.randn(2, 4)
    with torch.no_grad():
        expected = net(x) + 1e-3
    with pytest.raises(onnx_export.ExportError, match="differs from the C\\+\\+ forward by 0.001"):
        export(tmp_path, net, x, expected)
    assert list(tmp_path.iterdir()) == []


def test_a_linear_exports_with_a_dynamic_batch(tmp_path):
    net = nn.Linear(4, 3).eval()
    x = torch.randn(2, 4)
    with torch.no_grad():
        result = export(tmp_path, net, x, net(x))
    assert result["inputs"] == [{"name": "x", "shape": [-1, 4]}]
    assert result["outputs"] == [{"name": "y", "shape": [-1, 3]}]
    assert result["mirror_max_abs_err"] == 0.0
    assert (tmp_path / "m.onnx").exists()


def test_an_opset_below_13_is_refused(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"opset": 12, "models": []}))
    assert onnx_export.main(["--spec", str(spec), "--result", str(tmp_path / "r.json")]) == 1
    assert "opset: expected 13 or newer, found 12" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()
