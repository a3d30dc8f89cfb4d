"""The dead-time FIFO with a delay of any length: linear interpolation between its entries.

The FIFO holds one command per plant step, U_n held over [t_n, t_n + Δt). Delayed by
T_d = d Δt with m = ⌊d⌋ and f = d − m, the command seen over plant step n is
U(t − T_d), which is U_{n−m−1} for the first fraction f of the step and U_{n−m} for the
rest; its mean over the step is

    U_delayed,n = (1 − f) U_{n−m} + f U_{n−m−1}.

For a whole number of steps (f = 0) this is U_{n−d} exactly. The ring buffer
(shape (depth, nv), row ``head`` next) needs depth ≥ ⌊max d⌋ + 2 when some f > 0.

Layouts and conventions: :mod:`uvms_dyn.plant.kernels`.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy", _nrt=False)
def delay_push_into(buffer, head, delay, command, out):
    """Write ``command`` [V] into ring row ``head``; write the delayed commands into ``out``.

    Args:
        buffer: Past commands [V], a ring of shape (depth, nv), updated in place.
        head: The row this step's command goes to (the caller advances it by one, mod depth).
        delay: Dead time per joint in plant steps d_j = T_d,j/Δt >= 0, float, shape (nv,).
        command: This step's command U_n [V], shape (nv,).
        out: Delayed commands [V], shape (nv,), written.
    """
    depth = buffer.shape[0]
    for j in range(command.shape[0]):
        buffer[head, j] = command[j]
    for j in range(command.shape[0]):
        whole = math.floor(delay[j])
        fraction = delay[j] - whole
        steps = int(whole)
        value = buffer[(head - steps) % depth, j]
        if fraction > 0.0:
            value = (1.0 - fraction) * value + fraction * buffer[(head - steps - 1) % depth, j]
        out[j] = value
