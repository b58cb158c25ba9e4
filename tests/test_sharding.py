"""Data parallelism on 4 fake CPU devices (zsl_jax.sharding).

The device count is fixed when jax starts, so each run is a process of its
own (tests/sharding_worker.py) with
``--xla_force_host_platform_device_count=N`` added to ``$XLA_FLAGS``; the
runs start together and each test waits for its own.
"""

import json
import os
import subprocess
import sys

import jax
import numpy as np
import pytest

from zsl_jax import data, sharding

WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                      'sharding_worker.py')
RUNS = {'collect4': ('collect', 4, 'npz'), 'fit4': ('fit', 4, 'json'),
        'fit1': ('fit', 1, 'json'), 'ppo4': ('ppo', 4, 'json')}


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
  folder = tmp_path_factory.mktemp('sharding')
  procs = {}
  for name, (mode, count, ext) in RUNS.items():
    # Beside the suite's own XLA flags (conftest.py).
    flags = (os.environ.get('XLA_FLAGS', '') +
             f' --xla_force_host_platform_device_count={count}')
    env = dict(os.environ, JAX_PLATFORMS='cpu', XLA_FLAGS=flags.strip())
    out = str(folder / f'{name}.{ext}')
    procs[name] = (out, subprocess.Popen(
        [sys.executable, WORKER, mode, out], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True))

  def result(name):
    out, proc = procs[name]
    log, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, f'{name} failed:\n{log[-4000:]}'
    if out.endswith('.npz'):
      with np.load(out) as f:
        return {k: f[k] for k in f.files}
    with open(out) as f:
      return json.load(f)

  yield result
  for _, proc in procs.values():
    if proc.poll() is None:
      proc.kill()
      proc.wait()


def test_helpers_on_one_device():
  mesh = sharding.data_mesh([jax.devices()[0]])
  assert mesh.axis_names == ('data',) and mesh.devices.size == 1
  x = sharding.shard_batch({'a': np.zeros((3, 2))}, mesh)
  assert x['a'].sharding.spec == sharding.P('data')
  assert sharding.replicate(np.ones(2), mesh).sharding.spec == sharding.P()
  with pytest.raises(ValueError, match='leading'):
    sharding.shard_batch(np.float32(1), mesh)
  assert sharding.mesh_for(8, [jax.devices()[0]]) is None


def test_shard_batch_needs_a_divisible_batch():
  # A mesh of 4 (the same device, for the check only).
  mesh = sharding.data_mesh([jax.devices()[0]])
  fake = type('M', (), {'devices': np.zeros(4)})()
  with pytest.raises(ValueError, match='size 6.*4 devices.*multiple of 4'):
    sharding.check_divisible(6, fake)
  sharding.check_divisible(8, fake)
  assert sharding.divides(4, mesh)


def test_sharded_collection_matches_one_device(runs):
  r = runs('collect4')
  assert int(r['devices']) == 4 and bool(r['mesh'])
  for k in data._ARRAYS:
    a, b = r[f'sharded_{k}'], r[f'single_{k}']
    assert a.shape == b.shape and a.dtype == b.dtype
    if a.dtype == bool:
      np.testing.assert_array_equal(a, b, err_msg=k)
    else:  # the same draws; physics equal up to float rounding
      np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5, err_msg=k)
  np.testing.assert_array_equal(r['sharded_actions'], r['single_actions'])
  assert r['sharded_dones'].any()  # resets happened inside the data


def test_data_parallel_fit_matches_one_device(runs):
  four, one = runs('fit4'), runs('fit1')
  assert four['devices'] == 4 and four['mesh'] and four['param_devices'] == 4
  assert one['devices'] == 1 and not one['mesh']
  for k in ('train_loss', 'val_seq', 'grad_norm'):
    np.testing.assert_allclose(four[k], one[k], rtol=1e-4, err_msg=k)


def test_brax_ppo_on_four_devices(runs):
  r = runs('ppo4')
  assert r['devices'] == 4 and r['num_envs'] % 4 == 0
  assert r['evals'] == 2 and r['steps'][-1] >= 160 and r['finite']
  assert all(np.isfinite(x) for x in r['reward'])
