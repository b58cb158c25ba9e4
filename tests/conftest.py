"""Shared test set-up: CPU only, a persistent compilation cache.

MJX step functions take seconds to compile on the CPU; the cache lets
identical programs (the same robot stepped by two tests) compile once per
machine, and across runs of the suite.
"""

import os

os.environ.setdefault('JAX_PLATFORMS', 'cpu')
os.environ.setdefault('TF_CPP_MIN_LOG_LEVEL', '2')

import jax  # noqa: E402

jax.config.update(
    'jax_compilation_cache_dir',
    os.environ.get('ZSL_TEST_JAX_CACHE',
                   os.path.join(os.path.expanduser('~'), '.cache',
                                'zsl_jax_test_xla')))
jax.config.update('jax_persistent_cache_min_compile_time_secs', 0.5)
jax.config.update('jax_persistent_cache_min_entry_size_bytes', 0)
