"""Layer 5, elicitation: measure a person's regret model with a questionnaire.

:mod:`~regret_search_env.elicitation.questionnaire` asks sure-versus-risky choices
(:class:`Elicitation`, resumable), fits them (:func:`regret_search_env.decision.fit.fit`)
and builds a profile that ``--regret-profile`` reads;
:mod:`~regret_search_env.elicitation.session` is the terminal loop around it
(:func:`run_session`, ``regret-search elicit``).
"""

from regret_search_env.elicitation.questionnaire import (
    DEFAULT_BLOCKS,
    Block,
    Elicitation,
    Question,
    SimulatedRespondent,
    degeneracy,
)
from regret_search_env.elicitation.session import partial_path, run_session

__all__ = [
    "DEFAULT_BLOCKS",
    "Block",
    "Elicitation",
    "Question",
    "SimulatedRespondent",
    "degeneracy",
    "partial_path",
    "run_session",
]
