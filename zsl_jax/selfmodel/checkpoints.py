"""Orbax checkpoints: the trained model, and the state of a fit to resume.

A fit's ``out_dir`` holds::

  out_dir/train/<epoch>/   CheckpointManager steps: params, optimizer state,
                           best params, normaliser, linear baseline, rng and
                           a JSON record (configs, epoch, step, early-stop
                           state, history, dataset fingerprints)
  out_dir/selfmodel/       the final model (best params, or the last
                           epoch's: FitConfig.keep), by save_model

``load_model(out_dir)`` reads ``selfmodel/`` and, if a fit was interrupted
before writing it, the latest training checkpoint's best params (or last,
as its ``FitConfig.keep`` says). An
ensemble (``fit_ensemble``) is one checkpoint of the same layout, its
params stacked on a leading member axis; ``load_model`` returns a
``SelfModel`` or an ``EnsembleModel``, whichever the folder holds.
"""

from __future__ import annotations

import os
from typing import Any

import jax
import jax.numpy as jnp
import orbax.checkpoint as ocp

MODEL_DIR = 'selfmodel'
TRAIN_DIR = 'train'
FORMAT = 'zsl_jax.selfmodel/1'
ENSEMBLE_FORMAT = 'zsl_jax.selfmodel.ensemble/1'


def _abs(path: str) -> str:
  return os.path.abspath(os.path.expanduser(path))


def _is_ensemble(model) -> bool:
  from zsl_jax.selfmodel.ensemble import EnsembleModel
  return isinstance(model, EnsembleModel)


def save_model(path: str, model) -> str:
  """Writes ``model`` (a SelfModel or an EnsembleModel) to
  ``path/selfmodel``, replacing an older one."""
  folder = os.path.join(_abs(path), MODEL_DIR)
  os.makedirs(_abs(path), exist_ok=True)
  arrays = {'params': model.params, 'normalizer': model.normalizer}
  if model.linear is not None:
    arrays['linear'] = model.linear
  meta = {'format': FORMAT, 'config': model.config.to_dict(),
          'has_linear': model.linear is not None}
  if _is_ensemble(model):
    meta.update(format=ENSEMBLE_FORMAT, num_members=model.num_members)
  with ocp.Checkpointer(ocp.CompositeCheckpointHandler()) as ckptr:
    ckptr.save(folder, args=ocp.args.Composite(
        arrays=ocp.args.StandardSave(arrays), meta=ocp.args.JsonSave(meta)),
               force=True)
  return folder


def load_model(path: str):
  """Loads a model saved by :func:`save_model`, or by a fit in ``path``.

  Returns:
    A ``SelfModel``, or an ``EnsembleModel`` where the folder holds one.
  """
  from zsl_jax.selfmodel.ensemble import EnsembleModel
  from zsl_jax.selfmodel.model import SelfModel, SelfModelConfig
  path = _abs(path)
  folder = os.path.join(path, MODEL_DIR)
  if os.path.basename(path) == MODEL_DIR and not os.path.isdir(folder):
    folder = path
  if not os.path.isdir(folder):
    if os.path.isdir(os.path.join(path, TRAIN_DIR)):
      return load_training_model(path)
    raise FileNotFoundError(f'no self-model at {path} (no {MODEL_DIR}/ or '
                            f'{TRAIN_DIR}/ folder)')
  with ocp.Checkpointer(ocp.CompositeCheckpointHandler()) as ckptr:
    meta = ckptr.restore(folder, args=ocp.args.Composite(
        meta=ocp.args.JsonRestore()))['meta']
    if meta.get('format') not in (FORMAT, ENSEMBLE_FORMAT):
      raise ValueError(f'{folder} is not a zsl_jax self-model (format '
                       f'{meta.get("format")!r})')
    config = SelfModelConfig.from_dict(meta['config'])
    ensemble = meta['format'] == ENSEMBLE_FORMAT
    if ensemble:
      template = EnsembleModel.create(config, jax.random.PRNGKey(0),
                                      num_members=int(meta['num_members']))
    else:
      template = SelfModel.create(config, jax.random.PRNGKey(0))
    arrays = {'params': template.params, 'normalizer': template.normalizer}
    if meta['has_linear']:
      d, a = config.state_size, config.action_size
      arrays['linear'] = jnp.zeros((d + a + 1, d), jnp.float32)
    out = ckptr.restore(folder, args=ocp.args.Composite(
        arrays=ocp.args.StandardRestore(arrays)))['arrays']
  cls = EnsembleModel if ensemble else SelfModel
  return cls(params=out['params'], normalizer=out['normalizer'],
             linear=out.get('linear'), config=config)


def manager(out_dir: str, max_to_keep: int = 2) -> ocp.CheckpointManager:
  """The CheckpointManager of a fit's training state (synchronous saves, so
  a checkpoint on disk is complete once ``save`` returns)."""
  return ocp.CheckpointManager(
      os.path.join(_abs(out_dir), TRAIN_DIR),
      options=ocp.CheckpointManagerOptions(
          max_to_keep=max_to_keep, create=True,
          enable_async_checkpointing=False))


def save_training(mngr: ocp.CheckpointManager, epoch: int,
                  state: dict[str, Any], record: dict[str, Any]) -> None:
  """Saves the training state after ``epoch`` epochs."""
  mngr.save(epoch, args=ocp.args.Composite(
      state=ocp.args.StandardSave(state), record=ocp.args.JsonSave(record)))
  mngr.wait_until_finished()


def read_record(mngr: ocp.CheckpointManager) -> tuple[int | None, dict | None]:
  """(latest epoch, its JSON record), or (None, None) if no checkpoint."""
  step = mngr.latest_step()
  if step is None:
    return None, None
  record = mngr.restore(step, args=ocp.args.Composite(
      record=ocp.args.JsonRestore()))['record']
  return step, record


def restore_training(mngr: ocp.CheckpointManager, step: int,
                     template: dict[str, Any]) -> dict[str, Any]:
  """The training state of a step, in the structure of ``template``."""
  return mngr.restore(step, args=ocp.args.Composite(
      state=ocp.args.StandardRestore(template)))['state']


def load_training_model(out_dir: str, params: str | None = None):
  """The model of a (perhaps interrupted) fit in ``out_dir`` (an
  ``EnsembleModel`` for an ensemble fit).

  Args:
    out_dir: the fit's folder.
    params: ``'best'``: each member's best epoch so far on the validation
      monitor; ``'last'``: the latest epoch's weights, every member alike;
      None (default): what the fit returns, the ``FitConfig.keep`` its
      latest checkpoint records (a resume that changed keep and trained no
      epoch wrote none: its ``selfmodel/`` folder has that model).
  """
  if params not in (None, 'best', 'last'):
    raise ValueError(f"params must be 'best' or 'last', got {params!r}")
  from zsl_jax.selfmodel.ensemble import EnsembleModel, ensemble_initial_state
  from zsl_jax.selfmodel.model import SelfModel, SelfModelConfig
  from zsl_jax.selfmodel.training import FitConfig, initial_state
  mngr = manager(out_dir)
  try:
    step, record = read_record(mngr)
    if step is None:
      raise FileNotFoundError(f'no checkpoint in {out_dir}/{TRAIN_DIR}')
    config = SelfModelConfig.from_dict(record['model_config'])
    fit_config = FitConfig.from_dict(record['fit_config'])
    params = params or fit_config.keep
    k = record.get('num_members')
    template = (ensemble_initial_state(config, fit_config, int(k)) if k
                else initial_state(config, fit_config))
    state = restore_training(mngr, step, template)
  finally:
    mngr.close()
  cls = EnsembleModel if k else SelfModel
  return cls(params=state['best_params' if params == 'best' else 'params'],
             normalizer=state['normalizer'],
             linear=state['linear'], config=config)
