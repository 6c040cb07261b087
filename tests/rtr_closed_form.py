"""The RTR's dynamics in closed form (paper eqs. 56-59), with the M23/C23 correction.

The paper prints M23 = m3 l2 l3 cos(t3)/2 and C23 = -t3' m3 l2 l3 sin(t3)/2; the factor l2
is stray (M23 must have units of kg m, as M22 is kg and M33 kg m^2): the correct entries,
which follow from the kinetic energy of rod 3 and from the Christoffel symbols of M, are
M23 = m3 l3 cos(t3)/2 and C23 = -t3' m3 l3 sin(t3)/2.
"""

from math import cos, sin

import numpy as np

L2, L3, M2, M3, G = 0.9, 1.0, 20.0, 20.0, 9.81


def mass_matrix(q):
    c3 = cos(q[2])
    m11 = M2 * L2**2 / 3 + M3 * (L2**2 + L3**2 * c3**2 / 3 + L2 * L3 * c3)
    m23 = 0.5 * M3 * L3 * c3  # corrected: the paper has an extra factor l2
    return np.array([[m11, 0, 0], [0, M2 + M3, m23], [0, m23, M3 * L3**2 / 3]])


def coriolis_matrix(q, v):
    s3, c3 = sin(q[2]), cos(q[2])
    h = 0.5 * M3 * L2 * L3 * s3 + M3 * L3**2 * s3 * c3 / 3
    c23 = -0.5 * v[2] * M3 * L3 * s3  # corrected: the paper has an extra factor l2
    return np.array([[-v[2] * h, 0, -v[0] * h], [0, 0, c23], [v[0] * h, 0, 0]])


def gravity(q):
    return np.array([0.0, (M2 + M3) * G, 0.5 * G * M3 * L3 * cos(q[2])])


def position(q):
    rho = L3 * cos(q[2]) + L2
    return np.array([cos(q[0]) * rho, sin(q[0]) * rho, L3 * sin(q[2]) + q[1]])


def jacobian(q):
    s1, c1, s3, c3 = sin(q[0]), cos(q[0]), sin(q[2]), cos(q[2])
    rho = L3 * c3 + L2
    return np.array([[-s1 * rho, 0, -c1 * s3 * L3], [c1 * rho, 0, -s1 * s3 * L3], [0, 1, c3 * L3]])
