"""The package's surface: every public name documented in help() and in the .pyi stubs."""
import ast
import os

import craft


def stub_names(module):
    """The names a .pyi beside `module` defines at its top level."""
    path = os.path.splitext(module.__file__)[0] + ".pyi"
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets)
        elif isinstance(node, ast.ImportFrom):
            names.update(a.asname or a.name for a in node.names)
    return names


def test_the_stubs_cover_every_public_name():
    assert set(craft.__all__) - stub_names(craft) == set()
    assert set(craft.signals.__all__) - stub_names(craft.signals) == set()
    assert os.path.exists(os.path.join(os.path.dirname(craft.__file__), "py.typed"))


def test_help_gives_shapes_units_and_errors():
    assert "BundleError" in craft.Runtime.__doc__
    for text in ("[n] + info.tactile_sample_shape", "uT", "ValueError", "[joints]",
                 "[action_dim]", "rad", "recovery_done"):
        assert text in craft.Runtime.step.__doc__, text
    assert "[B, S, N]" in craft.signals.cwt.__doc__ and "Nyquist" in craft.signals.cwt.__doc__
    assert "[I, H, W]" in craft.TactileOutputs.sa_images.__doc__
    assert "EpisodeError" in craft.read_episode.__doc__
    for name in ("Runtime", "StepResult", "RuntimeInfo", "TactileStream", "EpisodeError",
                 "BundleError", "Error"):
        assert getattr(craft, name).__module__ == "craft", name


def test_errors_form_a_hierarchy():
    assert issubclass(craft.EpisodeError, craft.Error) and issubclass(craft.EpisodeError, ValueError)
    assert issubclass(craft.BundleError, craft.Error)
