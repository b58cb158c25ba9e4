"""The ``zsl`` command line: collect, fit, train, eval, run.

Each stage's module registers its own sub-command (``register(subparsers)``
adds the parser and sets ``func``), so this file only assembles them. Options
left unset keep the stage's own defaults: only what the user typed overrides.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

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
