"""``zsl_jax.determinism``: XLA's deterministic GPU kernels, set before jax
starts (the GPU's repeat itself is measured on the card, RESULTS session 62)."""

from __future__ import annotations

import os
import subprocess
import sys

import jax.numpy as jnp
import pytest

from zsl_jax import determinism


def test_with_flag_adds_once_and_keeps_other_flags():
  assert determinism.with_flag('') == determinism.FLAG
  other = '--xla_force_host_platform_device_count=2'
  both = determinism.with_flag(other)
  assert both.split() == [other, determinism.FLAG]
  assert determinism.with_flag(both) == both


def test_enable_on_an_environment_and_what_it_reads():
  env = {'XLA_FLAGS': '--xla_cpu_enable_fast_math=false'}
  assert not determinism.enabled(env)
  determinism.enable(env)
  assert determinism.enabled(env)
  assert env['XLA_FLAGS'].startswith('--xla_cpu_enable_fast_math=false ')
  determinism.enable(env)  # idempotent
  assert env['XLA_FLAGS'].split().count(determinism.FLAG) == 1
  for on in ({}, {'ZSL_DETERMINISTIC': '1'}, {'ZSL_DETERMINISTIC': ''}):
    assert determinism.wanted(on)
  for off in ('0', 'false', 'No', 'off'):
    assert not determinism.wanted({'ZSL_DETERMINISTIC': off})


def test_enable_refuses_once_jax_runs_without_it(monkeypatch):
  jnp.ones(2).sum().block_until_ready()  # this process's backend is up
  monkeypatch.setenv('XLA_FLAGS', '')
  with pytest.raises(RuntimeError, match='before any jax computation'):
    determinism.enable()
  assert os.environ['XLA_FLAGS'] == ''  # left as it was


def _zsl_in_fresh_process(tmp_path, *argv, env=None):
  """Runs ``zsl ARGV`` in a new Python (jax not started yet), then one jax
  computation; prints XLA_FLAGS as the process saw it."""
  code = ('import os, sys; from zsl_jax.cli import main; '
          f'rc = main({list(argv)!r}); import jax.numpy as jnp; '
          'print(rc, float(jnp.ones(3).sum()), repr(os.environ.get('
          '"XLA_FLAGS", "")))')
  env = dict(os.environ, **(env or {}))
  env.pop('XLA_FLAGS', None)
  out = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
  assert out.returncode == 0, out.stderr
  return out.stdout.strip().splitlines()[-1]


def test_zsl_sets_the_flag_before_jax_starts(tmp_path):
  # A command that fails on its input before any computation: fast, and the
  # flag is already set by then. XLA accepts it on a CPU (3.0 computed).
  missing = str(tmp_path / 'missing.npz')
  fit = ['fit', '--data', missing, '--out', str(tmp_path / 'm')]
  line = _zsl_in_fresh_process(tmp_path, *fit)
  assert line.startswith('2 3.0 ') and determinism.FLAG in line
  off = _zsl_in_fresh_process(tmp_path, '--no-deterministic', *fit)
  assert off == "2 3.0 ''"
  by_env = _zsl_in_fresh_process(tmp_path, *fit,
                                 env={'ZSL_DETERMINISTIC': '0'})
  assert by_env == "2 3.0 ''"
  forced = _zsl_in_fresh_process(tmp_path, '--deterministic', *fit,
                                 env={'ZSL_DETERMINISTIC': '0'})
  assert determinism.FLAG in forced
