#!/usr/bin/python3
"""Peer for BM_GainRotated: SciPy's solve_discrete_are plus the gain, on the same problem
(V = 0.3 m/s, random theta, Q = I, R = I, dt = 0.05 s). Prints the median in microseconds."""
import statistics
import sys
import timeit

import numpy as np
from scipy.linalg import solve_discrete_are

rng = np.random.default_rng(3)
thetas = rng.uniform(-3.14, 3.14, size=1024)
q, r, dt, v = np.eye(3), np.eye(2), 0.05, float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
state = {"i": 0}


def gain():
    theta = thetas[state["i"] & 1023]
    state["i"] += 1
    a = np.array([[1, 0, -v * np.sin(theta) * dt], [0, 1, v * np.cos(theta) * dt], [0, 0, 1.0]])
    b = np.array([[np.cos(theta) * dt, 0], [np.sin(theta) * dt, 0], [0, dt]])
    p = solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


runs = [timeit.timeit(gain, number=200) / 200 * 1e6 for _ in range(7)]
print(f"{statistics.median(runs):.1f}")
