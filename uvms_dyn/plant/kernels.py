"""Compiled inner loops of the plant: chain kinematics, per-link hydrodynamics, actuators.

Why numba. One plant evaluation needs, per link, a handful of 3-vector cross
products and 6×6 products, the Jacobian congruence Σ JᵢᵀM_A,iJᵢ and a 5–9 DOF
Cholesky solve. In numpy each of these small operations costs ~1 µs of
interpreter and dispatch overhead (``np.cross`` ~10 µs), so a vectorised numpy
plant came to ~300 µs per forward dynamics, ~130× ``pin.aba``; reading the
joint placements out of ``pin.Data`` alone costs ~9 µs. Compiled, the same
arithmetic is ~1–3 µs. numba compiles plain Python/numpy loops in place
(no build step, no C++ bindings to maintain, already a dependency of the
project), and ``cache=True`` stores the machine code next to this module so
that only the first run after a change pays the compile time. The signatures
are deliberately simple (C- or F-ordered float64/int64 arrays and floats) so
that each function compiles once.

Rigid-body terms (M_RB, C q̇ + g) come from Pinocchio; everything here takes
them as inputs. The serial-chain (or tree) kinematics are recomputed here from
the joint placements and axes packed once by :func:`uvms_dyn.plant.dynamics.chain_layout`;
the link parameters are packed by :func:`uvms_dyn.plant.hydro.link_table`.

Layouts (n joints, nl hydrodynamic links, ns strips):

* ``chain``: float (n, 16): parent-frame rotation R₀ (9, row-major),
  translation p₀ (3) [m], unit joint axis a in the joint frame (3), kind
  (0 revolute, 1 prismatic).
* ``tree``: int (n, 2): parent joint index (−1 = the fixed base), velocity index.
* ``link_ints``: int (nl, 3): joint index, first strip, strip count.
* ``link_values``: float (nl, LINK_WIDTH), columns ``LINK_*`` of
  :mod:`uvms_dyn.plant.hydro`: M_A in the joint frame (36), linear damping matrix
  in the joint frame (36), buoyancy ρgV [N], ρgV·r_B [N m] (3), axial drag
  coefficient ½ρC_Dax πr² [kg/m],
  envelope centroid c [m] (3) and unit axis e (3), both in the joint frame.
* ``strips``: float (ns, 2): offset s from the centroid along e [m],
  cross-flow coefficient ½ρC_Dn·2r·ds [kg/m].
* ``actuators``: float (nv, ACTUATOR_WIDTH), see the ``A_*`` offsets.

Frames: twists ν = [v; ω], wrenches w = [f; n], linear first, in each joint's
LOCAL frame; the world frame is the fixed base, z up.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from uvms_dyn.plant.hydro import (
    LINK_ADDED,
    LINK_AXIAL,
    LINK_AXIS,
    LINK_BUOYANCY,
    LINK_BUOYANCY_MOMENT,
    LINK_CENTROID,
    LINK_DAMPING,
)

# actuator columns
A_MODEL = 0  # 0 ideal, 1 lag, 2 valve
A_GAIN = 1  # λ [N m/V]
A_TIME_CONSTANT = 2  # T_s [s]
A_VOLTAGE_MAX = 3  # U_max [V]
A_DEADBAND = 4  # U₀ [V]
A_NO_LOAD_SPEED = 5  # K_v [rad/s]
A_PRESSURE_GAIN = 6  # B_h [N m s/rad]
A_TORQUE_MAX = 7  # τ_max [N m]
A_VISCOUS = 8  # [N m s/rad]
A_COULOMB = 9  # [N m]
A_VELOCITY_SCALE = 10  # [rad/s]
ACTUATOR_WIDTH = 11


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _add_force_cross(nu, f, out):
    """Add ν ×* f = [ω × f; ω × n + v × f] to out (twist ν = [v; ω], wrench f = [f; n])."""
    a0, a1, a2 = _cross(nu[3], nu[4], nu[5], f[0], f[1], f[2])
    n0, n1, n2 = _cross(nu[3], nu[4], nu[5], f[3], f[4], f[5])
    m0, m1, m2 = _cross(nu[0], nu[1], nu[2], f[0], f[1], f[2])
    out[0] += a0
    out[1] += a1
    out[2] += a2
    out[3] += n0 + m0
    out[4] += n1 + m1
    out[5] += n2 + m2


@njit(cache=True)
def force_cross(nu, f):
    """Featherstone's ν ×* f for a twist ν = [v; ω] and a wrench f = [f; n], shape (6,)."""
    out = np.zeros(6)
    _add_force_cross(nu, f, out)
    return out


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
                w0, w1, w2 = _cross(src3, src4, src5, t0, t1, t2)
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
            c0, c1_, c2 = _cross(twist[j, 0], twist[j, 1], twist[j, 2], a0 * qd, a1 * qd, a2 * qd)
            d0, d1, d2 = _cross(twist[j, 3], twist[j, 4], twist[j, 5], a0 * qd, a1 * qd, a2 * qd)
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
            c0, c1_, c2 = _cross(twist[j, 3], twist[j, 4], twist[j, 5], a0 * qd, a1 * qd, a2 * qd)
            bias[j, 0] += c0
            bias[j, 1] += c1_
            bias[j, 2] += c2
    return rotation, position, twist, bias, jacobian


@njit(cache=True)
def _link_wrenches(
    link_ints,
    link_values,
    strips,
    rotation,
    twist,
    bias,
    current,
    out_twist,
    out_added,
    out_drag,
    out_buoyancy,
):
    """Per-link relative twist and hydrodynamic wrenches (LOCAL joint frame), into the outputs.

    ``out_added`` receives w_A = M_A â_r + ν_r ×* (M_A ν_r) (the velocity-dependent
    reaction; the fluid's wrench on the link is −M_A ν̇ − w_A), ``out_drag`` the drag
    wrench w_D and ``out_buoyancy`` the buoyancy wrench w_B, both acting on the link.
    """
    nl = link_ints.shape[0]
    nu_r = np.empty(6)
    acc_r = np.empty(6)
    momentum = np.empty(6)
    for i in range(nl):
        j = link_ints[i, 0]
        rot = rotation[j]
        # current in the joint frame, Rᵀ v_c
        c0 = rot[0, 0] * current[0] + rot[1, 0] * current[1] + rot[2, 0] * current[2]
        c1 = rot[0, 1] * current[0] + rot[1, 1] * current[1] + rot[2, 1] * current[2]
        c2 = rot[0, 2] * current[0] + rot[1, 2] * current[1] + rot[2, 2] * current[2]
        for r in range(6):
            nu_r[r] = twist[j, r]
            acc_r[r] = bias[j, r]
        nu_r[0] -= c0
        nu_r[1] -= c1
        nu_r[2] -= c2
        w0, w1, w2 = _cross(twist[j, 3], twist[j, 4], twist[j, 5], c0, c1, c2)
        acc_r[0] += w0
        acc_r[1] += w1
        acc_r[2] += w2
        for r in range(6):
            out_twist[i, r] = nu_r[r]
        # added mass: M_A â_r + ν_r ×* (M_A ν_r)
        for r in range(6):
            s_h = 0.0
            s_a = 0.0
            for c in range(6):
                m = link_values[i, LINK_ADDED + 6 * r + c]
                s_h += m * nu_r[c]
                s_a += m * acc_r[c]
            momentum[r] = s_h
            out_added[i, r] = s_a
        _add_force_cross(nu_r, momentum, out_added[i])
        # linear damping −D ν_r
        for r in range(6):
            s_d = 0.0
            for c in range(6):
                s_d += link_values[i, LINK_DAMPING + 6 * r + c] * nu_r[c]
            out_drag[i, r] = -s_d
        # axial drag, lumped at the centroid (the axial speed is uniform along the axis)
        cx, cy, cz = (
            link_values[i, LINK_CENTROID],
            link_values[i, LINK_CENTROID + 1],
            link_values[i, LINK_CENTROID + 2],
        )
        ex, ey, ez = (
            link_values[i, LINK_AXIS],
            link_values[i, LINK_AXIS + 1],
            link_values[i, LINK_AXIS + 2],
        )
        p0, p1, p2 = _cross(nu_r[3], nu_r[4], nu_r[5], cx, cy, cz)
        vc0, vc1, vc2 = nu_r[0] + p0, nu_r[1] + p1, nu_r[2] + p2
        axial = vc0 * ex + vc1 * ey + vc2 * ez
        fa = -link_values[i, LINK_AXIAL] * abs(axial) * axial
        fx, fy, fz = fa * ex, fa * ey, fa * ez
        n0, n1, n2 = _cross(cx, cy, cz, fx, fy, fz)
        out_drag[i, 0] += fx
        out_drag[i, 1] += fy
        out_drag[i, 2] += fz
        out_drag[i, 3] += n0
        out_drag[i, 4] += n1
        out_drag[i, 5] += n2
        # cross-flow drag, strip by strip (midpoint rule)
        first = link_ints[i, 1]
        for k in range(first, first + link_ints[i, 2]):
            s = strips[k, 0]
            px, py, pz = cx + s * ex, cy + s * ey, cz + s * ez
            q0, q1, q2 = _cross(nu_r[3], nu_r[4], nu_r[5], px, py, pz)
            vp0, vp1, vp2 = nu_r[0] + q0, nu_r[1] + q1, nu_r[2] + q2
            along = vp0 * ex + vp1 * ey + vp2 * ez
            vn0, vn1, vn2 = vp0 - along * ex, vp1 - along * ey, vp2 - along * ez
            speed = np.sqrt(vn0 * vn0 + vn1 * vn1 + vn2 * vn2)
            gain = -strips[k, 1] * speed
            fx, fy, fz = gain * vn0, gain * vn1, gain * vn2
            n0, n1, n2 = _cross(px, py, pz, fx, fy, fz)
            out_drag[i, 0] += fx
            out_drag[i, 1] += fy
            out_drag[i, 2] += fz
            out_drag[i, 3] += n0
            out_drag[i, 4] += n1
            out_drag[i, 5] += n2
        # buoyancy ρgV along world +z, at the centre of buoyancy: z in J is the third row of R
        z0, z1, z2 = rot[2, 0], rot[2, 1], rot[2, 2]
        lift = link_values[i, LINK_BUOYANCY]
        out_buoyancy[i, 0] = lift * z0
        out_buoyancy[i, 1] = lift * z1
        out_buoyancy[i, 2] = lift * z2
        m0, m1, m2 = (
            link_values[i, LINK_BUOYANCY_MOMENT],
            link_values[i, LINK_BUOYANCY_MOMENT + 1],
            link_values[i, LINK_BUOYANCY_MOMENT + 2],
        )
        out_buoyancy[i, 3], out_buoyancy[i, 4], out_buoyancy[i, 5] = _cross(m0, m1, m2, z0, z1, z2)


@njit(cache=True)
def _generalized(
    tree,
    link_ints,
    link_values,
    jacobian,
    w_added,
    w_drag,
    w_buoyancy,
    added_mass,
    b_added,
    b_drag,
    b_buoyancy,
):
    """Joint-space assembly: M_A += Σ JᵀM_AJ, b_A += Σ Jᵀw_A, b_D −= Σ Jᵀw_D, b_B −= Σ Jᵀw_B.

    Only the columns of the joint's ancestors (its support) are non-zero in its Jacobian.
    """
    nl = link_ints.shape[0]
    nv = added_mass.shape[0]
    mj = np.empty((6, nv))
    support = np.empty(nv, dtype=np.int64)
    for i in range(nl):
        joint = link_ints[i, 0]
        jac = jacobian[joint]
        count = 0
        while joint >= 0:
            support[count] = tree[joint, 1]
            count += 1
            joint = tree[joint, 0]
        for r in range(6):
            for ic in range(count):
                c = support[ic]
                s = 0.0
                for k in range(6):
                    s += link_values[i, LINK_ADDED + 6 * r + k] * jac[k, c]
                mj[r, c] = s
        for ia in range(count):
            a = support[ia]
            sa = 0.0
            sd = 0.0
            sb = 0.0
            for k in range(6):
                jka = jac[k, a]
                sa += jka * w_added[i, k]
                sd += jka * w_drag[i, k]
                sb += jka * w_buoyancy[i, k]
            b_added[a] += sa
            b_drag[a] -= sd
            b_buoyancy[a] -= sb
            for ic in range(ia, count):
                c = support[ic]
                s = 0.0
                for k in range(6):
                    s += jac[k, a] * mj[k, c]
                added_mass[a, c] += s
                if c != a:
                    added_mass[c, a] += s


@njit(cache=True)
def hydro_terms(chain, tree, link_ints, link_values, strips, q, v, current):
    """Joint-space hydrodynamic terms and the per-link wrenches behind them.

    Args:
        chain: Joint placements and axes, shape (n, 16).
        tree: Parent and velocity index per joint, shape (n, 2).
        link_ints: Joint, first strip and strip count per link, shape (nl, 3).
        link_values: Link parameters in the joint frames, shape (nl, LINK_WIDTH).
        strips: Strip offsets and cross-flow coefficients, shape (ns, 2).
        q: Joint positions, shape (nv,).
        v: Joint velocities, shape (nv,).
        current: World current velocity [m/s], shape (3,).

    Returns:
        added_mass (nv, nv) Σ JᵀM_AJ; b_added, b_drag, b_buoyancy (nv,) generalized
        forces in M q̈ + b = τ [N m | N]; per link (nl, 6): relative twist ν_r,
        w_A, w_D, w_B (LOCAL joint frame).
    """
    nv = q.shape[0]
    nl = link_ints.shape[0]
    rotation, _, twist, bias, jacobian = chain_kinematics(chain, tree, q, v, nv)
    nu_r = np.empty((nl, 6))
    w_added = np.empty((nl, 6))
    w_drag = np.empty((nl, 6))
    w_buoyancy = np.empty((nl, 6))
    _link_wrenches(
        link_ints,
        link_values,
        strips,
        rotation,
        twist,
        bias,
        current,
        nu_r,
        w_added,
        w_drag,
        w_buoyancy,
    )
    added_mass = np.zeros((nv, nv))
    b_added = np.zeros(nv)
    b_drag = np.zeros(nv)
    b_buoyancy = np.zeros(nv)
    _generalized(
        tree,
        link_ints,
        link_values,
        jacobian,
        w_added,
        w_drag,
        w_buoyancy,
        added_mass,
        b_added,
        b_drag,
        b_buoyancy,
    )
    return added_mass, b_added, b_drag, b_buoyancy, nu_r, w_added, w_drag, w_buoyancy


@njit(cache=True)
def _solve_spd(matrix, rhs, out):
    """Solve matrix · out = rhs by Cholesky (matrix overwritten); NaN if not positive definite."""
    n = rhs.shape[0]
    for j in range(n):
        s = matrix[j, j]
        for k in range(j):
            s -= matrix[j, k] * matrix[j, k]
        if not s > 0.0:
            out[:] = np.nan
            return
        d = np.sqrt(s)
        matrix[j, j] = d
        for i in range(j + 1, n):
            t = matrix[i, j]
            for k in range(j):
                t -= matrix[i, k] * matrix[j, k]
            matrix[i, j] = t / d
    for i in range(n):
        t = rhs[i]
        for k in range(i):
            t -= matrix[i, k] * out[k]
        out[i] = t / matrix[i, i]
    for i in range(n - 1, -1, -1):
        t = out[i]
        for k in range(i + 1, n):
            t -= matrix[k, i] * out[k]
        out[i] = t / matrix[i, i]


@njit(cache=True)
def _acceleration(
    chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau, out
):
    nv = q.shape[0]
    added_mass, b_added, b_drag, b_buoyancy, _, _, _, _ = hydro_terms(
        chain, tree, link_ints, link_values, strips, q, v, current
    )
    rhs = np.empty(nv)
    for a in range(nv):
        rhs[a] = tau[a] - nonlinear[a] - b_added[a] - b_drag[a] - b_buoyancy[a]
        for c in range(nv):
            # Pinocchio's crba fills the upper triangle; read it only
            added_mass[a, c] += mass_rigid[min(a, c), max(a, c)]
    _solve_spd(added_mass, rhs, out)


@njit(cache=True)
def forward_dynamics(
    chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau
):
    """q̈ = (M_RB + M_A)⁻¹ (τ − C q̇ − g − b_A − b_D − b_B), shape (nv,); NaN if M is not SPD.

    ``mass_rigid`` is Pinocchio's ``data.M`` after ``crba`` (upper triangle read),
    ``nonlinear`` its ``data.nle`` after ``nonLinearEffects``.
    """
    out = np.empty(q.shape[0])
    _acceleration(
        chain, tree, link_ints, link_values, strips, q, v, current, mass_rigid, nonlinear, tau, out
    )
    return out


@njit(cache=True)
def _actuator(actuators, state, command, velocity, torque, rate):
    nv = state.shape[0]
    for j in range(nv):
        model = actuators[j, A_MODEL]
        u = command[j]
        if model == 0.0:
            torque[j] = actuators[j, A_GAIN] * u
            rate[j] = 0.0
            continue
        if model == 2.0:
            umax = actuators[j, A_VOLTAGE_MAX]
            u0 = actuators[j, A_DEADBAND]
            us = min(max(u, -umax), umax)
            if abs(us) <= u0:
                target = 0.0
            else:
                target = (us - u0 * np.sign(us)) / (umax - u0)
        else:
            target = u
        time_constant = actuators[j, A_TIME_CONSTANT]
        if time_constant > 0.0:
            x = state[j]
            rate[j] = (target - x) / time_constant
        else:
            x = target
            rate[j] = 0.0
        if model == 1.0:
            torque[j] = actuators[j, A_GAIN] * x
        else:
            qd = velocity[j]
            tmax = actuators[j, A_TORQUE_MAX]
            hydraulic = actuators[j, A_PRESSURE_GAIN] * (actuators[j, A_NO_LOAD_SPEED] * x - qd)
            torque[j] = (
                min(max(hydraulic, -tmax), tmax)
                - actuators[j, A_VISCOUS] * qd
                - actuators[j, A_COULOMB] * np.tanh(qd / actuators[j, A_VELOCITY_SCALE])
            )


@njit(cache=True)
def actuator_output(actuators, state, command, velocity):
    """Actuator torque τ [N m] and state rate ẋ, both shape (nv,), for delayed commands [V]."""
    nv = state.shape[0]
    torque = np.empty(nv)
    rate = np.empty(nv)
    _actuator(actuators, state, command, velocity, torque, rate)
    return torque, rate


@njit(cache=True)
def state_derivative(
    chain,
    tree,
    link_ints,
    link_values,
    strips,
    actuators,
    y,
    command,
    current,
    mass_rigid,
    nonlinear,
):
    """ẏ for y = [q, q̇, x_act], shape (3 nv,), with the actuator torque applied to the plant."""
    nv = command.shape[0]
    q = y[:nv]
    v = y[nv : 2 * nv]
    out = np.empty(3 * nv)
    torque = np.empty(nv)
    rate = np.empty(nv)
    _actuator(actuators, y[2 * nv :], command, v, torque, rate)
    acc = np.empty(nv)
    _acceleration(
        chain,
        tree,
        link_ints,
        link_values,
        strips,
        q,
        v,
        current,
        mass_rigid,
        nonlinear,
        torque,
        acc,
    )
    for a in range(nv):
        out[a] = v[a]
        out[nv + a] = acc[a]
        out[2 * nv + a] = rate[a]
    return out


@njit(cache=True)
def delay_push(buffer, head, delay_steps, command):
    """Write ``command`` into ring row ``head``; return row (head − d_j) mod depth per joint j."""
    depth = buffer.shape[0]
    nv = command.shape[0]
    out = np.empty(nv)
    for j in range(nv):
        buffer[head, j] = command[j]
    for j in range(nv):
        out[j] = buffer[(head - delay_steps[j]) % depth, j]
    return out


@njit(cache=True)
def axpy(y, a, x):
    """Return y + a·x (a new array) for float64 vectors of equal shape (n,)."""
    out = np.empty(y.shape[0])
    for i in range(y.shape[0]):
        out[i] = y[i] + a * x[i]
    return out


@njit(cache=True)
def rk4_combine(y, h, k1, k2, k3, k4):
    """Return y + h/6 (k1 + 2 k2 + 2 k3 + k4) (a new array) for float64 vectors of shape (n,)."""
    out = np.empty(y.shape[0])
    w = h / 6.0
    for i in range(y.shape[0]):
        out[i] = y[i] + w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    return out
