"""Code generation: the symbolic models of :mod:`derive.planar` and :mod:`derive.chain` as
CasADi Functions, one C source and a manifest in a generated model folder.

The only sub-package of :mod:`derive` that imports CasADi.

============  ======================================================================
module        what it holds
============  ======================================================================
to_casadi     SymPy -> CasADi SX translation, one SX node per distinct SymPy node
linear_solve  one LDL^T factorisation of M for f, A and B (URDF chains)
artifacts     the generated folder: ``tapes.npz``, ``.casadi`` files, C source,
              ``manifest.json`` (with :func:`~derive.codegen.artifacts.source_sha256`),
              atomic swap
planar        CasADi Functions and manifest of the planar arms (``--links``)
chain         CasADi Functions and manifest of a URDF chain (``--urdf``)
batch         several planar models in one command (``--committed``, ``make derive``):
              shared SymPy work, one worker process per core
forked        CasADi Functions built in a forked process and sent back as tapes
              (``--urdf``'s regressor)
============  ======================================================================
"""
