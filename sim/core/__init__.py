"""The foundation every layer of :mod:`sim` stands on; it imports nothing above it.

- :mod:`~sim.core.model`, :mod:`~sim.core.manifest`: a generated model folder, checked and loaded;
- :mod:`~sim.core.linearisation`: A and B at an operating point;
- :mod:`~sim.core.scenarios`: the cases a study runs (references and start states);
- :mod:`~sim.core.metrics`: the measures of a run (the reference definitions);
- :mod:`~sim.core.checks`: validation helpers of settings;
- :mod:`~sim.core.outputs`, :mod:`~sim.core.user_cache`: atomic files, the per-user cache.
"""
