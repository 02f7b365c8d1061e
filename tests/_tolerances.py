"""Tolerance budget of the test suite, stated once.

Loosen a tolerance only locally, with a comment saying why.
"""

#: Position tolerance of exact kinematic identities [m].
ATOL_POS = 1e-9
#: Angle tolerance of exact kinematic identities [rad].
ATOL_ANG = 1e-9
#: Relative tolerance of ODE solutions against references.
RTOL_ODE = 1e-6
