"""The ``zsl`` command line: collect, fit, train, eval, run.

Each stage's module registers its own sub-command (``register(subparsers)``
adds the parser and sets ``func``), so this file only assembles them. Options
left unset keep the stage's own defaults: only what the user typed overrides.

Every command asks XLA for deterministic GPU kernels before jax starts
(``zsl_jax.determinism``), so that a seed repeats a run on a GPU as it does on
a CPU; ``zsl --no-deterministic COMMAND`` or ``ZSL_DETERMINISTIC=0`` leaves
XLA's defaults.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from zsl_jax import determinism

# Modules that register a sub-command, in the order `zsl --help` lists them.
_COMMANDS = (
    'zsl_jax.data_cli',
    'zsl_jax.selfmodel.cli',
    'zsl_jax.policy.cli',
)


def build_parser() -> argparse.ArgumentParser:
  parser = argparse.ArgumentParser(
      prog='zsl',
      description='Zero-shot learning on simulated robots: collect random '
      'data, fit a self-model, train policies inside it, check them in MJX.')
  parser.add_argument(
      '--deterministic', action=argparse.BooleanOptionalAction,
      default=None, help='XLA\'s deterministic GPU kernels, so that a seed '
      'repeats a run on a GPU (default on; ZSL_DETERMINISTIC=0 turns the '
      'default off; no effect on a CPU)')
  sub = parser.add_subparsers(dest='command', metavar='COMMAND')
  sub.required = True
  for name in _COMMANDS:
    try:
      module = importlib.import_module(name)
    except ModuleNotFoundError as e:
      if e.name != name:  # a real missing dependency, not an absent stage
        raise
      continue
    module.register(sub)
  return parser


def main(argv: list[str] | None = None) -> int:
  os.environ.setdefault('TF_CPP_MIN_LOG_LEVEL', '2')
  parser = build_parser()
  args = parser.parse_args(argv)
  if (determinism.wanted() if args.deterministic is None
      else args.deterministic):
    # Before any computation: XLA reads its flags when jax's backend starts.
    try:
      determinism.enable()
    except RuntimeError as e:
      # Called in a process whose jax already runs (a notebook, a test):
      # the flag cannot act now, which matters on a GPU only.
      import jax
      if jax.default_backend() != 'cpu':
        print(f'zsl: warning: {e}', file=sys.stderr)
  try:
    return int(args.func(args) or 0)
  except (ValueError, FileExistsError, FileNotFoundError) as e:
    # Bad input: one clear line, no traceback from deep inside jax.
    print(f'zsl {args.command}: error: {e}', file=sys.stderr)
    return 2
  except KeyboardInterrupt:
    print(f'zsl {args.command}: interrupted', file=sys.stderr)
    return 130


if __name__ == '__main__':
  sys.exit(main())
