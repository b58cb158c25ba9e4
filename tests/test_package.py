"""Packaging: the wheel maps envs/ to zsl_jax.envs; the brax compat shim."""

import os
import pathlib
import subprocess
import sys
import zipfile

import jax
import numpy as np
import pytest

import zsl_jax
from zsl_jax import compat

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope='module')
def wheel_build(tmp_path_factory):
  """The wheel built from ROOT, and pip's log of the build."""
  out = tmp_path_factory.mktemp('wheel')
  build = subprocess.run(
      [sys.executable, '-m', 'pip', 'wheel', '--no-deps',
       '--no-build-isolation', '-q', '-w', str(out), ROOT],
      check=True, cwd=str(out), capture_output=True, text=True)
  (path,) = out.glob('zsl_jax-*.whl')
  return path, build.stdout + build.stderr


@pytest.fixture(scope='module')
def wheel(wheel_build):
  return wheel_build[0]


def test_wheel_installs_envs_as_zsl_jax_envs(wheel):
  names = zipfile.ZipFile(wheel).namelist()
  assert 'zsl_jax/envs/__init__.py' in names
  assert 'zsl_jax/envs/assets/humanoid.xml' in names
  # No top-level `envs` package: PyPI's `envs` distribution owns that name.
  assert not any(n.startswith('envs/') for n in names)
  assert any(n.endswith('entry_points.txt') for n in names)


def test_wheel_builds_without_setuptools_package_warnings(wheel_build):
  # Every data folder is a listed package: setuptools warns (and plans to
  # stop shipping) a folder of package data that is absent from `packages`.
  assert 'absent from the `packages` configuration' not in wheel_build[1]
  # The licence is an SPDX string (a TOML table stops building in 2027).
  assert '`project.license` as a TOML table' not in wheel_build[1]


def test_wheel_carries_its_licence(wheel_build):
  wheel = zipfile.ZipFile(wheel_build[0])
  (meta,) = [n for n in wheel.namelist() if n.endswith('.dist-info/METADATA')]
  assert 'License-Expression: Apache-2.0' in wheel.read(meta).decode()
  assert any(n.endswith('.dist-info/licenses/LICENSE') for n in wheel.namelist())


def test_wheel_imports_from_a_clean_folder(wheel, tmp_path):
  target = tmp_path / 'site'
  subprocess.run([sys.executable, '-m', 'pip', 'install', '-q', '--no-deps',
                  '--target', str(target), str(wheel)], check=True)
  code = ('import zsl_jax, zsl_jax.envs as e; '
          'assert zsl_jax.__file__.startswith(%r), zsl_jax.__file__; '
          'print(e.sensor_spec("ant").size)' % str(target))
  env = dict(os.environ, PYTHONPATH=str(target), JAX_PLATFORMS='cpu')
  out = subprocess.run([sys.executable, '-c', code], check=True, cwd=tmp_path,
                       env=env, capture_output=True, text=True)
  assert out.stdout.strip() == '22'


def test_compat_shim_replicates_onto_devices(monkeypatch):
  # jax >= 0.10 has no device_put_replicated; the shim puts one back.
  monkeypatch.delattr(jax, 'device_put_replicated', raising=False)
  assert compat.install() is True
  assert jax.device_put_replicated is compat.device_put_replicated
  devices = jax.local_devices()
  tree = {'w': np.arange(6.0).reshape(2, 3), 'step': np.int32(7)}
  out = jax.device_put_replicated(tree, devices)
  assert out['w'].shape == (len(devices), 2, 3)
  assert out['step'].shape == (len(devices),)
  np.testing.assert_array_equal(out['w'][0], tree['w'])
  assert set(out['w'].sharding.device_set) == set(devices)
  # What brax's trainers call it through.
  from brax.training import pmap
  np.testing.assert_array_equal(pmap.bcast_local_devices(np.ones(2)),
                                np.ones((len(devices), 2)))
  # It never shadows a real implementation.
  assert compat.install() is False


def test_shim_is_installed_on_import():
  assert hasattr(jax, 'device_put_replicated')
  assert zsl_jax.__version__


def test_envs_import_from_the_repository_root():
  # python -c / python -m from a checkout put the tree's zsl_jax first on
  # sys.path; zsl_jax.envs must still be the envs/ folder.
  root = pathlib.Path(ROOT)
  code = ('import zsl_jax, zsl_jax.envs, zsl_jax.envs.robots as r; '
          'print(zsl_jax.__file__); print(zsl_jax.envs.__file__); '
          'print(r.__file__)')
  out = subprocess.run([sys.executable, '-c', code], cwd=root, check=True,
                       capture_output=True, text=True).stdout.split()
  assert out[0] == str(root / 'zsl_jax' / '__init__.py')
  assert out[1] == str(root / 'envs' / '__init__.py')
  assert out[2] == str(root / 'envs' / 'robots.py')
