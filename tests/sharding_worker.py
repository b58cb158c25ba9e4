"""Runs one stage on fake CPU devices for tests/test_sharding.py.

``python tests/sharding_worker.py MODE OUT``, with
``XLA_FLAGS=--xla_force_host_platform_device_count=N`` set by the caller
(it must be set before jax starts, hence a process of its own). Writes
``OUT`` (.npz for collect, .json otherwise).
"""

import json
import os
import sys

os.environ.setdefault('JAX_PLATFORMS', 'cpu')
os.environ.setdefault('TF_CPP_MIN_LOG_LEVEL', '2')

os.environ.setdefault(
    'ZSL_JAX_CACHE',
    os.path.join(os.path.expanduser('~'), '.cache', 'zsl_jax_test_xla'))

import jax  # noqa: E402
import numpy as np  # noqa: E402

from zsl_jax.policy.train import enable_compilation_cache  # noqa: E402

enable_compilation_cache(os.environ['ZSL_JAX_CACHE'])  # as tests/conftest.py

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from zsl_jax import data, envs, sharding  # noqa: E402


def collect(out):
  kw = dict(num_envs=4, seed=3, episode_length=7)
  sharded = data.collect('hopper', 80, **kw)
  single = data.collect('hopper', 80, devices=jax.devices()[:1], **kw)
  np.savez(out, devices=jax.local_device_count(),
           mesh=sharding.mesh_for(4) is not None,
           **{f'sharded_{k}': getattr(sharded, k) for k in data._ARRAYS},
           **{f'single_{k}': getattr(single, k) for k in data._ARRAYS})


def fit(out):
  from test_selfmodel import linear_dataset
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig
  from zsl_jax.selfmodel import fit as fit_fn
  from zsl_jax.selfmodel.training import make_epoch_fn
  train = linear_dataset(num_envs=8, steps=30, seed=0, episode=(10, 40))
  val = linear_dataset(num_envs=4, steps=30, seed=1, episode=(10, 40))
  fc = FitConfig(seq_len=5, batch_size=8, windows_per_epoch=32, max_epochs=3,
                 patience=10, val_windows=16, val_batch_size=8)
  model, history = fit_fn(train, val,
                          SelfModelConfig(hidden_size=16, decoder_layers=(16,)),
                          fc)
  leaf = jax.tree_util.tree_leaves(model.params)[0]
  fn = make_epoch_fn(model.config, fc)
  json.dump({'devices': jax.local_device_count(),
             'param_devices': len(leaf.sharding.device_set),
             'mesh': getattr(fn, 'mesh', None) is not None,
             'train_loss': history['train_loss'],
             'val_seq': history['val_seq'],
             'grad_norm': history['grad_norm']}, open(out, 'w'))


def ppo(out):
  from zsl_jax.policy import config as cfg_lib
  from zsl_jax.policy.model_env import ModelEnv
  from zsl_jax.policy.train import train_policy
  from zsl_jax.selfmodel import SelfModel, SelfModelConfig
  robot = 'hopper'
  spec = envs.sensor_spec(robot)
  config = SelfModelConfig(hidden_size=16, decoder_layers=(16,)).for_data(
      robot, spec.names, spec.size, envs.make(robot).action_size)
  model = SelfModel.create(config, jax.random.PRNGKey(0))
  env = ModelEnv(model, robot, 'walk')
  cfg = cfg_lib.tiny()  # num_envs=8: 2 envs on each of 4 devices
  artifact, history = train_policy(env, cfg)
  leaf = jax.tree_util.tree_leaves(artifact.params)[-1]
  json.dump({'devices': jax.local_device_count(), 'num_envs': cfg.num_envs,
             'evals': len(history),
             'steps': [h['step'] for h in history],
             'finite': bool(np.all(np.isfinite(np.asarray(leaf)))),
             'reward': [h.get('eval/episode_reward') for h in history]},
            open(out, 'w'))


if __name__ == '__main__':
  {'collect': collect, 'fit': fit, 'ppo': ppo}[sys.argv[1]](sys.argv[2])
