"""The planar Lagrange pipeline: the paper's 2-link arm and planar arms of n uniform rods.

Symbolic only (SymPy; no CasADi): :mod:`derive.codegen.planar` turns it into a model folder.

==================  ==================================================================
module              what it holds
==================  ==================================================================
arm                 symbols of an n-link planar arm, the parameter vector ``p``, its
                    defaults and where ``q1 = 0`` points (:class:`~derive.planar.arm.Parameter`
                    is also the URDF chains' parameter record)
kinematics          absolute link angles and the joint points an animation draws
lagrange            kinetic and potential energy; M, C, V, G by Euler-Lagrange
jacobians           the exact partials that A and B are assembled from
hand_linearisation  Appendix II exactly as printed, and its consistent correction
paper_model         Appendix I exactly as printed (for the equality test)
urdf                the planar arm written as a URDF (``models/paper_arm2.urdf``; each
                    planar model folder's ``source.urdf``)
regressor           ``tau = Y pi`` in the URDF chain's standard parameters, from the
                    Lagrangian (identification)
==================  ==================================================================
"""
