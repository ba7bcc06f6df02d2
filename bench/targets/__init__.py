"""One module per target group of issue 14: :mod:`~bench.targets.kernel` (2, and the
measures of 1), :mod:`~bench.targets.whole_job` (1), :mod:`~bench.targets.lanes` (3),
:mod:`~bench.targets.consequences` (4), :mod:`~bench.targets.large_arms` (5), and
:mod:`~bench.targets.context` (the tools users compare with)."""
