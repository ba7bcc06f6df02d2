"""The URDF serial-chain pipeline: any serial chain of a URDF, from XML to equations of motion.

Symbolic only (SymPy and NumPy; no CasADi): :mod:`derive.codegen.chain` turns it into a
model folder.

============  ========================================================================
module        what it holds
============  ========================================================================
urdf          URDF (XML, standard library) -> links and joints
frames        rigid transforms, rpy, merging inertias (floating point)
extract       the serial chain base -> tip; fixed and locked joints merged into bodies
arm           symbols and runtime parameters of a URDF chain
tape          a straight-line SymPy program: common subexpressions named as formed
kinematics    world-frame kinematics, velocities, Jacobians and their rates
newton_euler  recursive Newton-Euler inverse dynamics in SymPy
dynamics      M and C from the Jacobians, V and G by Newton-Euler, friction, energy
============  ========================================================================
"""
