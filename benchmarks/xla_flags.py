"""The XLA:CPU flag the benchmarks run under.

jaxhaul's own programs carry `jaxhaul.COMPILER_OPTIONS` (no YNNPACK reduce fusions; README,
"XLA flags"); the benchmarks set the same as the process-wide flag before JAX starts, so their
hand-written baselines and private kernels are compiled the same way as the library's programs.
"""

import os

NO_YNN_REDUCE = "--xla_cpu_experimental_ynn_fusion_type=-reduce"


def set_cpu_flag(xla_defaults: bool = False) -> None:
    """Add `NO_YNN_REDUCE` to `XLA_FLAGS` (before JAX's backend starts) unless the flags choose
    the fusion types already; `xla_defaults`: keep XLA's defaults for every program instead."""
    if xla_defaults:
        os.environ["JAXHAUL_XLA_DEFAULTS"] = "1"
        return
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_experimental_ynn_fusion_type" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} {NO_YNN_REDUCE}".strip()
