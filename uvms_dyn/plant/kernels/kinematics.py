"""Chain kinematics of a tree of 1-DOF joints: world poses, LOCAL twists, J̇q̇, LOCAL Jacobians.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from uvms_dyn.plant.kernels.spatial import cross


@njit(cache=True)
def chain_kinematics(chain, tree, q, v, nv):
    """World poses, LOCAL twists, bias accelerations J̇q̇ and LOCAL Jacobians of every joint.

    Args:
        chain: Packed joint placements and axes, shape (n, 16).
        tree: Parent and velocity index per joint, shape (n, 2).
        q: Joint positions [rad | m], shape (nv,).
        v: Joint velocities [rad/s | m/s], shape (nv,).
        nv: Number of velocity coordinates.

    Returns:
        rotation (n, 3, 3) world-from-joint, position (n, 3) [m] in the world,
        twist (n, 6) = J q̇, bias (n, 6) = J̇ q̇ (both LOCAL), jacobian (n, 6, nv) LOCAL.
    """
    n = chain.shape[0]
    rotation = np.zeros((n, 3, 3))
    position = np.zeros((n, 3))
    twist = np.zeros((n, 6))
    bias = np.zeros((n, 6))
    jacobian = np.zeros((n, 6, nv))
    rel = np.empty((3, 3))
    for j in range(n):
        parent = tree[j, 0]
        k = tree[j, 1]
        a0, a1, a2 = chain[j, 12], chain[j, 13], chain[j, 14]
        revolute = chain[j, 15] == 0.0
        qj = q[k]
        qd = v[k]
        t0, t1, t2 = chain[j, 9], chain[j, 10], chain[j, 11]
        if revolute:
            # R_rel = R0 · exp(S(a) q), Rodrigues
            s = np.sin(qj)
            c1 = 1.0 - np.cos(qj)
            e00 = 1.0 - c1 * (a1 * a1 + a2 * a2)
            e11 = 1.0 - c1 * (a0 * a0 + a2 * a2)
            e22 = 1.0 - c1 * (a0 * a0 + a1 * a1)
            e01 = -s * a2 + c1 * a0 * a1
            e10 = s * a2 + c1 * a0 * a1
            e02 = s * a1 + c1 * a0 * a2
            e20 = -s * a1 + c1 * a0 * a2
            e12 = -s * a0 + c1 * a1 * a2
            e21 = s * a0 + c1 * a1 * a2
            for r in range(3):
                b0, b1, b2 = chain[j, 3 * r], chain[j, 3 * r + 1], chain[j, 3 * r + 2]
                rel[r, 0] = b0 * e00 + b1 * e10 + b2 * e20
                rel[r, 1] = b0 * e01 + b1 * e11 + b2 * e21
                rel[r, 2] = b0 * e02 + b1 * e12 + b2 * e22
        else:
            for r in range(3):
                for c in range(3):
                    rel[r, c] = chain[j, 3 * r + c]
            t0 += (chain[j, 0] * a0 + chain[j, 1] * a1 + chain[j, 2] * a2) * qj
            t1 += (chain[j, 3] * a0 + chain[j, 4] * a1 + chain[j, 5] * a2) * qj
            t2 += (chain[j, 6] * a0 + chain[j, 7] * a1 + chain[j, 8] * a2) * qj
        if parent < 0:
            for r in range(3):
                for c in range(3):
                    rotation[j, r, c] = rel[r, c]
            position[j, 0], position[j, 1], position[j, 2] = t0, t1, t2
        else:
            for r in range(3):
                for c in range(3):
                    rotation[j, r, c] = (
                        rotation[parent, r, 0] * rel[0, c]
                        + rotation[parent, r, 1] * rel[1, c]
                        + rotation[parent, r, 2] * rel[2, c]
                    )
                position[j, r] = position[parent, r] + (
                    rotation[parent, r, 0] * t0
                    + rotation[parent, r, 1] * t1
                    + rotation[parent, r, 2] * t2
                )
            # X_rel applied to the parent's twist, bias and Jacobian columns:
            # ω' = Rᵀω, v' = Rᵀ(v + ω × t)
            for col in range(nv + 2):
                if col < nv:
                    src0 = jacobian[parent, 0, col]
                    src1 = jacobian[parent, 1, col]
                    src2 = jacobian[parent, 2, col]
                    src3 = jacobian[parent, 3, col]
                    src4 = jacobian[parent, 4, col]
                    src5 = jacobian[parent, 5, col]
                elif col == nv:
                    src0, src1, src2 = twist[parent, 0], twist[parent, 1], twist[parent, 2]
                    src3, src4, src5 = twist[parent, 3], twist[parent, 4], twist[parent, 5]
                else:
                    src0, src1, src2 = bias[parent, 0], bias[parent, 1], bias[parent, 2]
                    src3, src4, src5 = bias[parent, 3], bias[parent, 4], bias[parent, 5]
                w0, w1, w2 = cross(src3, src4, src5, t0, t1, t2)
                u0, u1, u2 = src0 + w0, src1 + w1, src2 + w2
                o0 = rel[0, 0] * src3 + rel[1, 0] * src4 + rel[2, 0] * src5
                o1 = rel[0, 1] * src3 + rel[1, 1] * src4 + rel[2, 1] * src5
                o2 = rel[0, 2] * src3 + rel[1, 2] * src4 + rel[2, 2] * src5
                l0 = rel[0, 0] * u0 + rel[1, 0] * u1 + rel[2, 0] * u2
                l1 = rel[0, 1] * u0 + rel[1, 1] * u1 + rel[2, 1] * u2
                l2 = rel[0, 2] * u0 + rel[1, 2] * u1 + rel[2, 2] * u2
                if col < nv:
                    jacobian[j, 0, col], jacobian[j, 1, col], jacobian[j, 2, col] = l0, l1, l2
                    jacobian[j, 3, col], jacobian[j, 4, col], jacobian[j, 5, col] = o0, o1, o2
                elif col == nv:
                    twist[j, 0], twist[j, 1], twist[j, 2] = l0, l1, l2
                    twist[j, 3], twist[j, 4], twist[j, 5] = o0, o1, o2
                else:
                    bias[j, 0], bias[j, 1], bias[j, 2] = l0, l1, l2
                    bias[j, 3], bias[j, 4], bias[j, 5] = o0, o1, o2
        # own joint: S q̇ added to the twist, ν × (S q̇) to the bias, S to the Jacobian
        if revolute:
            jacobian[j, 3, k] += a0
            jacobian[j, 4, k] += a1
            jacobian[j, 5, k] += a2
            twist[j, 3] += a0 * qd
            twist[j, 4] += a1 * qd
            twist[j, 5] += a2 * qd
            # [v; ω] × [0; a q̇] = [v × a q̇; ω × a q̇]
            c0, c1_, c2 = cross(twist[j, 0], twist[j, 1], twist[j, 2], a0 * qd, a1 * qd, a2 * qd)
            d0, d1, d2 = cross(twist[j, 3], twist[j, 4], twist[j, 5], a0 * qd, a1 * qd, a2 * qd)
            bias[j, 0] += c0
            bias[j, 1] += c1_
            bias[j, 2] += c2
            bias[j, 3] += d0
            bias[j, 4] += d1
            bias[j, 5] += d2
        else:
            jacobian[j, 0, k] += a0
            jacobian[j, 1, k] += a1
            jacobian[j, 2, k] += a2
            twist[j, 0] += a0 * qd
            twist[j, 1] += a1 * qd
            twist[j, 2] += a2 * qd
            # [v; ω] × [a q̇; 0] = [ω × a q̇; 0]
            c0, c1_, c2 = cross(twist[j, 3], twist[j, 4], twist[j, 5], a0 * qd, a1 * qd, a2 * qd)
            bias[j, 0] += c0
            bias[j, 1] += c1_
            bias[j, 2] += c2
    return rotation, position, twist, bias, jacobian
