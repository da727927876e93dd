"""Controllers that need no training. Each maps ``Measurements`` to inputs ``[a, beta]``
(W, F, 2)."""
