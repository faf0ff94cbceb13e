"""Exception types shared by every package of the toolkit (one class per kind of failure)."""


class ConvergenceError(RuntimeError):
    """An iterative solver (Newton, a fixed point, the MCT time doubling) did not converge."""
