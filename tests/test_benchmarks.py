"""Every benchmark script still imports: they reach into private modules, and
a renamed helper once left ``bench_simulator.py`` broken for several releases."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = sorted((Path(__file__).parents[1] / "benchmarks").glob("bench_*.py"))


def test_the_benchmarks_are_found():
    assert len(BENCHMARKS) >= 8


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.name)
def test_a_benchmark_imports_and_has_a_main(path):
    spec = importlib.util.spec_from_file_location(f"_bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # the scripts run only under __main__
    assert callable(getattr(module, "main", None))
    assert module.__doc__


def _load(name):
    path = next(p for p in BENCHMARKS if p.name == name)
    spec = importlib.util.spec_from_file_location(f"_bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_kernel_floor_runs_on_a_small_population(capsys):
    # The floor docs/performance.md argues from keeps running (no timing
    # is asserted: the machines are too noisy for that).
    bench = _load("bench_kernels.py")
    forward, backward, act = bench._floor_parts(np.float64, P=2, H=4, F=20, n=256)
    assert min(forward, backward, act) > 0
    bench.bounds(P=2, H=4, n=256)
    lines = [line for line in capsys.readouterr().out.splitlines() if "floor" in line]
    assert [line.split(":")[0].strip() for line in lines] == ["float32", "float64"]
