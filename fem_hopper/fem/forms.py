"""UFL forms of the similarity equations on the cross-section ``x3 = 1`` (forms only).

Formulation: least squares of the first-order system, with a global flux constraint
================================================================================

Unknowns.  One blocked continuous Lagrange space of degree ``k`` with ten components,
on a mesh whose geometry has the same degree (curved walls are curved)::

    u = (T11, T12, T13, T22, T23, T33, v1, v2, v3, Lhat)

``T_bar`` is the symmetric Cartesian stress on the plane, ``v_bar`` the velocity and
``Lhat`` a scaled plastic multiplier (below).

Residuals (``docs/equations.md``, "The same problem on the plane x3 = 1"), all written with
the functions of :mod:`fem_hopper.materials`, so the physics is defined once:

* momentum, conservative form, ``i = 1..3``:
  ``R_i = div_XY (T_i1 - X T_i3, T_i2 - Y T_i3) + 3 T_i3 - rho g_i``;
* flow rule, ``G_i1 = d_X v_i``, ``G_i2 = d_Y v_i``,
  ``G_i3 = -2 v_i - X d_X v_i - Y d_Y v_i``:
  ``F = -(G + G^T)/2 - Lhat A_poly(T) / P^a``, where ``A_poly`` is the inverse-free
  flow direction (``dev T`` resp. ``-dev cof T``), homogeneous of degree ``a`` in ``T``
  (1 resp. 2) and ``P = tr T / 3``;
* yield: ``Y = f(T) / P^b`` with ``f`` the polynomial yield function of degree ``b``
  (2 resp. 3);
* wall, ``N`` the interior unit normal of the cone through the wall,
  ``s = T N``, ``s_N = s.N``, ``s_T = s - s_N N``, ``v_T = v - (v.N) N``:
  impenetrability ``v.N`` and Coulomb friction ``s_T + mu_w s_N v_T / |v_T|``.

Why these scalings: dividing by powers of ``P`` makes the constitutive residuals
homogeneous of degree 0 in ``T`` (the yield residual is a pure number, the flow-rule
residual a strain rate like ``grad v``), and the friction residual is homogeneous of
degree 0 in ``v``.  Then every term is dimensionally consistent in the problem's own
units (``rho g = 1``, distance from the apex ``= 1``): momentum ~ ``rho g``, flow ~
``|v|``/length, traction ~ stress, with the apex distance as the length that converts
the boundary terms.  No residual carries a weight that depends on the scene.

The velocity scale inside the functional (canonical, :func:`canonical_flux`).  The
equations are homogeneous of degree one in ``(v, Lhat)``, but the functional is not:
the kinematic residuals (flow rule, impenetrability) scale with the square of the
velocity scale while the static ones (momentum, yield, friction) do not, so the
minimiser depends on the scale at which the velocity is held.  We hold it at
``int_Omega v3 = -|Omega|``: the *mean* vertical velocity over the meshed section is
``-1``.  This is fixed by the mesh alone (never by the initial guess), it makes the
kinematic residuals ``O(1)`` like the static ones in the units ``rho g = 1`` for every
shape and size of section (an axis value such as ``v3(0, 0)`` would not: the axis may
lie near a wall or a dead zone), and it is the same normalisation as the contract's
``v3(0, 0) = -1`` up to an ``O(1)`` factor, applied afterwards.

Friction at stagnant wall points (:func:`wall_residuals`).  Coulomb's law
``s_T = -mu_w s_N v_T/|v_T|`` is set-valued where the slip ``v_T`` vanishes (corners of
a pyramid, dead zones): there only ``|s_T| <= mu_w s_N`` holds, and the residual
``v_T/|v_T|`` is undefined (NaN in the Newton matrix).  We use the smoothed direction
``v_T / sqrt(|v_T|^2 + eps^2)`` with ``eps = SLIP_REGULARISATION`` in the canonical
velocity scale above: where the wall slips (``|v_T| >> eps``) the law changes by
``O(eps^2/|v_T|^2)`` (1e-8 relative at ``|v_T| = 0.01``), and at a stagnant point it
becomes a stiff viscous creep law whose traction stays inside the Coulomb cone, the
standard regularisation of frictional contact.  Tests check that the result does not
change when ``eps`` is divided by 10.

Boundary residuals' weight (:func:`boundary_weight`).  The wall residuals enter the
functional multiplied by ``(1/h_K)^(1/2)``, ``h_K`` the longest edge of the wall's cell
in units of the apex distance: their squares carry the weight ``1/h``, the discrete
``H^(1/2)`` norm in which the trace of an ``H^1`` field lives (the standard least-squares
treatment of boundary conditions of first-order systems: Bochev and Gunzburger,
"Least-Squares Finite Element Methods", Springer 2009), instead of the plain ``L2``
norm.  Why: with plain ``L2`` wall terms the interior residuals outweigh the boundary
conditions as the mesh is refined towards a wall, and the solution does not converge
where the wall is sharply curved: the p = 50 square's wall peak went 2.30 -> 2.47
against the spectral 2.137 at 100 000 dofs, and the tilted square's P error grew under
refinement.  Weighted, the p = 50 square meets ``3e-3`` in P and ``3e-2`` in the wall
peak in two cycles, its wall peak 1.6e-3 from the spectral one
(``bench/bench_square_truth.py``, ``bench/results/square_truth.md``).  The length ``1``
(the apex distance) is the problem's own: no constant the user did not choose (a length
of 0.06 instead left the p = 50 wall peak 7.4e-3 off: ``--weight-length 0.06``), and the
weight depends on the mesh alone.  The mirror cuts of a reduced sector stay unweighted:
weighting them too gave no consistent gain (p = 50, ``--weight-cuts``: the v error
1.5e-3 -> 6.3e-4, but the wall peak 1.6e-3 -> 3.7e-3).

Wall normal (``wall_normal`` of :func:`residual_terms`).  On an outline with a curved
piece and no corner the wall conditions take the exact outward normal, interpolated at
degree ``k + 1`` (:mod:`fem_hopper.fem.wall_normal`), instead of the facet normal of the
cubic (at most) cells, which is ``O(h^3)`` off and kinked at every facet: fitted by the
``1/h``-weighted wall terms, it made the P4 wall stress of the p = 20 square less
accurate than P3's at the corners, and so the estimate of the peak wall stress (P3
against P4) 3x low.  Outlines with corners keep ``ufl.FacetNormal`` (exact on
straight facets; one continuous field cannot carry a corner's two normals).

Functional.  ``J(u) = 1/2 int_Omega (|R|^2 + |F|^2 + Y^2) + 1/2 int_wall ((v.N)^2 +
|s_T + mu_w s_N v_T/|v_T|_eps|^2) / h`` (plus the mirror cuts' unweighted terms).  A
least-squares minimiser without a scale collapses to ``v = 0`` and a *point*
normalisation collapses to a spike (feasibility trial), so we minimise ``J`` subject to
the global flux constraint above with one Lagrange multiplier (a bordered Newton system,
:mod:`fem_hopper.fem.problem`) and rescale ``(v, Lhat)`` afterwards so that
``v3(0, 0) = -1``.

Newton uses the exact Hessian of ``J`` (``ufl.derivative`` of its gradient); far from
the solution, where that Hessian may be indefinite, the solver falls back to the
Gauss-Newton Hessian with a line search on ``J`` itself (:func:`gauss_newton_form`).

Convergence.  Every residual of the exact solution vanishes, so the method is
consistent and ``J(u_h) <= J(I_h u) = O(h^2k)`` (the weighted boundary terms
included: the trace of the interpolation error is ``O(h^(k+1/2))``).  It is a nonlinear
first-order system, for which no norm equivalence is proven, so the L2 rates are lower
bounds stated in ``docs/equations.md`` (stresses ``k``, velocity ``k + 1``, the latter
superconvergent in practice) and checked, with the effectivity of the error estimate
of every result, in ``tests/test_fe.py``.  Quadrature ``2k + 2`` versus ``10`` changed
nothing (4 digits).

Quadrature: UFL's estimate for these rational integrands is far too high; a fixed
degree ``2k + 2`` (option ``quadrature_degree``) costs 8x less with no loss of
accuracy (feasibility trial).

Compiled forms.  FFCx compiles each form to C once per signature and caches it; a
float in a form is part of its signature, a ``Constant`` is not.  So every number of
the scene (wall friction, gravity's direction, the yield parameter of ``delta``, the
slip regularisation) reaches these forms as a constant
(:func:`fem_hopper.fem.problem.build_problem`): the compiled forms depend on the law,
the degrees and the boundary terms only, and ``make setup``'s warm-up
(:mod:`fem_hopper.warmup`) serves every later run (``tests/test_cold_start.py``).
"""

import ufl

from .. import wall

__all__ = [
    "FIELDS",
    "N_FIELDS",
    "split",
    "stress_tensor",
    "velocity_gradient",
    "momentum_residual",
    "flow_rule_residual",
    "yield_residual",
    "wall_frame",
    "wall_residuals",
    "symmetry_residuals",
    "multiplier_factor",
    "residual_terms",
    "least_squares_functional",
    "gauss_newton_form",
    "flux_functional",
    "canonical_flux",
    "slip_direction",
    "wall_traction",
    "SLIP_REGULARISATION",
    "boundary_weight",
    "friction_sign_functionals",
]

#: Slip speed (canonical velocity scale, mean ``v3 = -1``) below which Coulomb friction
#: is smoothed into viscous creep; see "Friction at stagnant wall points" above.
SLIP_REGULARISATION = 1e-4

FIELDS = ("T11", "T12", "T13", "T22", "T23", "T33", "v1", "v2", "v3", "Lhat")
N_FIELDS = len(FIELDS)
_T_INDEX = ((0, 1, 2), (1, 3, 4), (2, 4, 5))


def split(u):
    """``(T, v, Lhat)`` of the blocked unknown: a 3x3 UFL tensor, a 3-vector, a scalar."""
    return stress_tensor(u), ufl.as_vector([u[6], u[7], u[8]]), u[9]


def stress_tensor(u):
    return ufl.as_matrix([[u[_T_INDEX[i][j]] for j in range(3)] for i in range(3)])


def velocity_gradient(v, x):
    """3D gradient ``G_ij = d_j v_i`` of a field homogeneous of degree -2, on ``x3 = 1``."""
    X, Y = x[0], x[1]
    rows = []
    for i in range(3):
        dX, dY = v[i].dx(0), v[i].dx(1)
        rows.append([dX, dY, -2 * v[i] - X * dX - Y * dY])
    return ufl.as_matrix(rows)


def momentum_residual(T, x, gravity):
    """``div_XY (T_i1 - X T_i3, T_i2 - Y T_i3) + 3 T_i3 - rho g_i`` for ``i = 1..3``.

    ``gravity``: three numbers or a UFL vector constant (one compiled form for every tilt).
    """
    X, Y = x[0], x[1]
    g = gravity if hasattr(gravity, "ufl_shape") else [float(c) for c in gravity]
    comps = []
    for i in range(3):
        flux = ufl.as_vector([T[i, 0] - X * T[i, 2], T[i, 1] - Y * T[i, 2]])
        comps.append(ufl.div(flux) + 3 * T[i, 2] - g[i])
    return ufl.as_vector(comps)


def _mean_stress(T):
    return ufl.tr(T) / 3


def flow_rule_residual(T, v, Lhat, x, material):
    """``-(G + G^T)/2 - Lhat A_poly(T) / P^a`` (see the module docstring)."""
    G = velocity_gradient(v, x)
    a = material.flow_polynomial_degree
    A = ufl.as_matrix(material.flow_direction_polynomial(_nested(T)))
    return -(G + G.T) / 2 - Lhat * A / _mean_stress(T) ** a


def yield_residual(T, material, parameter=None):
    """``f(T) / P^b``: the yield function made a pure number (``parameter``: the
    material's :attr:`~fem_hopper.materials.Material.yield_parameter`, e.g. a constant)."""
    b = material.yield_degree
    return material.yield_function(_nested(T), parameter) / _mean_stress(T) ** b


def multiplier_factor(material):
    """``(c, a)`` such that the true multiplier is ``L = Lhat c(T) / P^a``.

    ``Lhat A_poly / P^a = L A`` with ``A_poly = c(T) A`` (``c = polynomial_factor``).
    """
    return material.polynomial_factor, material.flow_polynomial_degree


def wall_frame(x, n):
    """Interior unit normal ``N = -Ntilde/|Ntilde|``, ``Ntilde = (nX, nY, -(X nX + Y nY))``."""
    Nt = ufl.as_vector([n[0], n[1], -(x[0] * n[0] + x[1] * n[1])])
    return -Nt / ufl.sqrt(ufl.dot(Nt, Nt))


def slip_direction(vT, eps=None):
    """``v_T / sqrt(|v_T|^2 + eps^2)``: the slip direction, smoothed at stagnant points."""
    eps = SLIP_REGULARISATION if eps is None else eps
    return vT / ufl.sqrt(ufl.dot(vT, vT) + eps**2)


def wall_traction(T, v, x, n):
    """``(N, s_N, s_T, v_T)`` on the wall: interior normal, normal and tangential traction, slip."""
    N = wall_frame(x, n)
    Ns = [N[i] for i in range(3)]
    _, sN, sT = wall.traction([[T[i, j] for j in range(3)] for i in range(3)], Ns)
    vT = wall.slip([v[i] for i in range(3)], Ns)
    return N, sN, ufl.as_vector(sT), ufl.as_vector(vT)


def wall_residuals(T, v, x, n, mu_w, eps=None):
    """Impenetrability ``v.N`` and Coulomb friction ``s_T + mu_w s_N v_T/|v_T|_eps``."""
    N, sN, sT, vT = wall_traction(T, v, x, n)
    return ufl.dot(v, N), sT + mu_w * sN * slip_direction(vT, eps)


def symmetry_residuals(T, v, n):
    """Mirror cut with in-plane unit normal ``m = (n1, n2, 0)``: ``v . m`` and the
    tangential traction ``T m - (m . T m) m`` (both vanish for a symmetric solution)."""
    m = ufl.as_vector([n[0], n[1], 0])
    s = T * m
    return ufl.dot(v, m), s - ufl.dot(s, m) * m


def boundary_weight(cell_size):
    """``(1 / h_K)^(1/2)``: the wall residuals' weight (module docstring).

    ``cell_size``: a DG0 function (or any UFL expression) of the cells' sizes, in units
    of the apex distance (:func:`fem_hopper.fem.adapt.cell_size_function`).
    """
    return 1 / ufl.sqrt(cell_size)


def _domain(u):
    from .. import compat  # UFL-version shim (lazy: compat imports dolfinx)

    return compat.ufl_mesh(u)


def _nested(T):
    return [[T[i, j] for j in range(3)] for i in range(3)]


def residual_terms(u, material, gravity, mu_w, dx, ds_wall, ds_symmetry=None, eps=None,
                   yield_parameter=None, cell_size=None, wall_normal=None):
    """The residuals of the module docstring as ``[(name, UFL expression, measure)]``.

    ``mu_w``, ``gravity``, ``eps`` (slip regularisation, default
    :data:`SLIP_REGULARISATION`) and ``yield_parameter`` (default the material's own)
    may be numbers or ``dolfinx.fem.Constant`` objects.  Numbers are baked into the
    generated code, constants are not: with constants one compiled form serves every
    wall friction (continuation), tilt, friction angle and regularisation, so a
    compiled-form cache warmed once serves every scene of the same law and degree.
    ``ds_symmetry``: the mirror cuts of a reduced sector (:func:`symmetry_residuals`).
    ``cell_size``: the cells' sizes (a DG0 function); the wall residuals are then
    multiplied by :func:`boundary_weight` (the discrete problem of every solver run);
    ``None`` leaves them unweighted (plain ``L2``).  ``wall_normal``: the wall's unit
    normal for the wall residuals (a function: "Wall normal" above); ``None``: the facet
    normal (the mirror cuts always take it: they are straight).
    """
    mesh = _domain(u)
    x = ufl.SpatialCoordinate(mesh)
    n = ufl.FacetNormal(mesh)
    T, v, Lhat = split(u)
    weight = 1 if cell_size is None else boundary_weight(cell_size)
    imp, fric = wall_residuals(T, v, x, n if wall_normal is None else wall_normal, mu_w, eps)
    return [
        ("momentum", momentum_residual(T, x, gravity), dx),
        ("flow_rule", flow_rule_residual(T, v, Lhat, x, material), dx),
        ("yield", yield_residual(T, material, yield_parameter), dx),
        ("impenetrability", weight * imp, ds_wall),
        ("friction", weight * fric, ds_wall),
    ] + ([] if ds_symmetry is None else [
        (name, r, ds_symmetry) for name, r in zip(("symmetry_velocity", "symmetry_traction"),
                                                  symmetry_residuals(T, v, n))])


def least_squares_functional(terms):
    """``J = 1/2 sum int |residual|^2`` over the terms of :func:`residual_terms`."""
    return sum(0.5 * ufl.inner(r, r) * m for _, r, m in terms)


def gauss_newton_form(terms, u, du, w):
    """Gauss-Newton part of the Hessian, ``sum int r'(u)[du] . r'(u)[w]``.

    Symmetric positive semi-definite, so its Newton step descends ``J``; used far from
    the solution, where the exact Hessian may be indefinite.
    """
    out = 0
    for _, r, m in terms:
        dr_du = ufl.derivative(r, u, du)
        dr_w = ufl.derivative(r, u, w)
        out = out + ufl.inner(dr_du, dr_w) * m
    return out


def flux_functional(u, dx):
    """``int_Omega v3``: the global scale of the velocity (a linear form in ``u``)."""
    return u[8] * dx


def canonical_flux(dx):
    """``-|Omega|`` as a UFL form: the flux target, mean ``v3 = -1`` (module docstring)."""
    return -1.0 * dx


def friction_sign_functionals(u, ds_wall):
    """``(int_wall max(s_T . t, 0), int_wall |s_N|)`` with ``t = v_T/|v_T|``.

    Coulomb friction acts against the slip: ``s_T . t <= 0`` everywhere on the wall.
    The first integral measures violations, the second is its scale: the normal
    traction, whose relative error (``accuracy["wall_l2"]``) is the tolerance the
    violation is judged against.  (Scaled by ``|s_T|`` instead, the ratio had no meaning
    on a frictionless wall, where ``s_T`` is discretisation error only: 0.3 on the
    ``mu_w = 0`` square.)
    """
    mesh = _domain(u)
    T, v, _ = split(u)
    _, sN, sT, vT = wall_traction(T, v, ufl.SpatialCoordinate(mesh), ufl.FacetNormal(mesh))
    along = ufl.dot(sT, slip_direction(vT))
    return (ufl.max_value(along, 0.0) * ds_wall, abs(sN) * ds_wall)
