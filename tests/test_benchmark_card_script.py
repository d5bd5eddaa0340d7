"""benchmarks/benchmark_card.py: the campaign script's own handling of its folders."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "benchmark_card.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("benchmark_card", _PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docs_folder_that_does_not_exist_yet_is_made(script, tmp_path):
    """Regression: the copy to a missing --docs folder crashed after the whole campaign."""
    docs = tmp_path / "new" / "docs"
    script.main(["--policies", "zero", "--scenarios", "nominal", "--episodes", "1",
                 "--workers", "1", "--out", str(tmp_path / "out"), "--docs", str(docs)])
    assert (docs / "card.md").is_file() and (docs / "card.png").is_file()
    assert (tmp_path / "out" / "benchmark_card.json").is_file()


def test_docs_that_is_a_file_is_refused_before_any_episode(script, tmp_path, capsys):
    bad = tmp_path / "card.md"
    bad.write_text("x")
    with pytest.raises(SystemExit):
        script.main(["--policies", "zero", "--scenarios", "nominal", "--episodes", "1",
                     "--out", str(tmp_path / "out"), "--docs", str(bad)])
    assert "is not a folder" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
