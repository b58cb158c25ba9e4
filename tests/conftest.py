"""Shared test set-up: CPU only, a persistent compilation cache.

MJX step functions take seconds to compile on the CPU; the cache lets
identical programs (the same robot stepped by two tests) compile once per
machine, and across runs of the suite. ``$ZSL_JAX_CACHE`` is also what
``zsl run`` reads, so the CLI tests share the tests' cache rather than the
user's.

At the tests' sizes XLA's compile is most of the suite's time and the
programs' run the least of it, so the suite asks XLA for a cheaper compile
(``TEST_XLA_FLAGS``: no LLVM optimisation, no fusion emitters): about half
the CPU time of the whole suite on 2 cores (1,206 s -> 681 s, session 25),
the same programs, numerics within float rounding. Subprocesses (the CLI
tests, tests/sharding_worker.py) inherit them through ``$XLA_FLAGS``.
``ZSL_TEST_FULL_OPT=1`` keeps XLA's defaults.
"""

import os

os.environ.setdefault('JAX_PLATFORMS', 'cpu')
os.environ.setdefault('TF_CPP_MIN_LOG_LEVEL', '2')

TEST_XLA_FLAGS = ('--xla_backend_optimization_level=0',
                  '--xla_cpu_use_fusion_emitters=false')
if not os.environ.get('ZSL_TEST_FULL_OPT'):
  # Read when jax makes its CPU client (first use, after this file runs);
  # a flag the user set already wins.
  _flags = os.environ.get('XLA_FLAGS', '').split()
  _names = {f.split('=')[0] for f in _flags}
  os.environ['XLA_FLAGS'] = ' '.join(
      _flags + [f for f in TEST_XLA_FLAGS if f.split('=')[0] not in _names])

os.environ.setdefault(
    'ZSL_JAX_CACHE',
    os.path.join(os.path.expanduser('~'), '.cache', 'zsl_jax_test_xla'))

from zsl_jax.policy.train import enable_compilation_cache  # noqa: E402

enable_compilation_cache(os.environ['ZSL_JAX_CACHE'])
