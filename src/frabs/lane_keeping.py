"""The driver's lane keeping (``driver.steer = "lane"``): a pure-pursuit preview steer.

The road runs along x and its lane centre is the line y = 0 the car starts on.
The driver aims at the lane centre a preview distance ahead and steers the
front wheels onto the circle through that point (pure pursuit: Coulter,
*Implementation of the Pure Pursuit Path Tracking Algorithm*, CMU-RI-TR-92-01,
1992; a preview of about a second is what drivers use at speed, MacAdam,
"Application of an optimal preview control for simulation of closed-loop
automobile driving", IEEE Trans. SMC 11(6), 1981). Like a driver's hands, the
steer is bounded in angle and rate. On split-mu braking this is the driver's
correction of the yaw moment that the uneven braking forces make (the closed
loop counterpart of the open-loop test of ISO 14512, which holds the steering
wheel still).
"""

from __future__ import annotations

import math

import numba as nb

from frabs.vehicle.params import VP
from frabs.vehicle.states import S

#: [s] preview time: the aim point lies this far ahead at the car's speed (MacAdam 1981).
PREVIEW_TIME = 1.0
#: [m] least preview distance (at walking pace the aim point stays ahead of the car).
PREVIEW_MIN = 5.0
#: [rad] largest steer at the ground: about 90 deg at the hand wheel through a 15:1
#: steering ratio (assumption), ample for a straight-line correction.
STEER_MAX = 0.1
#: [rad/s] fastest steer rate at the ground: about 500 deg/s at the hand wheel through
#: 15:1 (assumption: a driver's quick correction; ISO 7401's step inputs ask 200-500 deg/s).
STEER_RATE = 0.6


@nb.njit(cache=True)
def lane_steer(vp, x, previous, dt):
    """Steering demand at the ground [rad] that keeps the lane y = 0, from the car's pose
    (true states: the driver sees the road) and the last demand ``previous`` [rad], ``dt``
    [s] ago."""
    preview = max(PREVIEW_MIN, PREVIEW_TIME * max(x[S.VX], 0.0))
    dy = -x[S.Y]  # aim point (x + preview, 0) relative to the centre of mass
    c = math.cos(x[S.YAW])
    s = math.sin(x[S.YAW])
    lateral = -preview * s + dy * c  # the aim point in the body frame, to the left
    curvature = 2.0 * lateral / (preview * preview + dy * dy)
    wanted = math.atan(vp[VP.WHEELBASE] * curvature)
    wanted = min(STEER_MAX, max(-STEER_MAX, wanted))
    step = STEER_RATE * dt
    return min(previous + step, max(previous - step, wanted))
