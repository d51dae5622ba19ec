"""Closed forms of the linearized models: the one-mass quarter-car (Eq. 27-34, :mod:`.one_mass`) and the
two-mass quarter-car with a wheel and a tyre spring (:mod:`.two_mass`). Pure functions of numpy arrays."""
