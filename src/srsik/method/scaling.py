"""The Singularity-Consistent scale factor b_z (eqs. 16-18) and its threshold.

b_z(q4) slows the motion along the singular direction to zero at the elbow singularity and
changes sign there, so the product b_z * n_z stays finite although n_z has a 1/S4 pole.

Two corrections to the paper (``docs/derivation.md`` section 7, corrections 5 and 6):

* eq. (18): the threshold that makes b_z continuous and C1 at the region's edge is
  eps = sin(pi / 2^(n+1)); the printed sin(pi / 4n) agrees only for n = 1, 2.
* eq. (17) near q4 = +-pi (folded arm, also S4 = 0): sin(2^n q4) has the wrong sign there.
  We measure q4 from the nearest zero of S4, q4 = k pi + delta with |delta| <= pi/2, and use
  b_z = (-1)^k sin(2^n delta) = sgn(S4) |sin(2^n delta)| inside the region. For |q4| < pi/2 this
  is exactly the paper's sin(2^n q4).

delta and the parity (-1)^k are taken from sin q4 and cos q4 (delta = atan2(+-S4, +-C4)), never
from q4 / pi, so b_z stays consistent with the S4 the rest of the solver uses for any q4, however
large.
"""

from __future__ import annotations

import math

from srsik._validation import as_scalar, check_integer

#: Largest supported region order n. The joint rates grow as 2^n: |b_z / S4| <= 2^n for every
#: q4 (the product prod 2 cos(2^j delta) inside the region, 1 / |S4| <= 1 / eps < 2^n outside),
#: with equality at S4 = 0, where joint 4 turns at 2^n r_s / (d3 d5) rad/s per m/s of radial
#: wrist speed. n = 8 bounds that factor by 256 (a region |S4| <= 0.0061); beyond, the region
#: shrinks towards nothing while the peak rate keeps doubling per order.
MAX_REGION_ORDER = 8


def check_region_order(n: object) -> int:
    """Validate the region order n of eq. (17): an integer in [1, MAX_REGION_ORDER] = [1, 8]."""
    return check_integer(n, "n", 1, MAX_REGION_ORDER)


def region_threshold(n: int) -> float:
    """eps of eq. (18), corrected: sin(pi / 2^(n+1)). n = 2 gives 0.38268 as in the paper."""
    return math.sin(math.pi / 2 ** (check_region_order(n) + 1))


def region_threshold_as_printed(n: int) -> float:
    """eps as printed in the paper, sin(pi / (4 n)); kept to show the correction of eq. (18)."""
    return math.sin(math.pi / (4 * check_region_order(n)))


def elbow_offset(s4: float, c4: float) -> tuple[float, float]:
    """(delta, parity): q4 = k pi + delta with |delta| <= pi/2 and parity = (-1)^k.

    Computed from S4 and C4, so that sin(delta) = parity * S4 exactly.
    """
    if c4 >= 0.0:
        return math.atan2(s4, c4), 1.0
    return math.atan2(-s4, -c4), -1.0


def sc_factors(s4: float, c4: float, n: int) -> tuple[float, float]:
    """(b_z, b_z / S4) from S4 and C4, for a validated order ``n`` (the solvers' fast path).

    b_z / S4 is evaluated without dividing by S4 inside the region: sin(2^n delta) / sin(delta)
    = prod_{j<n} 2 cos(2^j delta), which equals 2^n at the singularity; outside the region it is
    1 / |S4| <= 1 / eps.
    """
    delta, parity = elbow_offset(s4, c4)
    if abs(delta) <= math.pi / 2 ** (n + 1):
        ratio = 1.0
        for j in range(n):
            ratio *= 2.0 * math.cos(2**j * delta)
        return parity * math.sin(2**n * delta), ratio
    return parity * math.copysign(1.0, delta), 1.0 / abs(s4)


def in_singular_region(q4: float, n: int) -> bool:
    """Whether q4 (radians) lies in the singular region q^s = {|S4| <= eps} of eq. (16)."""
    q4 = as_scalar(q4, "q4")
    delta, _ = elbow_offset(math.sin(q4), math.cos(q4))
    return abs(delta) <= math.pi / 2 ** (check_region_order(n) + 1)


def sc_factor(q4: float, n: int) -> float:
    """b_z of eq. (17) at elbow angle ``q4`` (radians): sin(2^n q4) inside the region, sgn(S4)
    outside, measured from the nearest zero of S4. 0.0 exactly at S4 = 0; sign = sgn(S4)."""
    q4 = as_scalar(q4, "q4")
    return sc_factors(math.sin(q4), math.cos(q4), check_region_order(n))[0]


def sc_factor_over_s4(q4: float, n: int) -> float:
    """b_z / S4 at ``q4``, finite at S4 = 0 (equal to 2^n there); see :func:`sc_factors`."""
    q4 = as_scalar(q4, "q4")
    return sc_factors(math.sin(q4), math.cos(q4), check_region_order(n))[1]
