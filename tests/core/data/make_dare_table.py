#!/usr/bin/python3
"""Reference gains for tests/core/riccati_test.cc, from SciPy's solve_discrete_are.

Made once with Debian's python3-scipy (1.10) by:
    /usr/bin/python3 tests/core/data/make_dare_table.py > tests/core/data/dare_scipy.csv
Each row: v theta dt, Q (9, row-major), R (4), then SciPy's K (6) and P (9).
"""
import numpy as np
from scipy.linalg import solve_discrete_are

rng = np.random.default_rng(20261214)


def linearize(v, theta, dt):
    a = np.array([[1, 0, -v * np.sin(theta) * dt], [0, 1, v * np.cos(theta) * dt], [0, 0, 1.0]])
    b = np.array([[np.cos(theta) * dt, 0], [np.sin(theta) * dt, 0], [0, dt]])
    return a, b


def random_q():
    kind = rng.integers(3)
    if kind == 0:  # diagonal, x and y alike
        q = np.diag([1.0, 1.0, 1.0]) * 10 ** rng.uniform(-1, 2)
        q[2, 2] = 10 ** rng.uniform(-1, 2)
        return q
    if kind == 1:  # diagonal, x and y apart
        return np.diag(10 ** rng.uniform(-1, 2, size=3))
    m = rng.normal(size=(3, 3))  # full, positive definite
    return m @ m.T + np.diag(10 ** rng.uniform(-1, 1, size=3))


def random_r():
    if rng.integers(2) == 0:
        return np.diag(10 ** rng.uniform(-1, 2, size=2))
    m = rng.normal(size=(2, 2))
    return m @ m.T + np.diag(10 ** rng.uniform(-1, 1, size=2))


rows = []
speeds = [0.3, -0.3, 1.0, -0.8, 0.05, 2.0]
for i in range(60):
    v = speeds[i] if i < len(speeds) else rng.uniform(-2, 2)
    theta = rng.uniform(-np.pi, np.pi)
    dt = [0.05, 0.05, 0.05, 0.01, 0.1][i % 5]
    q, r = random_q(), random_r()
    a, b = linearize(v, theta, dt)
    p = solve_discrete_are(a, b, q, r)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    rows.append([v, theta, dt, *q.ravel(), *r.ravel(), *k.ravel(), *p.ravel()])

print("# v,theta,dt,q11..q33,r11..r22,k11..k23,p11..p33 -- see make_dare_table.py")
for row in rows:
    print(",".join(repr(float(x)) for x in row))
