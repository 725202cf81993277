"""Feedforward adaptation in compiled code: the integral's share moved into the learned correction table.

The learned table lies in the controller state from ``S_LEARNED`` on, on the feedforward map's
axes (one row per N, one column per p_ref, % duty). ``learn`` moves an amount of duty into the
cells around the operating point in proportion to their bilinear weights, normalised so that the
correction interpolated at that point grows by exactly the amount (less whatever the per-cell
bound ``±limit_pct`` clips); the tick takes the same amount out of the integral, so
``u_ff + I`` does not jump.
"""

from ecuboost.controller.layout import P_ADAPT_LIMIT, P_FF_P_LEN, S_LEARNED
from ecuboost.numeric.compiled import kernel


@kernel
def nudge(state, k, delta, limit):
    """Add ``delta`` (%) to state cell k, held within ±limit (%); return the change made (%)."""
    old = state[k]
    new = min(max(old + delta, -limit), limit)
    state[k] = new
    return new - old


@kernel
def learn(params, state, amount, j0, j1, fx, i0, i1, fy):
    """Move ``amount`` (%) into the learned cells of map cell (i0..i1, j0..j1) at fractions fx, fy; return the growth (%) of the correction there."""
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
