"""512-bit vectors for the fused kernels: an opt-in for the whole process."""

from __future__ import annotations

#: LLVM's tuning flag for CPUs with AVX-512: vectorise loops 256 bits wide
#: (512-bit instructions once lowered the clock of early AVX-512 chips).
PREFER_256 = "prefer-256-bit"


def _host_features():
    import llvmlite.binding as llvm

    return llvm.get_host_cpu_features().flatten()


def wide_vector_cpu_features(host_features=None):
    """The ``NUMBA_CPU_FEATURES`` value that lets numba use 512-bit vectors.

    On CPUs with AVX-512, LLVM vectorises loops 256 bits wide by default, so
    the fused kernels use half the registers' width. With this value in the
    environment variable ``NUMBA_CPU_FEATURES`` (this CPU's features, with
    LLVM's preference for 256 bits turned off) numba compiles them 512 bits
    wide. On the project's 2-core machine that took the QANN's row pass from
    48-51 to 33-37 us per member in float32 and from 96-128 to 67-94 us in
    float64, and a population's epoch 10 to 25 % less time, with results
    equal to rounding (``python benchmarks/bench_kernels.py --compare-wide``,
    ``docs/performance.md``).

    numba reads the variable once, when it is imported, and applies it to
    every function it compiles in the process, so the package never sets it
    itself: set it when you start Python, and check the gain on your CPU
    with ``python benchmarks/bench_population.py --wide-vectors`` (some
    older AVX-512 CPUs lower their clock for 512-bit instructions). The
    kernels are compiled again, and cached, for the new features.

    Parameters
    ----------
    host_features : str, default=None
        A comma-separated LLVM feature string such as ``"+avx2,+avx512f"``
        (None: this CPU's, from llvmlite).

    Returns
    -------
    features : str
        ``host_features`` with ``-prefer-256-bit`` when they include
        ``+avx512f``; unchanged otherwise (setting them then changes
        nothing).

    Examples
    --------
    >>> from sklearn_qann.networks import wide_vector_cpu_features
    >>> wide_vector_cpu_features("+avx2,+avx512f,+prefer-256-bit")
    '+avx2,+avx512f,-prefer-256-bit'
    >>> wide_vector_cpu_features("+avx2,-avx512f")
    '+avx2,-avx512f'

    In a shell, for one run of a script::

        NUMBA_CPU_FEATURES="$(python -c 'from sklearn_qann.networks import \\
        wide_vector_cpu_features as f; print(f())')" python my_study.py
    """
    features = _host_features() if host_features is None else host_features
    if not isinstance(features, str) or not features:
        raise ValueError(
            "host_features must be a non-empty comma-separated LLVM feature "
            f"string such as '+avx2,+avx512f', got {features!r}."
        )
    flags = features.split(",")
    if "+avx512f" not in flags:
        return features
    flags = [f for f in flags if f.lstrip("+-") != PREFER_256]
    return ",".join([*flags, f"-{PREFER_256}"])
