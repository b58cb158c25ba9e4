"""Shared test set-up: CPU only, a persistent compilation cache.

MJX step functions take seconds to compile on the CPU; the cache lets
identical programs (the same robot stepped by two tests) compile once per
machine, and across runs of the suite. ``$ZSL_JAX_CACHE`` is also what
``zsl run`` reads, so the CLI tests share the tests' cache rather than the
user's.
"""

import os

os.environ.setdefault('JAX_PLATFORMS', 'cpu')
os.environ.setdefault('TF_CPP_MIN_LOG_LEVEL', '2')

os.environ.setdefault(
    'ZSL_JAX_CACHE',
    os.path.join(os.path.expanduser('~'), '.cache', 'zsl_jax_test_xla'))

from zsl_jax.policy.train import enable_compilation_cache  # noqa: E402

enable_compilation_cache(os.environ['ZSL_JAX_CACHE'])
