"""The timing loop the step benchmarks share (model_step, fit_step, gru_step).

One function compiled ahead of time, one warm-up call, then ``repeats``
timed calls, each waited for: the compile is timed apart, and the best call
is the figure (the others say how noisy it was).
"""

from __future__ import annotations

import time
from typing import Any, Callable

import jax


def time_compiled(fn: Callable, *args, repeats: int
                  ) -> tuple[Any, Any, dict[str, Any]]:
  """Times ``jax.jit(fn)(*args)``.

  Returns:
    (the compiled function, the warm-up call's output,
    {'compile_s', 'times_s', 'best_s'}).
  """
  t0 = time.perf_counter()
  compiled = jax.jit(fn).lower(*args).compile()
  compile_s = time.perf_counter() - t0
  out = jax.block_until_ready(compiled(*args))  # warm-up
  times = []
  for _ in range(repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(compiled(*args))
    times.append(time.perf_counter() - t0)
  return compiled, out, {'compile_s': compile_s, 'times_s': times,
                         'best_s': min(times)}
