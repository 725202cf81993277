"""Clamped 1-D/2-D look-up, compiled; edges held, never extrapolated; axes increasing."""

from ecuboost.numeric.compiled import kernel


@kernel
def locate(buf, axis_off, n, x):
    """(i0, i1, frac) of x on the axis at axis_off, clamped."""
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
    """Clamped look-up at x; axis at off, n values at off+n."""
    i0, i1, frac = locate(buf, off, n, x)
    v0 = buf[off + n + i0]
    return v0 + frac * (buf[off + n + i1] - v0)


@kernel
def interp2(buf, x_off, nx, y_off, ny, z_off, x, y):
    """Clamped bilinear look-up at (x, y); z row-major, one row per y."""
    j0, j1, fx = locate(buf, x_off, nx, x)
    i0, i1, fy = locate(buf, y_off, ny, y)
    return bilinear(buf, z_off, nx, j0, j1, fx, i0, i1, fy)


@kernel
def bilinear(buf, z_off, nx, j0, j1, fx, i0, i1, fy):
    """z (nx columns) blended over i0..i1, j0..j1 at fy, fx."""
    z00 = buf[z_off + i0 * nx + j0]
    z01 = buf[z_off + i0 * nx + j1]
    z10 = buf[z_off + i1 * nx + j0]
    z11 = buf[z_off + i1 * nx + j1]
    low = z00 + fx * (z01 - z00)
    high = z10 + fx * (z11 - z10)
    return low + fy * (high - low)


@kernel
def interp_clamped(x, xs, ys):
    """Clamped look-up at x of ascending axis xs, values ys."""
    i0, i1, frac = locate(xs, 0, xs.shape[0], x)
    return ys[i0] + frac * (ys[i1] - ys[i0])
