"""Mass-flow limits and design charts (Jenike's question: mass flow or funnel flow?).

Which criterion ends existence, and why: a similarity solution has the radial strain
rate ``V_rr = 2 V_r = L A_rr(T)``, so material moving toward the apex with ``L > 0``
needs ``A_rr(T) < 0`` everywhere.  As the wall friction grows (or the hopper widens)
the stress state turns until ``A_rr`` reaches zero somewhere (at the wall in narrow
hoppers, in the interior of wide cones); the velocity and ``L`` fall to zero there
(like ``exp(-c / gap)``) and that material stops: funnel flow.  The limit is located
as the root of the *flow margin* ``min -A_rr/|A|`` (:mod:`.criterion`), a stress
quantity that is smooth in the parameters and vanishes linearly, by secant steps on a
branch of solutions (:mod:`.branch`), not by bisection on failures: for cones the
radial solver walks to the root itself (:mod:`.limit`); for other sections, whose
velocity layer at the stopping point no fixed grid resolves, the root of the resolved
part of the branch is extrapolated, with an error estimate from a richer grid
(:mod:`.window`).  Where the branch ends with the margin still positive (wide corners:
the corner's wall velocity falls to zero first), that end is reported as a lower bound
(criterion ``branch end``), not as the limit.
For a cone this is the end of the branch of radial solutions found by
:func:`fem_hopper.radial.mass_flow_limit` (the tests compare both).

Modules: :mod:`.criterion`, :mod:`.branch`, :mod:`.fe_branch` (the FE solver as a branch: an
independent check of the spectral limit), :mod:`.limit`, :mod:`.window`, :mod:`.sections` (the
chart's section families), :mod:`.chart` (curves, CSV/JSON), :mod:`.jobs` (curves in worker
processes), :mod:`.plot` (the
Jenike-style figure), :mod:`.summary` (``output.mass_flow`` of a run), :mod:`.command`
(``fem-hopper chart``).
"""

from .criterion import CRITERION, flow_margin, rigidity_ratio
from .limit import Limit, mu_w_limit, theta_w_limit
from .window import locate_mu_w

__all__ = ["CRITERION", "flow_margin", "rigidity_ratio", "Limit", "mu_w_limit", "theta_w_limit", "locate_mu_w"]
