"""JSON results files: atomic writes and finite-or-None numbers.

Benchmarks and run summaries are read by scripts that resume sweeps, so a
file is either whole or absent (a killed run leaves no half file), and
numbers that JSON cannot hold (NaN, inf) are written as null.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any


def finite(x) -> float | None:
  """x as a float, or None where it is not a finite number."""
  try:
    x = float(x)
  except (TypeError, ValueError):
    return None
  return x if math.isfinite(x) else None


def plain(x):
  """x with its numpy and jax arrays and scalars as lists and Python numbers.

  Lists and tuples are converted element by element. Also serves as
  ``json.dump``'s ``default`` for what it cannot write.
  """
  import jax
  import numpy as np
  if isinstance(x, (list, tuple)):
    return [plain(v) for v in x]
  if isinstance(x, (np.ndarray, np.generic, jax.Array)):
    return np.asarray(x).tolist()
  return x


def write_json(path: str, obj: Any, **dump_kwargs) -> str:
  """Writes obj to path through a temporary file and a rename; returns path."""
  os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
  dump_kwargs.setdefault('indent', 1)
  with open(path + '.tmp', 'w') as f:
    json.dump(obj, f, **dump_kwargs)
  os.replace(path + '.tmp', path)
  return path
