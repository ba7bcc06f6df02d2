"""Symbolic derivation of serial arms (the only package that imports SymPy): planar arms of
uniform rods (``python -m derive --links N``) and any serial chain of a URDF
(``python -m derive --urdf FILE``).

Data flows one way: ``derive`` (SymPy) writes ``generated/<model>/`` (CasADi files,
C source, manifest); ``sim`` loads those files and never imports SymPy.
"""
