"""Placing the beta in force: rules 8 and 9 of the friction-aware ABS.

The adaptive ABS brakes with a beta of its own, one row per side of the car
(``AdaptiveState.BETA`` left, ``BETA_RIGHT`` right). A change of road class
copies that class's row of the table into both (:func:`put_class_row`). Each
peak read (:mod:`frabs.abs.peak`) that names the selected class then places
the row between the two classes around the friction it read (rule 8,
:func:`place`): the table's fields interpolated linearly in friction. When the
two front wheels read frictions far apart the road is split (rule 9): each
side's row follows its own wheel, the high side at most a cap above the low
one, and both rear wheels take the low side's row (:func:`beta_row`,
select-low), the production ABS's split-mu measures (Bosch, *Automotive
Handbook*, ABS on split-mu; Savaresi & Tanelli, Ch. 4).
"""

from __future__ import annotations

import numba as nb

from frabs.abs.adaptive_layout import AdaptiveParam, AdaptiveState
from frabs.abs.standard import AbsParam, RoadField


@nb.njit(cache=True, _nrt=False, inline="always")
def beta_row(s, i):
    """Where wheel ``i``'s beta row starts in the adaptive state: each front wheel its
    side's, both rear wheels the row of the side with less friction (select-low)."""
    if i == 0:
        return AdaptiveState.BETA
    if i == 1:
        return AdaptiveState.BETA_RIGHT
    if s[AdaptiveState.BETA_RIGHT + RoadField.MU] < s[AdaptiveState.BETA + RoadField.MU]:
        return AdaptiveState.BETA_RIGHT
    return AdaptiveState.BETA


@nb.njit(cache=True, _nrt=False, inline="always")
def put_class_row(pa, s, road):
    """Both sides take the table's row ``road`` (a change of road class)."""
    row = AbsParam.ROADS + road * RoadField.N
    for f in range(RoadField.N):
        s[AdaptiveState.BETA + f] = pa[row + f]
        s[AdaptiveState.BETA_RIGHT + f] = pa[row + f]


@nb.njit(cache=True, _nrt=False, inline="always")
def interpolate(pa, s, mu, at):
    """Put in the side's row starting at ``at`` the beta interpolated linearly in friction
    ``mu`` between the two road classes around it (the table is ordered driest first;
    clipped to its range)."""
    n = int(pa[AbsParam.N_ROADS])
    low = n - 1  # the first road at or below mu (none: the wettest)
    for j in range(n):
        if pa[AbsParam.ROADS + j * RoadField.N + RoadField.MU] <= mu:
            low = j
            break
    high = max(low - 1, 0)
    a = AbsParam.ROADS + high * RoadField.N
    b = AbsParam.ROADS + low * RoadField.N
    span = pa[a + RoadField.MU] - pa[b + RoadField.MU]
    w = 0.0
    if span > 0.0:
        w = min(1.0, max(0.0, (mu - pa[b + RoadField.MU]) / span))
    for f in range(RoadField.N):
        s[at + f] = pa[b + f] + w * (pa[a + f] - pa[b + f])


@nb.njit(cache=True, _nrt=False, inline="always")
def place(p, pa, s, left, right):
    """Rules 8-9: place each side's beta at its front wheel's peak read (``left``,
    ``right``) plus the bias; reads closer than the split gap (or rule 9 off) are one
    road, their mean; on a split road the high side at most the cap above the low one."""
    if p[AdaptiveParam.SPLIT_ON] == 0.0 or abs(left - right) < p[AdaptiveParam.SPLIT_GAP]:
        mean = 0.5 * (left + right)
        left = mean
        right = mean
    cap = p[AdaptiveParam.SPLIT_CAP]
    capped_left = min(left, right + cap)
    capped_right = min(right, left + cap)
    bias = p[AdaptiveParam.PEAK_BETA_BIAS]
    interpolate(pa, s, capped_left + bias, AdaptiveState.BETA)
    interpolate(pa, s, capped_right + bias, AdaptiveState.BETA_RIGHT)
