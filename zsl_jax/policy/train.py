"""PPO in the self-model env (or the real MJX env, with the same settings).

``train_policy`` wraps ``brax.training.agents.ppo.train.train``: the network
factory's kwargs come from a :class:`PPOConfig` and are saved beside the
params, so ``load_policy`` rebuilds the same inference function anywhere.

Throughput is measured here, as env steps between two progress calls over
the wall-clock time between them: brax's ``training/sps`` leaves out the
resets and evaluations between epochs.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import time
from typing import Any, Callable

import jax
import numpy as np

from zsl_jax.policy.config import PPOConfig

FORMAT = 'zsl_jax.policy/1'
_PARAMS_DIR = 'params'
_META_FILE = 'policy.json'
_POLICY_DIR = 'policy'  # train_policy's final policy inside its out_dir


# -- networks -------------------------------------------------------------------
def network_kwargs(config: PPOConfig) -> dict[str, Any]:
  """The JSON-able kwargs of the PPO network factory a config implies."""
  return {'policy_hidden_layer_sizes': list(config.policy_hidden),
          'value_hidden_layer_sizes': list(config.value_hidden),
          'activation': config.activation}


def make_network_factory(kwargs: dict[str, Any]):
  """``ppo_networks.make_ppo_networks`` with the saved kwargs bound."""
  from brax.training import networks
  from brax.training.agents.ppo import networks as ppo_networks
  if kwargs['activation'] not in networks.ACTIVATION:
    raise ValueError(f'unknown activation {kwargs["activation"]!r}; valid: '
                     f'{sorted(networks.ACTIVATION)}')
  return functools.partial(
      ppo_networks.make_ppo_networks,
      policy_hidden_layer_sizes=tuple(kwargs['policy_hidden_layer_sizes']),
      value_hidden_layer_sizes=tuple(kwargs['value_hidden_layer_sizes']),
      activation=networks.ACTIVATION[kwargs['activation']])


def _build_apply(network: dict[str, Any]):
  """(params, obs [..., D], rng, deterministic) -> action [..., A].

  One function per network config: policies of the same network share it,
  so a rollout jitted for one (``evaluate``) runs the others uncompiled."""
  return _apply_of(json.dumps(network, sort_keys=True))


@functools.lru_cache(maxsize=None)
def _apply_of(network_json: str):
  network = json.loads(network_json)
  from brax.training import types
  from brax.training.acme import running_statistics
  from brax.training.agents.ppo import networks as ppo_networks
  normalize = (running_statistics.normalize if network['normalize_observations']
               else types.identity_observation_preprocessor)
  ppo_network = make_network_factory(network['factory_kwargs'])(
      network['observation_size'], network['action_size'],
      preprocess_observations_fn=normalize)
  make_policy = ppo_networks.make_inference_fn(ppo_network)

  def apply(params, obs, rng, deterministic: bool = True):
    action, _ = make_policy(params, deterministic=deterministic)(obs, rng)
    return action

  return apply


# eq=False: hashed by identity, so ``jax.jit(policy)`` works (params are
# arrays, which do not hash).
@dataclasses.dataclass(frozen=True, eq=False)
class Policy:
  """An inference function with what it was trained for.

  ``policy(obs [..., D], rng) -> action [..., A]`` in [-1, 1]. ``apply`` takes
  the params as an argument, so a jitted rollout can be compiled once and
  fed several policies (or a random one) of the same network.
  """

  params: Any
  apply: Callable[..., jax.Array]
  robot: str
  task: str
  sensor_names: tuple[str, ...]
  deterministic: bool = True

  def __call__(self, obs: jax.Array, rng: jax.Array) -> jax.Array:
    return self.apply(self.params, obs, rng, self.deterministic)


@dataclasses.dataclass(frozen=True)
class PolicyArtifact:
  """A trained policy: params (normalizer, policy, value) and its network.

  Attributes:
    params: brax's ``(normalizer_params, policy_params, value_params)``.
    network: JSON network config: observation_size, action_size,
      normalize_observations, factory_kwargs.
    meta: robot, task, sensor names, where it was trained ('model'/'mjx'),
      the PPO config and steps.
  """

  params: Any
  network: dict[str, Any]
  meta: dict[str, Any]

  @property
  def robot(self) -> str:
    return self.meta['robot']

  @property
  def task(self) -> str:
    return self.meta['task']

  def policy(self, deterministic: bool = True) -> Policy:
    return Policy(params=self.params, apply=_build_apply(self.network),
                  robot=self.robot, task=self.task,
                  sensor_names=tuple(self.meta['sensor_names']),
                  deterministic=deterministic)

  def save(self, path: str, *, force: bool = True) -> str:
    """Writes ``path/params`` (orbax) and ``path/policy.json``."""
    from flax.training import orbax_utils
    from orbax import checkpoint as ocp
    path = os.path.abspath(path)
    if os.path.exists(os.path.join(path, _META_FILE)) and not force:
      raise FileExistsError(f'{path} holds a policy; pass force=True')
    os.makedirs(path, exist_ok=True)
    params = jax.device_get(self.params)
    ocp.PyTreeCheckpointer().save(
        os.path.join(path, _PARAMS_DIR), params, force=True,
        save_args=orbax_utils.save_args_from_target(params))
    with open(os.path.join(path, _META_FILE), 'w') as f:
      json.dump({'format': FORMAT, 'network': self.network, 'meta': self.meta},
                f, indent=1)
    return path

  @classmethod
  def load(cls, path: str) -> 'PolicyArtifact':
    """From a saved policy's folder, or the training folder that holds it
    (``zsl train``'s ``--out``, whose final policy is ``policy/``)."""
    from brax.training import checkpoint as brax_ckpt
    meta_path = os.path.join(path, _META_FILE)
    if not os.path.exists(meta_path) and os.path.exists(
        os.path.join(path, _POLICY_DIR, _META_FILE)):
      path = os.path.join(path, _POLICY_DIR)
      meta_path = os.path.join(path, _META_FILE)
    if not os.path.exists(meta_path):
      raise FileNotFoundError(f'no policy at {path} (no {_META_FILE})')
    with open(meta_path) as f:
      d = json.load(f)
    if d.get('format') != FORMAT:
      raise ValueError(f'{path} has format {d.get("format")!r}, expected '
                       f'{FORMAT!r}')
    # brax's loader rebuilds the running-statistics state from its dict.
    params = brax_ckpt.load(os.path.abspath(os.path.join(path, _PARAMS_DIR)))
    return cls(params=tuple(params), network=d['network'], meta=d['meta'])


def load_policy(path: str, deterministic: bool = True) -> Policy:
  """Rebuilds the inference function ``policy(obs, rng) -> action``."""
  return PolicyArtifact.load(path).policy(deterministic)


def as_policy(policy, deterministic: bool = True) -> Policy:
  """A ``Policy`` from a ``Policy``, a ``PolicyArtifact`` or a saved
  policy's path (what ``evaluate`` and ``data.collect`` accept).

  Raises:
    TypeError: anything else.
  """
  if isinstance(policy, str):
    return load_policy(policy, deterministic)
  if isinstance(policy, PolicyArtifact):
    return policy.policy(deterministic)
  if not isinstance(policy, Policy):
    raise TypeError(f'expected a Policy, PolicyArtifact or path, got '
                    f'{type(policy)}')
  return policy


def env_for_policy(policy: Policy, robot: str, task: str,
                   remedy: str = 'use a policy trained on this robot\'s '
                   'sensor layout', **env_kwargs):
  """The MJX env of ``robot`` and ``task`` for ``policy`` to run in.

  In the velocity frame the policy's sensor names say (unless
  ``env_kwargs`` sets ``velocity_frame``), checked against the policy's
  robot and sensors, so a policy never drives an env it cannot read.

  Args:
    policy: a ``Policy``.
    robot: the robot.
    task: any registered task.
    remedy: what the user should do on a mismatch, for the message.
    **env_kwargs: further ``zsl_jax.envs.make`` options.

  Raises:
    ValueError: unknown robot or task, or a policy of another robot or
      sensor layout.
  """
  from zsl_jax import envs  # lazily: loading a policy needs no MJX
  if env_kwargs.get('velocity_frame') is None:
    env_kwargs['velocity_frame'] = envs.velocity_frame(policy.sensor_names)
  env = envs.make(robot, task=task, **env_kwargs)
  env.spec.require('the policy', policy.robot, policy.sensor_names, remedy)
  return env


# -- training -------------------------------------------------------------------
def _latest_checkpoint(folder: str) -> tuple[str, int] | None:
  if not os.path.isdir(folder):
    return None
  steps = sorted(int(n) for n in os.listdir(folder) if n.isdigit())
  return (os.path.join(folder, f'{steps[-1]:012d}'), steps[-1]) if steps else None


def _scalars(metrics: dict[str, Any]) -> dict[str, float]:
  out = {}
  for k, v in metrics.items():
    try:
      a = np.asarray(v)
    except Exception:  # pylint: disable=broad-except
      continue
    if a.size == 1 and np.issubdtype(a.dtype, np.number):
      out[k] = float(a.reshape(()))
  return out


def train_policy(env, config: PPOConfig, progress_fn: Callable[[int, dict],
                                                              None] | None = None,
                 progress: bool = False, out_dir: str | None = None,
                 resume: bool = False, eval_env=None
                 ) -> tuple[PolicyArtifact, list[dict[str, float]]]:
  """Trains a PPO policy in ``env`` (a ``ModelEnv`` or a real ``RobotEnv``).

  Args:
    env: an unwrapped brax env with ``robot``, ``spec``, ``task_name``.
    config: PPO settings.
    progress_fn: called ``(step, metrics)`` at every evaluation; metrics hold
      brax's ``eval/*`` and ``training/*`` scalars plus ``wall_s`` and ``sps``
      (our env steps per second since the previous call).
    progress: show a tqdm bar (steps, return, steps/s).
    out_dir: if given, per-evaluation checkpoints (brax's format, named by
      env step) go to ``out_dir/checkpoints``, the final policy to
      ``out_dir/policy`` and the history to ``out_dir/history.json``.
    resume: continue from the latest checkpoint in ``out_dir/checkpoints``.
      brax saves params and normalizer only, so the optimizer state starts
      afresh; the steps already done count toward ``num_timesteps``.
    eval_env: env for brax's evaluations (default: ``env``).

  Returns:
    (the policy artifact, the history: one dict of scalars per evaluation).
  """
  import zsl_jax.compat  # noqa: F401  (installs device_put_replicated)
  from brax.training.agents.ppo import train as ppo_train
  zsl_jax.compat.install()
  zsl_jax.compat.install_steady_evaluator()
  config.validate()
  episode_length = config.episode_length or env.episode_length
  kwargs = network_kwargs(config)
  factory = make_network_factory(kwargs)

  start_step, restore = 0, None
  ckpt_dir = os.path.abspath(os.path.join(out_dir, 'checkpoints')) if out_dir \
      else None
  if resume:
    if ckpt_dir is None:
      raise ValueError('resume needs out_dir')
    found = _latest_checkpoint(ckpt_dir)
    if found is not None:
      restore, start_step = found
  remaining = max(config.num_timesteps - start_step, 0)

  history: list[dict[str, float]] = []
  bar = None
  if progress:
    from tqdm.auto import tqdm
    bar = tqdm(total=config.num_timesteps, initial=start_step, unit='step',
               unit_scale=True, desc=f'ppo {env.robot.name}/{env.task_name}'
               f' [{env.backend}]')
  t0 = time.perf_counter()
  last = {'step': start_step, 't': t0}

  def on_progress(step, metrics):
    now = time.perf_counter()
    step = int(step) + start_step
    row = _scalars(metrics)
    dt = now - last['t']
    row.update(step=step, wall_s=now - t0,
               sps=(step - last['step']) / dt if step > last['step'] else 0.0)
    last.update(step=step, t=now)
    history.append(row)
    if bar is not None:
      bar.update(step - bar.n)
      bar.set_postfix({'return': f'{row.get("eval/episode_reward", np.nan):.3g}',
                       'sps': f'{row["sps"]:.0f}'})
    if progress_fn is not None:
      progress_fn(step, row)

  def save_checkpoint(step, make_policy, params):
    # Ours, not brax's save_checkpoint_path: brax numbers a resumed run's
    # checkpoints from 0 again, which would overwrite the earlier ones.
    del make_policy
    if ckpt_dir is None or step == 0:
      return
    from brax.training.agents.ppo import checkpoint as ppo_ckpt
    ppo_ckpt.save(ckpt_dir, int(step) + start_step, params,
                  ppo_ckpt.network_config(
                      observation_size=int(env.observation_size),
                      action_size=int(env.action_size),
                      normalize_observations=config.normalize_observations,
                      network_factory=factory))

  ppo_kwargs = dict(
      num_timesteps=remaining, num_envs=config.num_envs,
      episode_length=episode_length, action_repeat=1,
      learning_rate=config.learning_rate, entropy_cost=config.entropy_cost,
      discounting=config.discounting, unroll_length=config.unroll_length,
      batch_size=config.batch_size, num_minibatches=config.num_minibatches,
      num_updates_per_batch=config.num_updates_per_batch,
      normalize_observations=config.normalize_observations,
      reward_scaling=config.reward_scaling, max_grad_norm=config.max_grad_norm,
      network_factory=factory, seed=config.seed + start_step,
      num_evals=config.num_evals, num_eval_envs=config.num_eval_envs,
      deterministic_eval=config.deterministic_eval, eval_env=eval_env,
      num_resets_per_eval=config.num_resets_per_eval,
      progress_fn=on_progress, policy_params_fn=save_checkpoint,
      restore_checkpoint_path=restore,
      # jit the reset where we can (pmap adds a compile), but brax 0.14.2's
      # jitted re-reset between evaluations gets [devices, envs] keys that
      # only its pmap path unbatches.
      use_pmap_on_reset=config.num_resets_per_eval > 0)
  try:
    _, params, _ = ppo_train.train(
        env, **dict(ppo_kwargs, eval_env=eval_env or env))
  finally:
    if bar is not None:
      bar.close()

  network = {'observation_size': int(env.observation_size),
             'action_size': int(env.action_size),
             'normalize_observations': bool(config.normalize_observations),
             'factory_kwargs': kwargs}
  meta = {'robot': env.robot.name, 'task': env.task_name,
          'sensor_names': list(env.spec.names), 'trained_in': env.backend,
          'episode_length': int(episode_length),
          'num_timesteps': int(max(config.num_timesteps, start_step)),
          'resumed_from_step': int(start_step),
          'train_seconds': time.perf_counter() - t0,
          'ppo_config': config.to_json()}
  artifact = PolicyArtifact(params=jax.device_get(tuple(params)),
                            network=network, meta=meta)
  if out_dir is not None:
    artifact.save(os.path.join(out_dir, _POLICY_DIR))
    with open(os.path.join(out_dir, 'history.json'), 'w') as f:
      json.dump(history, f, indent=1)
  return artifact, history


def enable_compilation_cache(path: str | None = None) -> str:
  """Turns on jax's persistent compilation cache (MJX compiles slowly on CPU).

  Args:
    path: cache folder; default ``$ZSL_JAX_CACHE`` or ``~/.cache/zsl_jax/jax``.

  Returns:
    The folder used.
  """
  path = path or os.environ.get('ZSL_JAX_CACHE') or os.path.expanduser(
      '~/.cache/zsl_jax/jax')
  os.makedirs(path, exist_ok=True)
  jax.config.update('jax_compilation_cache_dir', path)
  jax.config.update('jax_persistent_cache_min_compile_time_secs', 1.0)
  jax.config.update('jax_persistent_cache_min_entry_size_bytes', 0)
  return path
