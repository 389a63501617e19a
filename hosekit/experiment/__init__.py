"""The experiment core below the chapters: what the learning experiments of chapters 5 and 6
share.

- :mod:`hosekit.experiment.protocol`: run settings (:class:`LearningRun`: a task, a hose, an
  algorithm, a training length), greedy testing (:func:`greedy_outcomes`, thesis §5.3), one
  recorded episode (:func:`greedy_episode`), a sweep's results as a table and their summary
  over seeds (:func:`hosekit.stats.summarise`), and the checks every learning notebook's
  parameters pass;
- :mod:`hosekit.experiment.planner`: the task's ceiling, a search of the action sequences
  through the simulator (thesis §5.3, §5.6);
- :mod:`hosekit.experiment.tabular_ceiling`: an estimate of the best success a tabular policy
  can have, from an empirical process over X;
- :mod:`hosekit.experiment.pricing`: what a learning run or a ceiling search costs, priced by
  timed probes (for ``python -m hosekit.run --estimate``; each chapter's plan lists its runs).
"""

from hosekit.experiment.protocol import (
    ALGORITHM_LABELS,
    OUTCOMES,
    RATES,
    LearningRun,
    check_common_parameters,
    greedy_episode,
    greedy_outcomes,
    notebook_base,
    results_frame,
    summarise,
    tag_rows,
    train_within,
    validation_seeds,
)

__all__ = ["ALGORITHM_LABELS", "OUTCOMES", "RATES", "LearningRun", "check_common_parameters",
           "greedy_episode", "greedy_outcomes", "notebook_base", "results_frame", "summarise",
           "tag_rows", "train_within", "validation_seeds"]
