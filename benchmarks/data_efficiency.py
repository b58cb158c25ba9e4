"""The paper's data-efficiency experiment, one configuration per command.

**Model-trained run** (robot, data size, seed): collect ``--tuples`` random
(S_t, A_t, S_{t+1}) tuples for training plus a validation slice (one row in
20, at least one row: the paper's 100,000 + 5,000), fit a self-model on them,
train PPO inside the self-model only (``ppo_config(robot)``: 1,000,000 model
steps), and roll the policy out on the real MJX robot. The MJX return and
every real tuple used go to ``OUT_DIR/model_{robot}_{task}_n{tuples}_s{seed}
.json``; a command whose file exists does nothing, so a sweep resumes where
it stopped. Until then the run keeps its data and the fit's checkpoints in
``OUT_DIR/work/<that file's name>/`` (``--work-dir``), so a command cut off
mid-fit resumes its fit from the last epoch when run again (a GRU-256 fit
takes minutes on a GPU, an hour or more on a CPU); the fit's epochs and the
PPO evaluations (of the baseline's runs too) are printed to stderr as they go.

**Baseline** (``--baseline``): PPO on the real MJX env, recording the
learning curve (deterministic MJX return of ``num_eval_envs`` episodes
against real env steps, up to ``--real-steps``, 1,000,000 by default) to
``OUT_DIR/baseline_{robot}_{task}_s{seed}.json``. Its settings are chosen
for *sample* efficiency, not speed, since the factor divides by real steps:
16 envs and unrolls of 16 steps with 8 minibatches, so a PPO update follows
every 2,048 real steps (classic MuJoCo PPO's n_steps = 2048), and 10 passes
over each batch (``num_updates_per_batch``; classic PPO's n_epochs = 10)
squeeze each real step for more gradient steps; 256 envs and 4 passes
(``ppo_config``) spend ~8x more real steps per update. Learning rate,
entropy, discount, networks and episode length stay ``ppo_config``'s, the
same as the model-trained PPO, so the two optimise the same objective.
The long run's 41 evaluations are 26,624 real steps apart; a second, short
run of the same settings (``--early-steps``, 102,400 by default) is
evaluated after every update, so the curve's start, where model-trained
returns are usually met, is measured rather than interpolated. A baseline
file written without it gets only the short run added when its command runs
again.
``benchmarks/summarize.py`` turns both kinds of file into the paper's table.

**Variants** of the model-trained run (issue 7's options, measured the
paper's way): ``--members K`` fits an ensemble, ModelEnv's options
(``--disagreement-penalty``, ``--dataset-starts``, ``--member``, ...: the
flags of ``zsl train``) shape PPO in the model, ``--ppo KEY=VALUE``
overrides its settings (``episode_length=20``: short model episodes). The
MJX evaluation keeps the robot's episode length, the baseline's, so the
factor compares like with like. A variant's file name and table row carry
its label (``--label``, by default built from the options set:
``..._s0_k5_penalty10_starts1_ep20.json``); the paper's method has none.

**The velocity frame** (``--velocity-frame heading``, ant and humanoid):
the base's horizontal velocity along and across its heading, as the paper's
PyBullet robots measure it, instead of along world x and y. It changes the
sensor state and the walk's reward (``vel_fwd``), so it applies to both
kinds of run and ``summarize.py`` compares a run only with baselines of its
own frame; its files carry ``_heading`` after the task
(``model_ant_walk_heading_n1000_s0.json``, ``baseline_ant_walk_heading_s0
.json``).

  python benchmarks/data_efficiency.py --robot hopper --tuples 1000 --seed 0
  python benchmarks/data_efficiency.py --robot hopper --baseline --seed 0
  python benchmarks/data_efficiency.py --tiny --out-dir /tmp/de   # CPU smoke
  python benchmarks/data_efficiency.py --robot ant --tuples 1000 \
      --velocity-frame heading   # and --baseline --velocity-frame heading
  python benchmarks/data_efficiency.py --robot halfcheetah --tuples 100000 \
      --members 5 --disagreement-penalty 10 --dataset-starts 1.0 \
      --ppo episode_length=20 --fit-epochs 12   # the MOPO-style setting
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import sys
import time
from typing import Any, Callable

import jax
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.data import where_run
from zsl_jax.jsonio import finite, write_json

SIZES = (1_000, 10_000, 100_000)
# The baseline's dense start: 50 PPO updates of 2,048 real steps, each one
# evaluated (the long run's evaluations are 26,624 steps apart).
EARLY_STEPS = 102_400
# Sample-efficient real-env PPO (see the module docstring for why).
BASELINE_PPO = dict(num_envs=16, batch_size=16, unroll_length=16,
                    num_minibatches=8, num_updates_per_batch=10,
                    num_evals=41, num_eval_envs=16)
# CPU smoke sizes; the tests share MJX compiles with ppo_speed.py's --tiny,
# so keep the env counts and episode lengths equal to its TINY.
TINY = dict(tuples=2_000, rows=20, episodes=4, episode_length=20,
            real_steps=480, hidden=32, seq_len=10, num_evals=3)


# Short names of the options in a variant's default label.
_LABEL_NAMES = {'member': 'member-', 'disagreement_penalty': 'penalty',
                'penalty_floor': 'floor', 'disagreement_threshold': 'threshold',
                'halt_penalty': 'halt', 'dataset_starts': 'starts',
                'fall_margin': 'margin', 'fall_penalty': 'fall',
                'reward_penalty': 'rpenalty',
                'episode_length': 'ep'}


@dataclasses.dataclass(frozen=True)
class Variant:
  """What a model-trained run changes from the paper's method.

  Attributes:
    members: K self-models fitted together (1: one model, the paper's).
    env_options: ModelEnv's keyword options, as (name, value) pairs.
    ppo_overrides: ``KEY=VALUE`` changes to the PPO in the model.
    label: its name in file names and the table ('' for the paper's).
  """
  members: int = 1
  env_options: tuple[tuple[str, Any], ...] = ()
  ppo_overrides: tuple[str, ...] = ()
  label: str = ''

  def to_json(self) -> dict[str, Any]:
    return {'members': self.members, 'model_env_options':
            dict(self.env_options), 'ppo_overrides': list(self.ppo_overrides),
            'variant': self.label}


def variant_label(members: int, env_options: dict[str, Any],
                  ppo_overrides: list[str]) -> str:
  """A file-name-safe label of what is set: ``k5_penalty10_starts1_ep20``.

  Empty for the paper's method (one model, no options, no overrides).
  """
  def text(v):
    if isinstance(v, (tuple, list)):
      return '-'.join(text(x) for x in v)
    return format(v, 'g') if isinstance(v, float) else str(v)
  parts = [f'k{members}'] if members > 1 else []
  parts += [f'{_LABEL_NAMES.get(k, k)}{text(v)}'
            for k, v in env_options.items()]
  for item in ppo_overrides:
    key, _, value = item.partition('=')
    parts.append(f'{_LABEL_NAMES.get(key.strip(), key.strip())}'
                 f'{value.strip()}')
  return re.sub(r'[^A-Za-z0-9._-]+', '-', '_'.join(parts))


def tiny_fit_config(seed: int):
  from zsl_jax.selfmodel import FitConfig
  return FitConfig(seq_len=TINY['seq_len'], batch_size=32, max_epochs=2,
                   windows_per_epoch=256, val_windows=128, val_batch_size=128,
                   patience=2, seed=seed)


def data_layout(tuples: int) -> tuple[int, int, int]:
  """(train rows, validation rows, steps per row) for ``tuples`` train tuples.

  Rows of up to 1,000 steps (random episodes end far sooner), at least 10 rows
  so random resets cover the start distribution; validation is 1 row in 20,
  at least one: 1,000 -> 10 + 1 rows of 100 steps, 10,000 -> 10 + 1 rows of
  1,000, 100,000 -> 100 + 5 rows of 1,000 (the paper's 105,000).
  """
  steps = max(10, min(1000, tuples // 10))
  steps = steps // 10 * 10  # collect() rounds rows to reset_every = 10
  rows = max(2, math.ceil(tuples / steps))
  return rows, max(1, round(rows / 20)), steps


def pick_seq_len(train, val, longest: int) -> int:
  """The longest window <= ``longest`` that both splits hold windows of.

  Random hopper episodes rarely last 100 steps, so 1,000 tuples may hold no
  100-step window inside one episode; the paper's n = 100 is kept where the
  data allows.
  """
  for n in (longest, 50, 20, 10, 5):
    if n <= longest and len(train.window_starts(n)) >= 1 and len(
        val.window_starts(n)) >= 1:
      return n
  raise ValueError('the data holds no 5-step window inside one episode')


def fit_progress(epoch: int, metrics: dict[str, Any]) -> None:
  """One stderr line per fit epoch, so a long fit shows where it is."""
  from zsl_jax.selfmodel import epoch_line
  print('fit ' + epoch_line(epoch, metrics), file=sys.stderr, flush=True)


def fit_model(robot: str, tuples: int, seed: int, tiny: bool,
              fit_epochs: int | None = None, work_dir: str | None = None,
              members: int = 1, velocity_frame: str = 'world'
              ) -> tuple[Any, dict[str, Any], Any]:
  """Collects random data and fits a self-model (or an ensemble).

  ``fit_epochs`` caps the fit's epochs (``FitConfig.max_epochs``, 200 by
  default with early stopping): ``zsl run``'s ``--fit-epochs``.
  ``work_dir`` keeps the dataset (``data.npz``) and the fit's checkpoints
  (``selfmodel/``): the same call again reloads the data and resumes the
  fit where it stopped (a CPU fit of GRU-256 takes an hour or more).
  ``members`` > 1 fits that many together (``fit_ensemble``).
  ``velocity_frame``: the frame of a free base's horizontal velocities in
  the data (``envs.make``'s), so of the model and its policies.

  Returns:
    (the SelfModel or EnsembleModel, a JSON record: tuple counts, seconds,
    fit summary, the training split: the dataset starts' states).
  """
  from zsl_jax import data as data_lib
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig, fit, fit_ensemble
  if tiny:
    train_rows, val_rows = TINY['rows'] - 1, 1
    steps = tuples // TINY['rows']
  else:
    train_rows, val_rows, steps = data_layout(tuples)
  data_path = work_dir and os.path.join(work_dir, 'data.npz')
  t0 = time.perf_counter()
  if data_path and os.path.exists(data_path):
    # Reloaded: the collect's cost is the first call's, kept in the file.
    ds = data_lib.load(data_path, robot=robot)
    kept = ds.velocity_frame
    if kept != velocity_frame:
      # A --work-dir of another command: its data would fit another model.
      raise ValueError(f'{data_path} holds {kept}-frame data, not '
                       f'{velocity_frame}: use another --work-dir')
    collect_s = float(ds.meta['collect_wall_s'])
  else:
    ds = data_lib.collect(robot, (train_rows + val_rows) * steps,
                          num_envs=train_rows + val_rows, seed=seed,
                          velocity_frame=velocity_frame)
    collect_s = time.perf_counter() - t0  # with the env's build and compile
    if data_path:
      os.makedirs(work_dir, exist_ok=True)
      dataclasses.replace(ds, meta=dict(ds.meta, collect_wall_s=collect_s)
                          ).save(data_path)
  train, val = ds.split(num_val_envs=val_rows, seed=seed)
  if tiny:
    model_cfg = SelfModelConfig(hidden_size=TINY['hidden'],
                                decoder_layers=(TINY['hidden'],))
    fit_cfg = tiny_fit_config(seed)
  else:
    model_cfg = SelfModelConfig()
    fit_cfg = FitConfig(seed=seed)
  if fit_epochs:
    fit_cfg = dataclasses.replace(fit_cfg, max_epochs=fit_epochs)
  fit_cfg = dataclasses.replace(
      fit_cfg, seq_len=pick_seq_len(train, val, fit_cfg.seq_len))
  t0 = time.perf_counter()
  ckpt = work_dir and os.path.join(work_dir, 'selfmodel')
  if members > 1:
    model, hist = fit_ensemble(train, val, model_cfg, fit_cfg,
                               num_members=members, out_dir=ckpt,
                               progress_fn=fit_progress)
  else:
    model, hist = fit(train, val, model_cfg, fit_cfg, out_dir=ckpt,
                      progress_fn=fit_progress)
  # A resumed fit's seconds are this process's part only.
  fit_s = time.perf_counter() - t0
  # An ensemble's best epoch and validation loss are per member: the
  # record keeps the lists and their mean.
  best_val = np.asarray(hist['best_val'], float)
  record = {
      'train_tuples': int(train.num_tuples), 'val_tuples': int(val.num_tuples),
      # Every real tuple the method consumed: the factor's denominator.
      'real_tuples': int(ds.num_tuples), 'episodes': int(ds.num_episodes),
      'rows': int(ds.num_envs), 'steps_per_row': int(ds.steps_per_env),
      'collect_s': collect_s, 'fit_s': fit_s,
      'fit_epochs': len(hist['seconds']),
      'best_epoch': np.asarray(hist['best_epoch']).tolist(),
      'best_val': finite(best_val.mean()), 'stop_reason': hist['stop_reason'],
      'fit_resumed_from': hist.get('resumed_from'), 'members': int(members),
      'velocity_frame': velocity_frame,
      'model_config': model.config.to_dict(), 'fit_config': fit_cfg.to_dict()}
  if members > 1:
    record['best_val_members'] = [finite(v) for v in best_val]
  return model, record, train


def model_ppo_config(robot: str, seed: int, tiny: bool,
                     overrides: tuple[str, ...] | list[str] = ()):
  """PPO in the model: ``ppo_config(robot)`` (or the tiny preset), with a
  variant's ``KEY=VALUE`` overrides."""
  from zsl_jax.policy import config as cfg
  if tiny:
    c = cfg.tiny(seed=seed, num_evals=TINY['num_evals'])
  else:
    c = cfg.ppo_config(robot, seed=seed)
  c = c.replace(**cfg.parse_overrides(list(overrides)))
  c.validate()
  return c


def baseline_ppo_config(robot: str, seed: int, tiny: bool,
                        real_steps: int | None):
  from zsl_jax.policy import config as cfg
  if tiny:
    c = cfg.tiny(seed=seed, num_evals=TINY['num_evals'])
    return c.replace(num_timesteps=real_steps or TINY['real_steps'])
  return cfg.ppo_config(robot, seed=seed, **BASELINE_PPO,
                        num_timesteps=real_steps or 1_000_000)


def curve(history: list[dict[str, float]]) -> dict[str, list]:
  """The learning curve of a ``train_policy`` history (env steps, return)."""
  return {'steps': [int(r['step']) for r in history],
          'return': [finite(r.get('eval/episode_reward')) for r in history],
          'return_std': [finite(r.get('eval/episode_reward_std'))
                         for r in history],
          'wall_s': [float(r['wall_s']) for r in history]}


class ReachedTarget(Exception):
  """Raised from a progress callback to stop brax PPO early."""


def train_until(env, config, target: float | None,
                progress_fn: Callable[[int, dict], None] | None = None
                ) -> tuple[list[dict[str, float]], bool, float]:
  """PPO in ``env``, stopped at the first evaluation whose return >= target.

  Args:
    progress_fn: also called ``(step, row)`` at every evaluation.

  Returns:
    (history rows, whether the target was reached, wall seconds).
  """
  from zsl_jax.policy.train import train_policy
  rows: list[dict[str, float]] = []

  def progress(step, row):
    rows.append(row)
    if progress_fn is not None:
      progress_fn(step, row)
    ret = row.get('eval/episode_reward')
    if target is not None and step > 0 and ret is not None and ret >= target:
      raise ReachedTarget

  t0 = time.perf_counter()
  reached = False
  try:
    train_policy(env, config, progress_fn=progress)
  except ReachedTarget:
    reached = True
  return rows, reached, time.perf_counter() - t0


def ppo_progress(where: str) -> Callable[[int, dict[str, Any]], None]:
  """A ``progress_fn`` printing one stderr line per PPO evaluation.

  Args:
    where: what PPO runs in, for the line ("in the model").
  """
  def show(step: int, row: dict[str, Any]) -> None:
    ret = row.get('eval/episode_reward')
    print(f'PPO {where}, step {int(step):,}: return '
          f'{ret if ret is not None else float("nan"):.4g} '
          f'({row.get("wall_s", float("nan")):.0f} s)', file=sys.stderr,
          flush=True)
  return show


def run_model_config(robot: str, task: str, tuples: int, seed: int,
                     tiny: bool = False, episodes: int | None = None,
                     fit_epochs: int | None = None,
                     work_dir: str | None = None,
                     variant: Variant = Variant(),
                     velocity_frame: str = 'world') -> dict[str, Any]:
  """collect -> fit -> PPO in the model -> MJX return; a JSON record.

  ``work_dir``: see :func:`fit_model` (a cut-off run resumes its fit).
  ``variant``: the ensemble, ModelEnv options and PPO overrides to use.
  ``velocity_frame``: the data's (see :func:`fit_model`); the model env and
  the MJX check read it from the model's and the policy's sensor names.
  """
  from zsl_jax.policy.evaluate import evaluate, json_summary
  from zsl_jax.policy.model_env import ModelEnv
  from zsl_jax.policy.train import train_policy
  model, rec, train = fit_model(robot, tuples, seed, tiny, fit_epochs,
                                work_dir, members=variant.members,
                                velocity_frame=velocity_frame)
  ppo = model_ppo_config(robot, seed, tiny, variant.ppo_overrides)
  options = dict(variant.env_options)
  env = ModelEnv(model, robot, task, dataset=train, **options)
  t0 = time.perf_counter()
  artifact, hist = train_policy(env, ppo,
                                progress_fn=ppo_progress('in the model'))
  ppo_s = time.perf_counter() - t0
  episodes = episodes or (TINY['episodes'] if tiny else ppo.num_eval_envs)
  # The baseline's episodes (the robot's PPO length), whatever length the
  # variant trained in the model with: the factor compares returns.
  length = (TINY['episode_length'] if tiny else
            model_ppo_config(robot, seed, tiny).episode_length)
  t0 = time.perf_counter()
  # The model's forecast with the member choice PPO trained under (the
  # penalty and halts shape the training, not the prediction).
  res = json_summary(evaluate(
      artifact, robot, task, episodes=episodes, seed=seed,
      episode_length=length, self_model=model, model_env_options={
          k: v for k, v in options.items() if k == 'member'}))
  eval_s = time.perf_counter() - t0
  rec.update(
      kind='model', robot=robot, task=task, tuples=int(tuples),
      seed=int(seed), tiny=bool(tiny), ppo_s=ppo_s, eval_s=eval_s,
      **variant.to_json(),
      model_steps=int(hist[-1]['step']) if hist else 0,
      mjx_return=res['policy']['return_mean'],
      mjx_return_std=res['policy']['return_std'],
      random_return=res['random']['return_mean'],
      model_predicted_return=res['model']['return_mean'],
      eval_episodes=int(episodes), eval_episode_length=int(length),
      model_curve=curve(hist), eval=res, ppo_config=ppo.to_json())
  return rec


def early_config(ppo, early_steps: int):
  """``ppo`` cut to ``early_steps``, evaluated after every PPO update."""
  per_update = ppo.steps_per_epoch()
  updates = max(1, early_steps // per_update)
  return ppo.replace(num_timesteps=updates * per_update, num_evals=updates + 1)


def run_baseline(robot: str, task: str, seed: int, tiny: bool = False,
                 real_steps: int | None = None,
                 early_steps: int | None = None,
                 velocity_frame: str = 'world') -> dict[str, Any]:
  """PPO on the real MJX env; its learning curve in real steps.

  The long run evaluates every ``real_steps / 40`` steps (26,624 at 1M),
  coarser than where model-trained policies' returns are met (session 7:
  hopper's baseline scored 194 at its first evaluation). So a second, short
  run of the same settings and seed, ``early_steps`` long, is evaluated
  after every PPO update (2,048 real steps) and recorded as
  ``early_curve``; ``summarize.py`` reads the curve from it up to its end
  and from the long run beyond. Both runs' real steps are the baseline's;
  neither is the model-trained run's. ``velocity_frame`` is the env's (the
  walk rewards ``vel_fwd`` in the heading frame): the model-trained runs it
  is compared with must share it.
  """
  from zsl_jax import envs
  ppo = baseline_ppo_config(robot, seed, tiny, real_steps)
  env = envs.make(robot, task=task, velocity_frame=velocity_frame)
  rows, _, wall = train_until(env, ppo, None,
                              ppo_progress('on MJX (baseline)'))
  result = {'kind': 'baseline', 'robot': robot, 'task': task,
            'seed': int(seed), 'tiny': bool(tiny), 'wall_s': wall,
            'velocity_frame': velocity_frame,
            'real_steps': int(rows[-1]['step']) if rows else 0,
            'eval_episodes': ppo.num_eval_envs,
            'eval_episode_length': ppo.episode_length,
            'curve': curve(rows), 'ppo_config': ppo.to_json()}
  if early_steps:
    result.update(run_early(env, ppo, early_steps))
  return result


def run_early(env, ppo, early_steps: int) -> dict[str, Any]:
  """The baseline's short run: ``early_curve`` and its wall time."""
  early = early_config(ppo, early_steps)
  rows, _, wall = train_until(env, early, None,
                              ppo_progress('on MJX (early run)'))
  # The early run may come from another call (or machine) than the long one.
  return {'early_curve': curve(rows), 'early_wall_s': wall,
          'early_ppo_config': early.to_json(),
          **{f'early_{k}': v for k, v in where_run().items()}}


def add_early_curve(result: dict[str, Any], early_steps: int
                    ) -> dict[str, Any]:
  """A baseline file written before the early run, given only that run.

  The long run's settings come from the file, so the two match.
  """
  from zsl_jax import envs
  from zsl_jax.policy.config import PPOConfig
  env = envs.make(result['robot'], task=result['task'],
                  velocity_frame=result.get('velocity_frame', 'world'))
  return dict(result, **run_early(
      env, PPOConfig.from_json(result['ppo_config']), early_steps))


def out_path(out_dir: str, kind: str, robot: str, task: str, seed: int,
             tuples: int | None = None, variant: str = '',
             velocity_frame: str = 'world') -> str:
  """The result file of a configuration; the world frame's names carry no
  frame (they are the files of every run before the option existed)."""
  where = f'{robot}_{task}' + ('' if velocity_frame == 'world'
                               else f'_{velocity_frame}')
  if kind == 'baseline':
    name = f'baseline_{where}_s{seed}.json'
  else:
    name = (f'model_{where}_n{tuples}_s{seed}'
            f'{"_" + variant if variant else ""}.json')
  return os.path.join(out_dir, name)


def add_variant_args(p: argparse.ArgumentParser, ppo_help: str = (
    'override a PPOConfig field of the PPO in the model (e.g. '
    'episode_length=20); repeatable')) -> None:
  """The flags of a model-trained run's :class:`Variant` (``ppo_help``:
  ``--ppo``'s help, for a script whose ``--ppo`` reaches further)."""
  from zsl_jax.policy.cli import add_model_env_args
  g = p.add_argument_group('variants of the model-trained run (issue 7)')
  g.add_argument('--members', type=int, default=1,
                 help='fit K self-models together (an ensemble); the '
                 'options that read their disagreement need K >= 2')
  g.add_argument('--ppo', action='append', default=[], metavar='KEY=VALUE',
                 help=ppo_help)
  g.add_argument('--label', default=None,
                 help='the variant\'s name in its file name and the table '
                 '(default: built from the options set)')
  add_model_env_args(p)


def variant_of(p: argparse.ArgumentParser, args) -> Variant:
  """The :class:`Variant` the flags of ``add_variant_args`` set; a parser
  error for a combination that cannot run."""
  from zsl_jax.policy import config as cfg
  from zsl_jax.policy.cli import check_ensemble_options, model_env_options
  options = model_env_options(args)
  try:
    if args.members < 1:
      raise ValueError('--members must be at least 1')
    check_ensemble_options(options, args.members)
    cfg.parse_overrides(args.ppo)
  except ValueError as e:
    p.error(str(e))
  label = args.label if args.label is not None else variant_label(
      args.members, options, args.ppo)
  if label and not re.fullmatch(r'[A-Za-z0-9._-]+', label):
    p.error(f'--label {label!r}: letters, digits, ".", "_" and "-" only')
  v = Variant(members=args.members, env_options=tuple(options.items()),
              ppo_overrides=tuple(args.ppo), label=label)
  if not label and v != Variant():
    # Its file would be the paper's method's, and a sweep would skip it.
    p.error('--label "": a variant needs a name')
  return v


def frame_of(p: argparse.ArgumentParser, args) -> str:
  """The frame ``zsl collect``'s ``--velocity-frame`` names ('world' when
  unset); a parser error for a robot that has no such frame (a planar base
  has no heading)."""
  from zsl_jax import envs
  frame = args.velocity_frame or 'world'
  if frame != 'world':
    try:
      envs.get_robot(args.robot).replace(velocity_frame=frame)
    except ValueError as e:
      p.error(f'--velocity-frame {frame}: {e}')
  return frame


def parse(argv=None) -> argparse.Namespace:
  from zsl_jax.data_cli import add_velocity_frame_arg
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='hopper')
  p.add_argument('--task', default='walk')
  p.add_argument('--tuples', type=int, default=None,
                 help=f'random training tuples, one of {SIZES} (default '
                 f'{SIZES[0]}; any size with --tiny)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--baseline', action='store_true',
                 help='PPO on the real env: the learning curve')
  p.add_argument('--real-steps', type=int, default=None,
                 help='baseline length in real steps (default 1,000,000)')
  p.add_argument('--early-steps', type=int, default=None,
                 help='baseline: a second run this long, evaluated after '
                 'every PPO update, for the curve\'s start (default 102,400; '
                 '0: none; --tiny: none)')
  p.add_argument('--episodes', type=int, default=None,
                 help='MJX evaluation episodes of the model-trained policy')
  p.add_argument('--fit-epochs', type=int, default=None,
                 help='cap the self-model fit at this many epochs (default: '
                 'FitConfig.max_epochs with early stopping)')
  p.add_argument('--out-dir', default='runs/data_efficiency')
  p.add_argument('--work-dir', default=None,
                 help='model runs: where the data and the fit\'s checkpoints '
                 'are kept, so the same command resumes a cut-off fit '
                 '(default: OUT_DIR/work/<the result file\'s name>; removed '
                 'once the result is written)')
  p.add_argument('--force', action='store_true', help='redo an existing file')
  p.add_argument('--tiny', action='store_true', help='CPU smoke sizes')
  add_velocity_frame_arg(p)  # both kinds of run
  add_variant_args(p)
  args = p.parse_args(argv)
  args.velocity_frame = frame_of(p, args)
  args.variant = variant_of(p, args)
  if args.baseline and args.variant != Variant():
    p.error('the variant flags (--members, ModelEnv\'s options, --ppo, '
            '--label) are for model-trained runs, not --baseline')
  if args.early_steps is None:
    args.early_steps = 0 if args.tiny else EARLY_STEPS
  if args.tuples is None:
    args.tuples = TINY['tuples'] if args.tiny else SIZES[0]
  if not (args.tiny or args.baseline) and args.tuples not in SIZES:
    p.error(f'--tuples must be one of {SIZES} (or use --tiny)')
  return args


def use_compilation_cache() -> None:
  """jax's persistent cache, unless the caller (e.g. the tests) set one.

  A sweep of configurations compiles the same collect, evaluation and
  real-env PPO programs again in every process; the cache keeps them.
  """
  if not jax.config.jax_compilation_cache_dir:
    from zsl_jax.policy.train import enable_compilation_cache
    enable_compilation_cache()


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  use_compilation_cache()
  kind = 'baseline' if args.baseline else 'model'
  path = out_path(args.out_dir, kind, args.robot, args.task, args.seed,
                  args.tuples, args.variant.label, args.velocity_frame)
  if os.path.exists(path) and not args.force:
    with open(path) as f:
      result = json.load(f)
    if bool(result.get('tiny')) != bool(args.tiny):
      # A dry run's file would stand in for a real configuration (or the
      # reverse) and the sweep would skip it.
      kinds = ('full-size', '--tiny')
      raise SystemExit(
          f'{path} holds a {kinds[bool(result.get("tiny"))]} result and this '
          f'is a {kinds[bool(args.tiny)]} command: use another --out-dir '
          '(or --force to overwrite it)')
    if args.baseline and args.early_steps and 'early_curve' not in result:
      # Written before the early run existed: add it, keep the long run.
      print(f'{path} exists without the early curve: adding it',
            file=sys.stderr)
      result = add_early_curve(result, args.early_steps)
      write_json(path, result)
      result['path'] = path
      return result
    print(f'{path} exists: skipped', file=sys.stderr)
    result['skipped'] = True
    return result
  t0 = time.perf_counter()
  from zsl_jax import data as data_lib
  if args.baseline:
    # The long run is written before the early run starts: a call cut off
    # during the early run keeps it, and the same command then adds only
    # the early run (the branch above).
    result = run_baseline(args.robot, args.task, args.seed, args.tiny,
                          args.real_steps, early_steps=0,
                          velocity_frame=args.velocity_frame)
  else:
    work = args.work_dir or os.path.join(
        args.out_dir, 'work', os.path.basename(path)[:-len('.json')])
    result = run_model_config(args.robot, args.task, args.tuples, args.seed,
                              args.tiny, args.episodes, args.fit_epochs,
                              work_dir=work, variant=args.variant,
                              velocity_frame=args.velocity_frame)
  result.update(total_s=time.perf_counter() - t0, **where_run(),
                versions=data_lib.versions())
  write_json(path, result)
  if not args.baseline and not args.work_dir:
    # The result is written: its scratch data and checkpoints go (a
    # --work-dir the user named is theirs to keep).
    import shutil
    shutil.rmtree(work, ignore_errors=True)
    try:
      os.rmdir(os.path.dirname(work))
    except OSError:
      pass  # other runs' work is still there
  if args.baseline and args.early_steps:
    result = add_early_curve(result, args.early_steps)
    result['total_s'] = time.perf_counter() - t0
    write_json(path, result)
  result['path'] = path
  if args.baseline:
    c = result['curve']
    print(f'baseline {args.robot}/{args.task} seed {args.seed}: '
          f'{result["real_steps"]:,} real steps in {result["wall_s"]:.0f} s')
    print(f'{"real steps":>12}{"MJX return":>12}')
    for s, r in zip(c['steps'], c['return']):
      print(f'{s:>12,}{r if r is not None else float("nan"):>12.4g}')
    if 'early_curve' in result:
      e = result['early_curve']
      print(f'early run: {len(e["steps"])} evaluations to {e["steps"][-1]:,} '
            f'real steps in {result["early_wall_s"]:.0f} s; best return '
            f'{max(r for r in e["return"] if r is not None):.4g}')
  else:
    print(f'| robot | tuples | seed | real tuples | MJX return | random | '
          f'model predicted | collect s | fit s | PPO s |\n|---|---:|---:|'
          f'---:|---:|---:|---:|---:|---:|---:|\n| {args.robot} | '
          f'{args.tuples:,} | {args.seed} | {result["real_tuples"]:,} | '
          f'{result["mjx_return"]:.4g} | {result["random_return"]:.4g} | '
          f'{result["model_predicted_return"]:.4g} | '
          f'{result["collect_s"]:.1f} | {result["fit_s"]:.1f} | '
          f'{result["ppo_s"]:.1f} |')
  print(f'-> {path}')
  return result


if __name__ == '__main__':
  main()
