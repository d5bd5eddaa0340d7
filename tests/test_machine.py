"""Where a timing was taken: the processor model goes into training records and the benchmark
campaign's JSON (the same campaign took 580 s on one two-core machine and 1,281 s on another)."""

from __future__ import annotations

import platform

from ftfc_gym.evaluation import provenance
from ftfc_gym.evaluation.provenance import cpu_model, machine


def test_cpu_model_reads_the_model_name_or_falls_back(tmp_path, monkeypatch):
    info = machine()
    assert set(info) == {"platform", "processor", "cpu_count", "python"}
    assert info["processor"] == cpu_model() and info["processor"]
    real_open = open

    def no_cpuinfo(path, *a, **k):
        if str(path) == "/proc/cpuinfo":
            raise OSError("no /proc here")
        return real_open(path, *a, **k)

    monkeypatch.setattr("builtins.open", no_cpuinfo)
    assert provenance.cpu_model() == (platform.processor() or platform.machine())
