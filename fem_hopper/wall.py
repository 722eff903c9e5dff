"""The wall traction and slip, written once for every solver.

At a wall point with interior unit normal ``N`` the traction is ``s = T N``, its
normal part ``s_N = N . s`` (the wall normal stress, compression-positive) and its
tangential part ``s_T = s - s_N N``, which Coulomb's law ties to the slip
``v_T = v - (v . N) N``: ``s_T = -mu_w s_N v_T / |v_T|`` (``docs/equations.md``).

Like :mod:`fem_hopper.materials` these are plain arithmetic on nested sequences: ``T``
a 3x3 ``T[i][j]``, ``N`` and ``v`` 3-sequences, whose entries may be floats, complex
numbers, numpy arrays (pointwise, with broadcasting) or UFL expressions, in any
orthonormal frame (Cartesian for FE and post-processing, spherical ``(r, theta, phi)``
for the spectral solver).
"""

__all__ = ["traction", "slip"]


def traction(T, N):
    """``(s, s_N, s_T)``: the traction vector, its normal and its tangential part."""
    s = [sum(T[i][j] * N[j] for j in range(3)) for i in range(3)]
    s_N = sum(s[i] * N[i] for i in range(3))
    return s, s_N, [s[i] - s_N * N[i] for i in range(3)]


def slip(v, N):
    """The tangential velocity ``v_T = v - (v . N) N``."""
    v_N = sum(v[i] * N[i] for i in range(3))
    return [v[i] - v_N * N[i] for i in range(3)]
