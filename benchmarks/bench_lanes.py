"""What running several runs at once in SIMD lanes would buy: the loop's two largest kernels, lane-wise.

Run as ``python benchmarks/bench_lanes.py [--lanes W]`` after ``pip install .``.  A script, not a
test: it never asserts on a time.  A measured lead for the one change that could take a reproduction
under the floor of ``benchmarks/bench_floor.py`` without changing a byte of its outputs (docs/guide/speed.md,
"What is still slow"); etzd does not run this way.

The kernels here are ``etzd._core.kinematics.legs_into`` (paper Jacobian) and ``lu6_into`` written for
``W`` poses or matrices at once, the lane index last so that the compiler can put the lanes of one
operation in one vector instruction.  They do the same IEEE operations in the same order per lane, so
they must give the scalar kernels' bits: printed as a check over the poses of an 8 s run.  The
trigonometry stays scalar (glibc's vector ``sin``/``cos`` are not its scalar ones); the LU's pivot
search and row swaps stay per lane, its elimination is lane-wise with the scalar kernel's skip of a
zero multiplier as a select.  Printed: ns per pose (or matrix), scalar and lane-wise, medians of 31
alternated passes in one process, and the median of their ratios.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np

import etzd
from etzd._core import kinematics as K
from etzd._core.jit import njit
from etzd._core.layout import OFF_A, OFF_B, OFF_C


@njit(nrt=False)
def legs_lanes(model, poses, R, lv, lens, A):
    """``legs_into`` (paper Jacobian) of ``poses`` (6, W) into ``R`` (9, W), ``lv`` (6, 3, W), ``lens`` (6, W),
    ``A`` (6, 6, W)."""
    width = poses.shape[1]
    for r in range(width):
        cf, sf = math.cos(poses[3, r]), math.sin(poses[3, r])
        ct, st = math.cos(poses[4, r]), math.sin(poses[4, r])
        cp, sp = math.cos(poses[5, r]), math.sin(poses[5, r])
        R[0, r] = cp * ct
        R[1, r] = cp * st * sf - sp * cf
        R[2, r] = cp * st * cf + sp * sf
        R[3, r] = sp * ct
        R[4, r] = sp * st * sf + cp * cf
        R[5, r] = sp * st * cf - cp * sf
        R[6, r] = -st
        R[7, r] = ct * sf
        R[8, r] = ct * cf
    c0, c1, c2 = model[OFF_C], model[OFF_C + 1], model[OFF_C + 2]
    for i in range(6):
        bx, by, bz = model[OFF_B + 3 * i], model[OFF_B + 3 * i + 1], model[OFF_B + 3 * i + 2]
        ax, ay, az = model[OFF_A + 3 * i], model[OFF_A + 3 * i + 1], model[OFF_A + 3 * i + 2]
        for r in range(width):
            px = R[0, r] * bx + R[1, r] * by + R[2, r] * bz
            py = R[3, r] * bx + R[4, r] * by + R[5, r] * bz
            pz = R[6, r] * bx + R[7, r] * by + R[8, r] * bz
            lx = (c0 + poses[0, r]) + px - ax
            ly = (c1 + poses[1, r]) + py - ay
            lz = (c2 + poses[2, r]) + pz - az
            lv[i, 0, r], lv[i, 1, r], lv[i, 2, r] = lx, ly, lz
            length = math.sqrt(lx * lx + ly * ly + lz * lz)
            lens[i, r] = length
            inv = 1.0 / length
            A[i, 0, r], A[i, 1, r], A[i, 2, r] = lx * inv, ly * inv, lz * inv
            A[i, 3, r] = (py * lz - pz * ly) * inv
            A[i, 4, r] = (pz * lx - px * lz) * inv
            A[i, 5, r] = (px * ly - py * lx) * inv


@njit(nrt=False)
def lu_lanes(A, LU, piv, scale):
    """``lu6_into`` of ``A`` (6, 6, W) into ``LU`` (6, 6, W) and ``piv`` (6, W); the number of singular lanes."""
    width = A.shape[2]
    for r in range(width):
        scale[r] = 0.0
    for i in range(6):
        for j in range(6):
            for r in range(width):
                LU[i, j, r] = A[i, j, r]
                if abs(A[i, j, r]) > scale[r]:
                    scale[r] = abs(A[i, j, r])
    singular = 0
    for col in range(6):
        for r in range(width):
            p = col
            big = abs(LU[col, col, r])
            for q in range(col + 1, 6):
                if abs(LU[q, col, r]) > big:
                    big = abs(LU[q, col, r])
                    p = q
            if not big > 1e-14 * scale[r]:
                singular += 1
            piv[col, r] = p
            if p != col:
                for j in range(6):
                    swap = LU[col, j, r]
                    LU[col, j, r] = LU[p, j, r]
                    LU[p, j, r] = swap
        for q in range(col + 1, 6):
            for r in range(width):
                LU[q, col, r] = LU[q, col, r] * (1.0 / LU[col, col, r])
            for j in range(col + 1, 6):
                for r in range(width):
                    f = LU[q, col, r]
                    x = LU[q, j, r] - f * LU[col, j, r]
                    LU[q, j, r] = x if f != 0.0 else LU[q, j, r]
    return singular


@njit()
def _legs_scalar(model, poses, lv, lens, A):
    R = np.empty((3, 3))
    for m in range(poses.shape[0]):
        K.legs_into(model, poses[m], R, lv[m], lens[m], A[m], np.int64(0))


@njit()
def _legs_blocks(model, blocks, R, lv, lens, A):
    for m in range(blocks.shape[0]):
        legs_lanes(model, blocks[m], R, lv[m], lens[m], A[m])


@njit()
def _lu_scalar(A, LU, piv):
    for m in range(A.shape[0]):
        K.lu6_into(A[m], LU[m], piv[m])


@njit()
def _lu_blocks(A, LU, piv, scale):
    for m in range(A.shape[0]):
        lu_lanes(A[m], LU[m], piv[m], scale)


def _lanes(a: np.ndarray, width: int) -> np.ndarray:
    """(M, ...) rows as blocks of ``width`` with the lane index last: (M / width, ..., width)."""
    blocks = a.reshape(a.shape[0] // width, width, *a.shape[1:])
    return np.ascontiguousarray(np.moveaxis(blocks, 1, -1))


def _compare(scalar, lanes, count: int, rounds: int = 31) -> tuple[float, float, float]:
    """Medians of ``rounds`` passes of each, alternated (this machine has slow phases of seconds), ns per
    item, and the median of the rounds' ratios scalar / lanes."""
    for _ in range(3):
        scalar()
        lanes()
    times = []
    for _ in range(rounds):
        pair = []
        for fn in (scalar, lanes):
            start = time.perf_counter()
            fn()
            pair.append(1e9 * (time.perf_counter() - start) / count)
        times.append(pair)
    one, two = zip(*times, strict=True)
    return statistics.median(one), statistics.median(two), statistics.median(a / b for a, b in times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, default=4, help="poses computed at once (default 4)")
    width = parser.parse_args(argv).lanes
    result = etzd.RunConfig("rhomboid", "etzd", 50.0, 15.0).run()
    model = np.array(result.platform.model)
    m = result.pose_actual.shape[0] // width * width
    poses = np.ascontiguousarray(result.pose_actual[:m])
    lv, lens, A = np.empty((m, 6, 3)), np.empty((m, 6)), np.empty((m, 6, 6))
    lanes = (np.empty((m // width, 6, 3, width)), np.empty((m // width, 6, width)), np.empty((m // width, 6, 6, width)))
    blocks, R = _lanes(poses, width), np.empty((9, width))
    scalar_ns, lane_ns, ratio = _compare(
        lambda: _legs_scalar(model, poses, lv, lens, A), lambda: _legs_blocks(model, blocks, R, *lanes), m
    )
    same = all(np.array_equal(_lanes(a, width), b) for a, b in zip((lv, lens, A), lanes, strict=True))
    print(f"{width} lanes, the {m} poses of an 8 s run:")
    print(f"  legs_into (a pose): scalar {scalar_ns:6.1f} ns, lanes {lane_ns:6.1f} ns, {ratio:.2f}x; same bits: {same}")
    LU, piv = np.empty((m, 6, 6)), np.empty((m, 6))
    lanes_lu, lanes_piv, scale = np.empty((m // width, 6, 6, width)), np.empty((m // width, 6, width)), np.empty(width)
    blocks_A = _lanes(A, width)
    scalar_ns, lane_ns, ratio = _compare(
        lambda: _lu_scalar(A, LU, piv), lambda: _lu_blocks(blocks_A, lanes_lu, lanes_piv, scale), m
    )
    same = np.array_equal(_lanes(LU, width), lanes_lu) and np.array_equal(_lanes(piv, width), lanes_piv)
    print(f"  6x6 LU (a matrix):  scalar {scalar_ns:6.1f} ns, lanes {lane_ns:6.1f} ns, {ratio:.2f}x; same bits: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
