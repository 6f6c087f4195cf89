"""Stage 8: what happens to a plan — the whole ``zap plan`` flow, re-validation, the GIF of
the sequence, and one benchmark case per call. This layer may read meshes (the GIF,
the ``asap-heur`` geometry summary); the planner below it never does. See docs/planner.md.

Modules: ``flow`` (observe -> parse -> plan -> re-validate -> write), ``revalidate``,
``gif``, ``geometry`` (GeometrySummary for asap-heur), ``cases`` (``run_case``).
"""
