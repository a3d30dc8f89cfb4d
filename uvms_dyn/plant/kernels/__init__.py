"""Compiled inner loops of the plant, one module per concept.

``spatial`` (cross products), ``kinematics`` (chain kinematics), ``hydro`` (link
wrenches and their assembly), ``linalg`` (Cholesky solve), ``actuator`` (actuators and
the dead-time FIFO), ``dynamics`` (forward dynamics, state derivative, with Pinocchio's
rigid terms as inputs), ``integrate`` (vector updates of RK4), ``rigid`` (the rigid-body
terms M_RB, C q̇ + g, g, inverse dynamics), ``plant`` (the whole state derivative with
no Pinocchio call), ``delay`` (the dead-time FIFO for delays of any length) and
``advance`` (one controller sample: RK4 substeps, dead time, divergence check).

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

``dynamics`` takes the rigid-body terms (M_RB, C q̇ + g) from Pinocchio as inputs;
``rigid``, ``plant`` and ``advance`` compute them from the spatial inertias packed
once by :func:`uvms_dyn.plant.rigid.rigid_tables`. The serial-chain (or tree)
kinematics are recomputed here from the joint placements and axes packed once by
:func:`uvms_dyn.plant.dynamics.chain_layout`; the link parameters are packed by
:func:`uvms_dyn.plant.hydro.link_table`.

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
* ``inertia``: float (n, 36): spatial inertia of each joint's body about the joint
  origin, joint frame, row-major; ``armature`` float (nv,); ``gravity`` float (3,)
  [m/s²] in the world frame (:class:`uvms_dyn.plant.rigid.RigidTables`).

Frames: twists ν = [v; ω], wrenches w = [f; n], linear first, in each joint's
LOCAL frame; the world frame is the fixed base, z up.
"""
