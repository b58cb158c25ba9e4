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


def write_json(path: str, obj: Any, **dump_kwargs) -> str:
  """Writes obj to path through a temporary file and a rename; returns path."""
  os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
  dump_kwargs.setdefault('indent', 1)
  with open(path + '.tmp', 'w') as f:
    json.dump(obj, f, **dump_kwargs)
  os.replace(path + '.tmp', path)
  return path
