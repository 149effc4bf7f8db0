#!/usr/bin/python3
"""Reference gains for tests/core/lqi_test.cc, from SciPy's solve_discrete_are on the
5-state augmented model of core/include/ddrive/core/lqi.h.

Made once with Debian's python3-scipy (1.10) by:
    /usr/bin/python3 tests/core/data/make_lqi_table.py > tests/core/data/lqi_scipy.csv
Each row: v theta dt, Q (9, row-major), R (4), q_along q_cross, then SciPy's K (10) and P (25).
"""
import numpy as np
from scipy.linalg import solve_discrete_are

rng = np.random.default_rng(20261216)


def augmented(v, theta, dt):
    c, s = np.cos(theta), np.sin(theta)
    a = np.zeros((5, 5))
    a[:3, :3] = [[1, 0, -v * s * dt], [0, 1, v * c * dt], [0, 0, 1.0]]
    a[3, :2] = [dt * c, dt * s]
    a[4, :2] = [-dt * s, dt * c]
    a[3, 3] = a[4, 4] = 1.0
    b = np.zeros((5, 2))
    b[:3] = [[c * dt, 0], [s * dt, 0], [0, dt]]
    return a, b


def random_q():
    kind = rng.integers(3)
    if kind == 0:  # diagonal, x and y alike: the solver's decoupled path
        q = np.diag([1.0, 1.0, 1.0]) * 10 ** rng.uniform(-1, 2)
        q[2, 2] = 10 ** rng.uniform(-1, 2)
        return q
    if kind == 1:  # diagonal, x and y apart: the general 5-state path
        return np.diag(10 ** rng.uniform(-1, 2, size=3))
    m = rng.normal(size=(3, 3))  # full, positive definite
    return m @ m.T + np.diag(10 ** rng.uniform(-1, 1, size=3))


def random_r():
    if rng.integers(2) == 0:
        return np.diag(10 ** rng.uniform(-1, 2, size=2))
    m = rng.normal(size=(2, 2))
    return m @ m.T + np.diag(10 ** rng.uniform(-1, 1, size=2))


rows = []
speeds = [0.3, -0.3, 1.0, 0.2, 0.05, 2.0]
for i in range(40):
    v = speeds[i] if i < len(speeds) else rng.uniform(-2, 2)
    theta = rng.uniform(-np.pi, np.pi)
    dt = [0.05, 0.05, 0.05, 0.01, 0.1][i % 5]
    q3, r = random_q(), random_r()
    qi = 10 ** rng.uniform(-1, 1, size=2)
    q = np.zeros((5, 5))
    q[:3, :3] = q3
    q[3, 3], q[4, 4] = qi
    a, b = augmented(v, theta, dt)
    p = solve_discrete_are(a, b, q, r)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    rows.append([v, theta, dt, *q3.ravel(), *r.ravel(), *qi, *k.ravel(), *p.ravel()])

print("# v,theta,dt,q11..q33,r11..r22,qz_along,qz_cross,k11..k25,p11..p55 -- see make_lqi_table.py")
for row in rows:
    print(",".join(repr(float(x)) for x in row))
