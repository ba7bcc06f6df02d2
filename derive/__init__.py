"""Symbolic derivation of planar serial arms (the only package that imports SymPy).

Data flows one way: ``derive`` (SymPy) writes ``generated/<model>/`` (CasADi files,
C source, manifest); ``sim`` loads those files and never imports SymPy.
"""
