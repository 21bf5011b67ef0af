#!/usr/bin/env python3
"""Max deviation of x and x_hat between two closed-loop CSVs (columns t, x1, x2, x1_hat, x2_hat,
...: the references' and `tsfmu simulate --csv`'s layout), over the sample times they share.

    compare_csv.py A.csv B.csv   ->   points, max|x_A - x_B|, max|x_hat_A - x_hat_B|
"""
import sys

import numpy as np


def load(path):
    d = np.genfromtxt(path, delimiter=",", names=True)
    n = d.dtype.names
    return d[n[0]], np.column_stack([d[c] for c in n[1:3]]), np.column_stack([d[c] for c in n[3:5]])


def main():
    (ta, xa, ha), (tb, xb, hb) = load(sys.argv[1]), load(sys.argv[2])
    idx = np.minimum(np.searchsorted(ta, tb - 1e-9), len(ta) - 1)
    ok = np.abs(ta[idx] - tb) < 1e-9
    ia = idx[ok]
    ex = np.abs(xa[ia] - xb[ok]).max()
    eh = np.abs(ha[ia] - hb[ok]).max()
    print(f"{sys.argv[1]} vs {sys.argv[2]}: {ok.sum()} points, max|dx| = {ex:.3e}, "
          f"max|dx_hat| = {eh:.3e}")


if __name__ == "__main__":
    main()
