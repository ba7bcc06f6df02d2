"""Symbolic derivation of serial arms (the only package that imports SymPy): planar arms of
uniform rods (``python -m derive --links N``) and any serial chain of a URDF
(``python -m derive --urdf FILE``).

Data flows one way: ``derive`` (SymPy) writes ``generated/<model>/`` (CasADi files,
C source, manifest); ``sim`` loads those files and never imports SymPy. ``derive`` never
imports ``sim``; what both need (output folders, the command wrapper) is :mod:`armctl.base`.

==========  ==========================================================================
module      what it holds
==========  ==========================================================================
planar      the planar Lagrange pipeline: the paper's 2-link arm and n-link planar arms
chain       the URDF serial-chain pipeline: URDF, chain, Newton-Euler, dynamics
codegen     CasADi Functions, C source and manifest of either; the generated folder
__main__    the command line, ``python -m derive``
==========  ==========================================================================
"""
