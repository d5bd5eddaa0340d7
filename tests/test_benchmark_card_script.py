"""benchmarks/benchmark_card.py: the campaign script's own handling of its folders."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def script(benchmark_script):
    return benchmark_script("benchmark_card.py")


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
