"""The self-model: corrector and predictor GRUs with a shared decoder.

It learns a robot's sensor dynamics from random-action data and then stands
in for the robot (``zsl_jax.policy`` trains inside it)::

  from zsl_jax.selfmodel import SelfModel, SelfModelConfig, FitConfig, fit
  model, history = fit(train, val, SelfModelConfig(hidden_size=256),
                       FitConfig(max_epochs=50), out_dir='runs/ant/model')
  model = SelfModel.load('runs/ant/model')
  states = model.imagine(states0, actions)      # [B, T, D]

  # K members fitted together; load() returns whichever a folder holds.
  ens, history = fit_ensemble(train, val, num_members=5,
                              out_dir='runs/ant/ensemble')
  ens = load('runs/ant/ensemble')
  members = ens.imagine_members(states0, actions)   # [K, B, T, D]

  # The probability that the model's robot falls on a step (ModelEnv's
  # fall_head), fit on the frozen model's own open loops.
  head, record = fit_fall_head(ens, train, val)
"""

from zsl_jax.selfmodel.model import SelfModel, SelfModelConfig
from zsl_jax.selfmodel.normalizer import Normalizer
from zsl_jax.selfmodel.training import (FitConfig, epoch_line, fit,
                                        fit_outcome)
from zsl_jax.selfmodel.evaluation import evaluate
from zsl_jax.selfmodel.ensemble import (EnsembleModel, disagreement,
                                        disagreement_stats, fit_ensemble,
                                        load)
from zsl_jax.selfmodel.fall_head import (FallHead, FallHeadConfig,
                                         fit_fall_head)

__all__ = ['EnsembleModel', 'FallHead', 'FallHeadConfig', 'FitConfig',
           'Normalizer', 'SelfModel',
           'SelfModelConfig', 'disagreement', 'disagreement_stats',
           'epoch_line', 'evaluate', 'fit', 'fit_ensemble',
           'fit_fall_head', 'fit_outcome', 'load']
