"""Feedforward adaptation, compiled: the integral's share moved into the learned table.

Bilinear-weighted, normalised so the correction at the point grows by the amount (less clipping at
±limit_pct); the tick takes it out of I, so u_ff + I does not jump (docs/controller.md).
"""

from ecuboost.controller.layout import P_ADAPT_LIMIT, P_FF_P_LEN, S_LEARNED
from ecuboost.numeric.compiled import kernel


@kernel
def nudge(state, k, delta, limit):
    """Add ``delta`` (%) to state[k] within ±limit (%); the change made (%)."""
    old = state[k]
    new = min(max(old + delta, -limit), limit)
    state[k] = new
    return new - old


@kernel
def learn(params, state, amount, j0, j1, fx, i0, i1, fy):
    """Move ``amount`` (%) into map cell (i0..i1, j0..j1) at fx, fy; the growth there (%)."""
    n_p = int(params[P_FF_P_LEN])
    w00 = (1.0 - fx) * (1.0 - fy)
    w01 = fx * (1.0 - fy)
    w10 = (1.0 - fx) * fy
    w11 = fx * fy
    step = amount / (w00 * w00 + w01 * w01 + w10 * w10 + w11 * w11)
    limit = params[P_ADAPT_LIMIT]
    row0 = S_LEARNED + i0 * n_p
    row1 = S_LEARNED + i1 * n_p
    return (w00 * nudge(state, row0 + j0, w00 * step, limit) + w01 * nudge(state, row0 + j1, w01 * step, limit)
            + w10 * nudge(state, row1 + j0, w10 * step, limit) + w11 * nudge(state, row1 + j1, w11 * step, limit))
