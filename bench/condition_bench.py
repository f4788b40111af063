"""What a condition report costs, one core: its alignment (the references screened, turned and
rolled) and its evidence (visibility ray casts, per-component distances, pits), apart.

Episodes: the default planner with its own stop on the first held-out parts of the returns
suite's ``damaged`` condition (``agents.evaluation.condition_samples``), then each episode's
report timed ``--repeat`` times after one warm-up report. Median and p95 over all reports.

    .venv/bin/python bench/condition_bench.py [--parts 4] [--repeat 3]

No target is set for it (issue 34); the service makes one report at a time per worker.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from agents.evaluation.condition_samples import play_episodes
from agents.inspection import ConditionEstimator
from agents.inspection.alignment import align
from agents.inspection.condition import clamping_rotations
from agents.inspection.evidence import component_evidence


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    estimator = ConditionEstimator.default()
    episodes = list(play_episodes(["damaged"], args.parts, "heldout"))
    estimator.report(episodes[0].cloud, list(episodes[0].T_object_scans))  # warm-up
    total, aligned, evidence = [], [], []
    for ep in episodes:
        cloud, poses = ep.cloud.astype(np.float64), list(ep.T_object_scans)
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            alignments = align(estimator.atlas, cloud, clamping_rotations(estimator.prior, cloud),
                               estimator.align_config)[: estimator.references]  # fmt: skip
            t1 = time.perf_counter()
            for a in alignments:
                component_evidence(estimator.atlas.references[a.reference], a, cloud, poses,
                                   estimator.camera, estimator.evidence_config)  # fmt: skip
            t2 = time.perf_counter()
            estimator.report(cloud, poses)
            total.append(time.perf_counter() - t2)
            aligned.append(t1 - t0)
            evidence.append(t2 - t1)
    print(f"{len(total)} reports of {len(episodes)} parts ({len(cloud)} voxels in the last)")
    for name, values in (("report", total), ("alignment", aligned), ("evidence", evidence)):
        ms = 1e3 * np.asarray(values)
        print(f"{name:10s} median {np.median(ms):7.0f} ms   p95 {np.percentile(ms, 95):7.0f} ms")


if __name__ == "__main__":
    main()
