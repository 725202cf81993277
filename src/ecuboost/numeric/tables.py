"""Table look-up in compiled code: clamped 1-D and bilinear 2-D interpolation.

ECU tables live inside one float64 buffer at an offset (see ``controller.layout``); plant tables
are separate axis and value arrays (``interp_clamped``). Axes are strictly increasing. Outside an axis the edge value is held — an ECU table never extrapolates.
"""

from ecuboost.numeric.compiled import kernel


@kernel
def locate(buf, axis_off, n, x):
    """Return (i0, i1, frac) so that x sits at axis[i0] + frac*(axis[i1]-axis[i0]), clamped to the axis."""
    if n == 1 or x <= buf[axis_off]:
        return 0, 0, 0.0
    if x >= buf[axis_off + n - 1]:
        return n - 1, n - 1, 0.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if buf[axis_off + mid] <= x:
            lo = mid
        else:
            hi = mid
    a0 = buf[axis_off + lo]
    return lo, hi, (x - a0) / (buf[axis_off + hi] - a0)


@kernel
def interp1(buf, off, n, x):
    """Return the clamped linear interpolation at x of the table (axis at off, n values at off+n)."""
    i0, i1, frac = locate(buf, off, n, x)
    v0 = buf[off + n + i0]
    return v0 + frac * (buf[off + n + i1] - v0)


@kernel
def interp2(buf, x_off, nx, y_off, ny, z_off, x, y):
    """Return the clamped bilinear interpolation at (x, y) of z (row-major, one row per y, nx columns)."""
    j0, j1, fx = locate(buf, x_off, nx, x)
    i0, i1, fy = locate(buf, y_off, ny, y)
    return bilinear(buf, z_off, nx, j0, j1, fx, i0, i1, fy)


@kernel
def bilinear(buf, z_off, nx, j0, j1, fx, i0, i1, fy):
    """Return z (row-major, nx columns, at z_off in buf) blended over rows i0..i1 and columns j0..j1 at fractions fy, fx."""
    z00 = buf[z_off + i0 * nx + j0]
    z01 = buf[z_off + i0 * nx + j1]
    z10 = buf[z_off + i1 * nx + j0]
    z11 = buf[z_off + i1 * nx + j1]
    low = z00 + fx * (z01 - z00)
    high = z10 + fx * (z11 - z10)
    return low + fy * (high - low)


@kernel
def interp_clamped(x, xs, ys):
    """Return the clamped linear interpolation at x of the table with axis xs (ascending) and values ys."""
    i0, i1, frac = locate(xs, 0, xs.shape[0], x)
    return ys[i0] + frac * (ys[i1] - ys[i0])
