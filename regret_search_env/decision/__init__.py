"""Layer 1: decision theory. Pure, vectorised numpy functions and the models built on them.

* :func:`regret_q` and :func:`probability_weight`: the Q and w functions of regret theory;
* :class:`RegretModel` (with :meth:`RegretModel.preset`) and :class:`ExpectedValueModel`:
  the net advantage ``e(n)`` of asking the human at line position ``n``, both in the
  separable form of :class:`SeparableModel` (:func:`combine_terms`);
  :class:`DecisionCostEVModel`, expected value deciding with a wrong-detection cost of its
  own (the charged cost unchanged);
* :func:`fit` and :class:`FitResult`: maximum-likelihood fits of either model to choices;
* human-cost schedules ``c_H(n)``: :class:`LinearHumanCost`, :class:`TabularHumanCost` and
  :func:`as_human_cost`.

This layer imports nothing from the rest of the package.
"""

from regret_search_env.decision.decision_cost import DecisionCostEVModel
from regret_search_env.decision.fit import FitResult, fit
from regret_search_env.decision.functions import (
    ALPHA_MAX,
    D_CAP,
    SINH_ARGUMENT_CAP,
    probability_weight,
    regret_q,
)
from regret_search_env.decision.models import (
    COMBINE_RULES,
    COMBINE_SHIFTED,
    COMBINE_WEIGHTED,
    DecisionModel,
    ExpectedValueModel,
    RegretModel,
    SeparableModel,
    combine_terms,
)
from regret_search_env.decision.presets import DEFAULT_PRESET, PRESETS
from regret_search_env.decision.schedules import (
    CallableHumanCost,
    HumanCostLike,
    HumanCostSchedule,
    LinearHumanCost,
    TabularHumanCost,
    as_human_cost,
)

__all__ = [
    "ALPHA_MAX",
    "COMBINE_RULES",
    "COMBINE_SHIFTED",
    "COMBINE_WEIGHTED",
    "DEFAULT_PRESET",
    "D_CAP",
    "PRESETS",
    "SINH_ARGUMENT_CAP",
    "CallableHumanCost",
    "DecisionCostEVModel",
    "DecisionModel",
    "ExpectedValueModel",
    "FitResult",
    "HumanCostLike",
    "HumanCostSchedule",
    "LinearHumanCost",
    "RegretModel",
    "SeparableModel",
    "TabularHumanCost",
    "as_human_cost",
    "combine_terms",
    "fit",
    "probability_weight",
    "regret_q",
]
