#!/usr/bin/python3
"""Relative L2 difference of the phi datasets of HDF5 files against a reference.
Usage: tools/compare_phi.py reference.h5 run1.h5 [run2.h5 ...]"""
import sys

import h5py
import numpy as np


def load(path):
    with h5py.File(path, "r") as f:
        return np.asarray(f["phi"]).ravel()


ref = load(sys.argv[1])
for path in sys.argv[2:]:
    phi = load(path)
    print(f"{path}: relative L2 error {np.linalg.norm(phi - ref) / np.linalg.norm(ref):.3e}")
