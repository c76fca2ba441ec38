#!/usr/bin/env python3
"""Time numpy / scikit-learn on the same data as `sonarmap bench`, and print the ratios.

Not run in CI. Needs numpy and scikit-learn (`pip install numpy scikit-learn`).

    cargo build --release -p sonarmap-cli
    target/release/sonarmap bench --write-data /tmp/sonarmap-bench > /tmp/sonarmap-bench/ours.json
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
        python3 bench/numpy_compare.py /tmp/sonarmap-bench

One thread everywhere (the targets are per core). The numpy PCA is the textbook pipeline:
standardize, Z^T Z / n, eigh. The scikit-learn number is one Lloyd iteration of KMeans with the
given 117 centres (max_iter=1, n_init=1, algorithm="lloyd"), i.e. one assignment-and-update pass.
"""
import json
import os
import sys
import time

import numpy as np


def median_time(f, repeat=5):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2]


def main(folder):
    ours = json.load(open(os.path.join(folder, "ours.json")))
    n = 1_000_000
    x = np.fromfile(os.path.join(folder, f"sequences_{n}x48.f64"), dtype="<f8").reshape(n, 48)
    s = np.fromfile(os.path.join(folder, f"scores_{n}x10.f64"), dtype="<f8").reshape(n, 10)
    c = np.fromfile(os.path.join(folder, "centres_117x10.f64"), dtype="<f8").reshape(117, 10)

    def pca():
        z = (x - x.mean(axis=0)) / x.std(axis=0)
        r = z.T @ z / n
        return np.linalg.eigh(r)

    numpy_pca = median_time(pca)
    result = {"numpy_pca_fit_1000000x48": numpy_pca,
              "ours_pca_fit_1000000x48": ours["pca_fit_1000000x48"],
              "pca_speedup": numpy_pca / ours["pca_fit_1000000x48"]}
    try:
        from sklearn.cluster import KMeans

        def lloyd():
            KMeans(n_clusters=117, init=c, n_init=1, max_iter=1, algorithm="lloyd", tol=0).fit(s)

        sk = median_time(lloyd)
        result.update({"sklearn_lloyd_pass_1000000x10x117": sk,
                       "ours_isodata_pass_1000000x10x117": ours["isodata_pass_1000000x10x117"],
                       "isodata_pass_speedup": sk / ours["isodata_pass_1000000x10x117"]})
    except ImportError:
        result["sklearn"] = "not installed"
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/sonarmap-bench")
