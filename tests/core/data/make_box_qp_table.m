% Reference solutions for tests/core/box_qp_test.cc, from Octave's qp.
%
% Made once with Debian's octave (7.3) by:
%     octave-cli tests/core/data/make_box_qp_table.m > tests/core/data/box_qp_octave.csv
%
% The problems are not stored: this script and box_qp_test.cc both draw them from the same
% 32-bit linear congruential generator, computed exactly in doubles here and in uint32_t there
% (1664525 * s + 1013904223 < 2^53, so every step is exact), so the two see the same numbers.
%
% Problem p (0-based) of the 1,110: seed 12345 + 7919 p; size n = 2 + mod(p, 39) for p < 900
% (2..40), n = 40 for 900 <= p < 1100 (a 20-step horizon of two wheel speeds), n = 200 after.
% Draws, in order: kind (< 0.5: dense, else integrator-like), d, then M row by row (n x n),
% then z (n), then lo (n), then hi (n):
%   dense:       M(i, j) = u(-1, 1),                      H = M' M / n + d I, d = u(0.01, 1)
%   integrator:  M(i, j) = u(0.5, 1.5) for i >= j else 0, H = M' M / n + d I, d = u(0.001, 0.1)
%   z = u(-3, 3), g = -H z (the unconstrained minimizer is z), lo = -u(0.2, 2), hi = u(0.2, 2).
% Each row: p, n, Octave's info (0: converged), the active set (L at the lower bound, U at the
% upper, - free), then Octave's x (n values).
1;

function [r, s] = draw(s, a, b)
  s = mod(1664525 * s + 1013904223, 4294967296);
  r = a + (b - a) * ((s + 0.5) / 4294967296);
end

function [h, g, lo, hi] = problem(p)
  s = 12345 + 7919 * p;
  if p < 900
    n = 2 + mod(p, 39);
  elseif p < 1100
    n = 40;
  else
    n = 200;
  end
  [kind, s] = draw(s, 0, 1);
  m = zeros(n, n);
  if kind < 0.5
    [d, s] = draw(s, 0.01, 1);
    for i = 1:n
      for j = 1:n
        [m(i, j), s] = draw(s, -1, 1);
      end
    end
  else
    [d, s] = draw(s, 0.001, 0.1);
    for i = 1:n
      for j = 1:n
        if i >= j
          [m(i, j), s] = draw(s, 0.5, 1.5);
        end
      end
    end
  end
  z = zeros(n, 1); lo = zeros(n, 1); hi = zeros(n, 1);
  for i = 1:n
    [z(i), s] = draw(s, -3, 3);
  end
  for i = 1:n
    [lo(i), s] = draw(s, 0.2, 2);
  end
  for i = 1:n
    [hi(i), s] = draw(s, 0.2, 2);
  end
  lo = -lo;
  h = m' * m / n + d * eye(n);
  h = 0.5 * (h + h');
  g = -h * z;
end

worst = 0;
for p = 0:1109
  [h, g, lo, hi] = problem(p);
  n = numel(g);
  [x, obj, info, lambda] = qp(zeros(n, 1), h, g, [], [], lo, hi, optimset("MaxIter", 2000));
  x = min(max(x, lo), hi);
  grad = h * x + g;
  worst = max(worst, norm(x - min(max(x - grad, lo), hi), Inf));
  flags = repmat('-', 1, n);
  flags(abs(x - lo) <= 1e-9 * max(1, abs(lo))) = 'L';
  flags(abs(x - hi) <= 1e-9 * max(1, abs(hi))) = 'U';
  printf("%d,%d,%d,%s", p, n, info.info, flags);
  printf(",%.17g", x);
  printf("\n");
end
fprintf(stderr, "worst KKT residual of Octave's solutions: %g\n", worst);
