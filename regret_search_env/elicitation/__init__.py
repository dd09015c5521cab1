"""Layer 5, elicitation: measure a person's regret model with a questionnaire.

:mod:`~regret_search_env.elicitation.questionnaire` asks sure-versus-risky choices
(resumable), fits them (:func:`regret_search_env.decision.fit.fit`) and writes a profile
that ``--regret-profile`` reads (``regret-search elicit``).
"""
