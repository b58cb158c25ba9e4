"""Bit-reproducible GPU runs: XLA's deterministic kernels.

On a CPU a seed repeats a run to the bit. On a GPU it does not by default:
XLA's GPU kernels may add in whatever order threads arrive (atomic
scatter-adds and reductions, MJX's contact sums among them), and the robots
are chaotic, so the last bit's difference grows into another trajectory
within an episode. Five H200 collections of ant's data seed 0 gave five
datasets (session 61), and a random policy's mean distance moved by 0.5 to
1.4 m between runs of the same starts (session 48, H100).

XLA's flag ``--xla_gpu_deterministic_ops=true`` makes every such kernel
deterministic. Measured on one H200 (jax 0.11.2, session 62;
``benchmarks/RESULTS.md``): with it, two collections of ant's 105,000 random
tuples gave one dataset to the bit, and a whole ``transfer.py`` run
(halfcheetah: collect, fit, PPO, MJX evaluation) gave the same dataset, model
and returns three times over two machine starts, where every run without it
differed (72 s against 81 s for that whole run alone on the card). It is not
free for PPO: with it, brax PPO on ant at 4,096 envs ran 29 to 37 % fewer
steps per second on MJX and 4 to 8 % fewer on the model env (one H200,
session 64, two calls in either order).

XLA reads ``XLA_FLAGS`` once, when jax starts its first backend, so the flag
must be set before any computation: :func:`enable` refuses (rather than
silently doing nothing) once a backend is up with other flags. The ``zsl``
command sets it first thing, unless ``--no-deterministic`` or
``ZSL_DETERMINISTIC=0``. On a CPU the flag changes nothing.

Example, at the top of a script, before any jax computation::

  from zsl_jax import determinism
  determinism.enable()
"""

from __future__ import annotations

import os
from typing import MutableMapping

FLAG = '--xla_gpu_deterministic_ops=true'
ENV = 'ZSL_DETERMINISTIC'


def with_flag(flags: str) -> str:
  """``flags`` (an ``XLA_FLAGS`` value) with :data:`FLAG` added, if absent."""
  if FLAG in flags.split():
    return flags
  return f'{flags} {FLAG}'.strip()


def enabled(environ: MutableMapping[str, str] | None = None) -> bool:
  """Whether ``XLA_FLAGS`` asks for deterministic GPU kernels."""
  environ = os.environ if environ is None else environ
  return FLAG in environ.get('XLA_FLAGS', '').split()


def wanted(environ: MutableMapping[str, str] | None = None) -> bool:
  """The default of the ``zsl`` command: on unless ``ZSL_DETERMINISTIC`` is
  ``0``, ``false``, ``no`` or ``off``."""
  environ = os.environ if environ is None else environ
  value = environ.get(ENV, '').strip().lower()
  return value not in ('0', 'false', 'no', 'off')  # unset or empty: on


def _backends_started() -> bool:
  try:
    from jax._src import xla_bridge
    return bool(xla_bridge.backends_are_initialized())
  except (ImportError, AttributeError):  # another jax: assume not started
    return False


def enable(environ: MutableMapping[str, str] | None = None) -> None:
  """Adds :data:`FLAG` to ``XLA_FLAGS``, for every later backend start.

  Args:
    environ: the environment to change; default ``os.environ``.

  Raises:
    RuntimeError: a jax backend already started without the flag (it would
      have no effect in this process).
  """
  environ = os.environ if environ is None else environ
  if enabled(environ):
    return
  if environ is os.environ and _backends_started():
    raise RuntimeError(
        'jax already started its backend without XLA_FLAGS=' + FLAG +
        ': call zsl_jax.determinism.enable() before any jax computation (or '
        'export XLA_FLAGS before starting Python)')
  environ['XLA_FLAGS'] = with_flag(environ.get('XLA_FLAGS', ''))
