"""The radial relations and their derivatives as compiled polynomials of the four stresses.

The two algebraic relations of the radial problem (:func:`~.relations.solver_relations`:
the flow rule ``A_tt - A_pp`` and the yield function, for Matsuoka-Nakai divided by its
polynomial factor ``det T``) are polynomials (or a ratio of two) in
``(Trr, Trt, Ttt, Tpp)``, since the laws of :mod:`fem_hopper.materials` are plain
arithmetic.  Their coefficients are found once per law and parameter by evaluating the
law itself on polynomial objects (:class:`_Poly`: no second definition of the physics),
and so are those of their derivatives.  An evaluation at ``m`` states is then a few
array operations: the monomials degree by degree (each the product of one of lower
degree with one stress) and one matrix product for all values and derivatives.

Why: the collocation solver evaluates the relations with their derivatives some ten
times per solve on arrays of 20-80 nodes, where numpy's cost is per operation, not per
element.  Through the nested arithmetic of the laws with complex-step derivatives that
is about a hundred array operations on four side-by-side complex copies; compiled, it is
about fifteen on real arrays (``bench/results/radial_profile.txt``).  The derivatives
are the exact ones of the same polynomials (``tests/test_radial_polynomial.py`` compares them
with the complex-step derivatives of the laws).
"""

import numpy as np

__all__ = ["relations_and_derivatives", "flow_direction_rr", "cached_by_law"]

_NVAR = 4  # Trr, Trt, Ttt, Tpp


class _Poly:
    """A polynomial in ``(Trr, Trt, Ttt, Tpp)``: ``{exponents: coefficient}``.

    Supports what the laws use: ``+ - *`` with polynomials and numbers, ``/`` by a
    number, negation.
    """

    __slots__ = ("terms",)

    def __init__(self, terms):
        self.terms = {e: c for e, c in terms.items() if c != 0.0}

    @staticmethod
    def lift(other):
        if isinstance(other, _Poly):
            return other
        if isinstance(other, (int, float)):
            return _Poly({(0,) * _NVAR: float(other)})
        return NotImplemented

    def __add__(self, other):
        other = _Poly.lift(other)
        if other is NotImplemented:
            return other
        terms = dict(self.terms)
        for e, c in other.terms.items():
            terms[e] = terms.get(e, 0.0) + c
        return _Poly(terms)

    __radd__ = __add__

    def __neg__(self):
        return _Poly({e: -c for e, c in self.terms.items()})

    def __sub__(self, other):
        other = _Poly.lift(other)
        return other if other is NotImplemented else self + (-other)

    def __rsub__(self, other):
        other = _Poly.lift(other)
        return other if other is NotImplemented else other + (-self)

    def __mul__(self, other):
        other = _Poly.lift(other)
        if other is NotImplemented:
            return other
        terms = {}
        for e1, c1 in self.terms.items():
            for e2, c2 in other.terms.items():
                e = tuple(a + b for a, b in zip(e1, e2))
                terms[e] = terms.get(e, 0.0) + c1 * c2
        return _Poly(terms)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if not isinstance(other, (int, float)):
            return NotImplemented
        return _Poly({e: c / other for e, c in self.terms.items()})

    def derivative(self, k):
        """``d/dx_k`` of the polynomial."""
        terms = {}
        for e, c in self.terms.items():
            if e[k]:
                d = list(e)
                d[k] -= 1
                terms[tuple(d)] = terms.get(tuple(d), 0.0) + c * e[k]
        return _Poly(terms)


def _unit(k):
    return tuple(int(i == k) for i in range(_NVAR))


class _Program:
    """Polynomials of ``(Trr, Trt, Ttt, Tpp)`` evaluated at ``(4, m)`` states at once."""

    def __init__(self, rows):
        monomials = {(0,) * _NVAR} | {_unit(k) for k in range(_NVAR)}
        for p in rows:
            monomials.update(p.terms)
        # every monomial of degree >= 2 is a lower one times one stress: close the set
        for e in sorted(monomials, key=sum, reverse=True):
            while sum(e) > 1:
                e = _parent(e)[0]
                monomials.add(e)
        order = sorted(monomials, key=lambda e: (sum(e), e))  # the constant first
        index = {e: i for i, e in enumerate(order)}
        self.size = len(order)
        self.linear = np.array([index[_unit(k)] for k in range(_NVAR)])
        self.products = []  # per degree: (first row, end row, parent rows, stresses)
        for degree in range(2, max(map(sum, order)) + 1):
            at = [index[e] for e in order if sum(e) == degree]
            parents = [_parent(order[i]) for i in at]
            self.products.append((at[0], at[-1] + 1, np.array([index[e] for e, _ in parents]),
                                  np.array([k for _, k in parents])))
        self.coefficients = np.zeros((len(rows), self.size))
        for r, p in enumerate(rows):
            for e, c in p.terms.items():
                self.coefficients[r, index[e]] = c

    def __call__(self, X):
        M = np.empty((self.size, X.shape[1]))
        M[0] = 1.0
        M[self.linear] = X
        for start, end, parent, var in self.products:
            M[start:end] = M[parent] * X[var]
        return self.coefficients @ M


class _Compiled:
    """The law's polynomials in the reduced tensor: the relations with their derivatives
    (:meth:`relations`) and the ``rr`` entry of the inverse-free flow direction."""

    def __init__(self, material):
        x = [_Poly({_unit(k): 1.0}) for k in range(_NVAR)]
        zero = _Poly({})
        T = [[x[0], x[1], zero], [x[1], x[2], zero], [zero, zero, x[3]]]
        A, yld, factor = material.plastic_functions(T)
        # as solver_relations: von Mises has nothing to divide by
        self.divide = not (isinstance(factor, float) and factor == 1.0)
        values = [A[1][1] - A[2][2], yld]
        # rows: the two relations, their derivatives, then (Matsuoka-Nakai) the factor
        # and its derivatives, so that F and G are views of one product
        rows = values + [p.derivative(k) for p in values for k in range(_NVAR)]
        if self.divide:
            rows += [factor] + [factor.derivative(k) for k in range(_NVAR)]
        self.program = _Program(rows)
        self.flow_rr = _Program([A[0][0]])

    def relations(self, X):
        R = self.program(X)
        if self.divide:
            # yield / factor and its derivatives by the quotient rule, in place
            inv = 1.0 / R[10]
            R[1] *= inv
            R[6:10] -= R[1] * R[11:15]
            R[6:10] *= inv
        return R[:2], R[2:10].reshape(2, _NVAR, X.shape[1])


def _parent(e):
    """``(e with one power of its first stress removed, that stress)``."""
    k = next(i for i in range(_NVAR) if e[i])
    return tuple(a - (i == k) for i, a in enumerate(e)), k


def relations_and_derivatives(material, X):
    """The relations of :func:`~.relations.solver_relations` and their derivatives.

    Args:
        material: a :mod:`fem_hopper.materials` material.
        X: real array ``(4, m)`` of ``Trr, Trt, Ttt, Tpp``.

    Returns:
        ``(F, G)``: ``F`` of shape ``(2, m)`` (flow, yield), ``G[i, k]`` the derivative of
        relation ``i`` in stress ``k``, shape ``(2, 4, m)``.
    """
    return _compiled_for(material).relations(X)


def flow_direction_rr(material, X):
    """``A_rr`` of the inverse-free flow direction (``flow_direction_polynomial``) at ``(4, m)``
    states: a positive multiple of the flow direction's where ``det T > 0``."""
    return _compiled_for(material).flow_rr(X)[0]


def cached_by_law(cache, material, make, limit=256):
    """``make(material)``, kept in ``cache`` by the law and its one parameter.

    A material is a value: two with the same law and yield parameter give the same
    result.  A long sweep in the friction angle would grow the cache without end: past
    ``limit`` entries it starts over.
    """
    key = (type(material), float(material.yield_parameter))
    value = cache.get(key)
    if value is None:
        if len(cache) > limit:
            cache.clear()
        value = cache[key] = make(material)
    return value


def _compiled_for(material):
    return cached_by_law(_CACHE, material, _Compiled)


_CACHE = {}
