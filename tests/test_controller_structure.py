"""Each controller concept lives in the module its name suggests: the policy plumbing every
built-in policy shares (``policy_plumbing``) and the model context of the model-based ones
(``model_context``) are not part of the NDI-MPC policy's module, so ``zero``,
``conventional`` and ``ndi-pinv`` do not depend on it."""

from __future__ import annotations

import ast
from pathlib import Path

import ftfc_gym.controllers as controllers_pkg

PACKAGE = Path(controllers_pkg.__file__).parent


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {node.module or "" for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and node.level == 1}


def test_the_baselines_do_not_import_the_ndi_mpc_policy():
    assert "ndi_mpc_policy" not in _imported_modules(PACKAGE / "baselines.py")
    assert "policy_plumbing" in _imported_modules(PACKAGE / "baselines.py")


def test_shared_policy_parts_are_defined_where_their_names_say():
    from ftfc_gym.controllers import model_context, ndi_mpc_policy, policy_plumbing

    for name in ("PredictorPolicy", "DelegatingPolicy", "EffectorPlumbing", "env_inputs",
                 "control_dt_of"):
        assert getattr(policy_plumbing, name).__module__ == policy_plumbing.__name__
    for name in ("PredictorPolicy", "DelegatingPolicy", "EffectorPlumbing", "env_inputs",
                 "control_dt_of", "CONTROLLED_GROUPS"):
        # still importable from the old place
        assert getattr(ndi_mpc_policy, name) is getattr(policy_plumbing, name)
    assert model_context.ModelContext.__module__ == model_context.__name__
    assert ndi_mpc_policy.ModelContext is model_context.ModelContext
    assert "ModelContext" not in {n.name for n in ast.walk(ast.parse(
        (PACKAGE / "ndi_mpc_policy.py").read_text())) if isinstance(n, ast.ClassDef)}
