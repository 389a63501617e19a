"""Chapter 3's experiments: the distributed consensus-based controller driving five robots along a
path, with and without the spring-chain hose (thesis §3.4, Tables 3.1 and 3.2).

The names the notebook uses, from the modules that hold them:

- :mod:`hosekit.ch3.settings`: the thesis's tables (reference values), :class:`ControlParams`
  (every value the thesis leaves unstated, with its unit and origin), :class:`ExperimentConfig`,
  the hose laws compared (:data:`MODELS`: eq. 3.3 as printed, ``literal``, the primary one; the
  other reading of the force bound, ``net``; and two variants that are not the printed model,
  ``one_sided``: the hose never tows, ``load_only``: it only loads drives) and the run sizes;
- :mod:`hosekit.ch3.loop`: the closed loop of Fig. 3.4 (one numba kernel), one run
  (:func:`run_experiment`) and a run paired with its ``Ks = 0`` twin (:func:`hose_effect`);
- :mod:`hosekit.ch3.jobs`: Experiments A and B for each model on common seeds
  (:func:`run_models`) and the sweep job of the sensitivity studies and heat maps
  (:func:`growth_job` on a :class:`GrowthRun`, with :func:`growth_configs`,
  :func:`run_growth_sweep`);
- :mod:`hosekit.ch3.tables`: the chapter's tables and replication rows (:func:`effect_summary`,
  :func:`growth_summary`, :func:`replication_rows`), and :func:`thesis_consistency`, which checks
  the thesis's tables against themselves.
"""

from hosekit.ch3.jobs import (
    GrowthRun,
    growth_configs,
    growth_job,
    growth_measures,
    run_growth_sweep,
    run_models,
    sensitivity_sweeps,
)
from hosekit.ch3.loop import (
    ExperimentResult,
    HoseEffect,
    LoopParams,
    LoopRecord,
    Trace,
    hose_effect,
    run_experiment,
    seed_streams,
)
from hosekit.ch3.settings import (
    EXPERIMENT_WEAK_ROBOT,
    MODELS,
    PROFILE_SIZES,
    REPLICATION_ITEMS,
    STARTS,
    THESIS_GROWTH_PERCENT,
    THESIS_TABLE_3_1,
    THESIS_TABLE_3_2,
    THESIS_TABLES,
    ControlParams,
    ExperimentConfig,
    HoseLaw,
    model_params,
    profile_sizes,
    weak_robot_config,
)
from hosekit.ch3.tables import (
    GROWTH_MEASURES,
    closest_model,
    closest_to_thesis,
    effect_measures,
    effect_summary,
    growth_summary,
    increase_table,
    model_tables,
    parameter_table,
    performance_table,
    replication_rows,
    table_layout,
    thesis_consistency,
    thesis_measures,
)

__all__ = ["EXPERIMENT_WEAK_ROBOT", "GROWTH_MEASURES", "MODELS", "PROFILE_SIZES",
           "REPLICATION_ITEMS", "STARTS", "THESIS_GROWTH_PERCENT", "THESIS_TABLES",
           "THESIS_TABLE_3_1", "THESIS_TABLE_3_2", "ControlParams", "ExperimentConfig",
           "ExperimentResult", "GrowthRun", "HoseEffect", "HoseLaw", "LoopParams", "LoopRecord",
           "Trace", "closest_model", "closest_to_thesis", "effect_measures", "effect_summary",
           "growth_configs", "growth_job", "growth_measures", "growth_summary", "hose_effect",
           "increase_table", "model_tables", "model_params", "parameter_table",
           "performance_table", "profile_sizes", "replication_rows", "run_experiment",
           "run_growth_sweep", "run_models", "seed_streams", "sensitivity_sweeps", "table_layout",
           "thesis_consistency", "thesis_measures", "weak_robot_config"]
