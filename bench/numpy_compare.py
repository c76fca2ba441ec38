#!/usr/bin/env python3
"""Time numpy / scikit-learn on the same data as `sonarmap bench`, and print the ratios.

Not run in CI. Needs numpy and scikit-learn (`pip install numpy scikit-learn`).

    cargo build --release -p sonarmap-cli
    target/release/sonarmap bench --write-data /tmp/sonarmap-bench > /tmp/sonarmap-bench/ours.json
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
        python3 bench/numpy_compare.py /tmp/sonarmap-bench

One thread everywhere (the targets are per core). Both sides are reported twice: wall seconds,
and CPU seconds (ours from `cpu_seconds` in the bench JSON, numpy's from `time.process_time`,
which with one thread is the thread's CPU time). On a shared machine the CPU-time ratio is the
fair one: wall time also counts waiting for a core, and ours and numpy's run at different times.
The numpy PCA is the textbook pipeline:
standardize, Z^T Z / n, eigh. The scikit-learn number is one Lloyd iteration of KMeans with the
given 117 centres (max_iter=1, n_init=1, algorithm="lloyd"), i.e. one assignment-and-update pass.
"""
import json
import os
import sys
import time

import numpy as np


def median_time(f, repeat=5, clock=time.perf_counter):
    ts = []
    for _ in range(repeat):
        t = clock()
        f()
        ts.append(clock() - t)
    ts.sort()
    return ts[len(ts) // 2]


def both(f):
    """(median wall seconds, median CPU seconds)."""
    return median_time(f), median_time(f, clock=time.process_time)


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

    cpu = ours.get("cpu_seconds", {})
    numpy_pca, numpy_pca_cpu = both(pca)
    result = {"numpy_pca_fit_1000000x48": numpy_pca,
              "ours_pca_fit_1000000x48": ours["pca_fit_1000000x48"],
              "pca_speedup": numpy_pca / ours["pca_fit_1000000x48"]}
    if "pca_fit_1000000x48" in cpu:
        result.update({"cpu_numpy_pca_fit_1000000x48": numpy_pca_cpu,
                       "cpu_ours_pca_fit_1000000x48": cpu["pca_fit_1000000x48"],
                       "cpu_pca_speedup": numpy_pca_cpu / cpu["pca_fit_1000000x48"]})
    try:
        from sklearn.cluster import KMeans

        def lloyd():
            KMeans(n_clusters=117, init=c, n_init=1, max_iter=1, algorithm="lloyd", tol=0).fit(s)

        sk, sk_cpu = both(lloyd)
        key = "isodata_pass_1000000x10x117"
        result.update({"sklearn_lloyd_pass_1000000x10x117": sk,
                       "ours_" + key: ours[key],
                       "isodata_pass_speedup": sk / ours[key]})
        if key in cpu:
            result.update({"cpu_sklearn_lloyd_pass_1000000x10x117": sk_cpu,
                           "cpu_ours_" + key: cpu[key],
                           "cpu_isodata_pass_speedup": sk_cpu / cpu[key]})
    except ImportError:
        result["sklearn"] = "not installed"
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    folder = sys.argv[1] if len(sys.argv) > 1 else "/tmp/sonarmap-bench"
    try:
        # The environment variables do not reach every BLAS build; threadpoolctl (a
        # scikit-learn dependency) enforces one thread, so process_time is one thread's CPU.
        from threadpoolctl import threadpool_limits
        with threadpool_limits(limits=1):
            main(folder)
    except ImportError:
        main(folder)
