/* The ecuboost controller tick in C: the gcc -O2 baseline of bench/tick.py.
 *
 * Same control law and the same packed parameter layout as ecuboost.controller.tick; the layout
 * indices (P_*, S_*, OUT_*, FAULT_*) are passed by the benchmark as -D flags from
 * ecuboost.controller.layout, so the two cannot drift apart.
 */
#include <math.h>

typedef struct { int i0, i1; double frac; } loc_t;

static loc_t locate(const double *buf, int off, int n, double x)
{
    loc_t r = {0, 0, 0.0};
    if (n == 1 || x <= buf[off]) return r;
    if (x >= buf[off + n - 1]) { r.i0 = r.i1 = n - 1; return r; }
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (buf[off + mid] <= x) lo = mid; else hi = mid;
    }
    r.i0 = lo; r.i1 = hi;
    r.frac = (x - buf[off + lo]) / (buf[off + hi] - buf[off + lo]);
    return r;
}

static double interp1(const double *buf, int off, int n, double x)
{
    loc_t l = locate(buf, off, n, x);
    double v0 = buf[off + n + l.i0];
    return v0 + l.frac * (buf[off + n + l.i1] - v0);
}

static double bilinear(const double *buf, int z_off, int nx, loc_t c, loc_t r)
{
    double z00 = buf[z_off + r.i0 * nx + c.i0], z01 = buf[z_off + r.i0 * nx + c.i1];
    double z10 = buf[z_off + r.i1 * nx + c.i0], z11 = buf[z_off + r.i1 * nx + c.i1];
    double low = z00 + c.frac * (z01 - z00), high = z10 + c.frac * (z11 - z10);
    return low + r.frac * (high - low);
}

/* Add delta to learned cell k within +-limit; return the change made. */
static double nudge(double *s, int k, double delta, double limit)
{
    double old = s[k], v = old + delta;
    v = v < -limit ? -limit : (v > limit ? limit : v);
    s[k] = v;
    return v - old;
}

/* Move amount into the learned cells of map cell (r, c) with normalised bilinear weights; return the growth there. */
static double learn(const double *p, double *s, double amount, loc_t c, loc_t r)
{
    int n_p = (int)p[P_FF_P_LEN];
    double w00 = (1.0 - c.frac) * (1.0 - r.frac), w01 = c.frac * (1.0 - r.frac);
    double w10 = (1.0 - c.frac) * r.frac, w11 = c.frac * r.frac;
    double step = amount / (w00 * w00 + w01 * w01 + w10 * w10 + w11 * w11), limit = p[P_ADAPT_LIMIT];
    int row0 = S_LEARNED + r.i0 * n_p, row1 = S_LEARNED + r.i1 * n_p;
    return w00 * nudge(s, row0 + c.i0, w00 * step, limit) + w01 * nudge(s, row0 + c.i1, w01 * step, limit)
         + w10 * nudge(s, row1 + c.i0, w10 * step, limit) + w11 * nudge(s, row1 + c.i1, w11 * step, limit);
}

static double gain_at(const double *p, int off_index, int len_index, double N)
{
    return interp1(p, (int)p[off_index], (int)p[len_index], N);
}

/* Gain factor of thesis 4.2.1 at error magnitude mag: 1 up to e1, linear to beta at e2, then flat. */
static double schedule_factor(double mag, double e1, double e2, double beta)
{
    if (mag <= e1) return 1.0;
    if (mag >= e2) return beta;
    return 1.0 + (beta - 1.0) * (mag - e1) / (e2 - e1);
}

static int pushes_into_limit(const double *p, double u, double step)
{
    return (u >= p[P_U_HI] && step > 0.0) || (u <= p[P_U_LO] && step < 0.0);
}

/* The integral term: bounded, on the predicted error e + lead*d_filt (integral.enabled), or banded
 * (pid.i_band_kPa); both with conditional integration. */
static double integrate(const double *p, const double *s, double e, double N, double u_rest, double u_ff,
                        double d_filt, double held_s)
{
    double mag = fabs(e), i = s[S_I];
    if (p[P_INT_ON] != 0.0) {
        double predicted = e + gain_at(p, P_I_LEAD_OFF, P_I_LEAD_LEN, N) * d_filt;
        double factor = held_s >= p[P_KI_AFTER] ? schedule_factor(mag, p[P_KI_E1], p[P_KI_E2], p[P_KI_BETA]) : 1.0;
        double step = gain_at(p, P_KI_OFF, P_KI_LEN, N) * factor * p[P_TS] * predicted;
        if (!pushes_into_limit(p, u_rest + i, step)) i += step;
        double bound = p[P_I_LIM_REL] * (u_ff > 0.0 ? u_ff : 0.0) + p[P_I_LIM_PCT];
        double lo = -bound > p[P_U_LO] - u_ff ? -bound : p[P_U_LO] - u_ff;
        double hi = bound < p[P_U_HI] - u_ff ? bound : p[P_U_HI] - u_ff;
        i = i > lo ? i : lo;
        return i < hi ? i : hi;
    }
    double step = gain_at(p, P_KI_OFF, P_KI_LEN, N) * p[P_TS] * e;
    if (mag > gain_at(p, P_I_BAND_OFF, P_I_BAND_LEN, N) || pushes_into_limit(p, u_rest + i, step)) return i;
    return i + step;
}

/* Time r and N have stayed within the adaptation's band_kPa, band_rpm of where they last moved to (0 on a move). */
static double reference_held_s(const double *p, const double *s, double r, double N)
{
    if (fabs(r - s[S_R_HELD]) > p[P_ADAPT_BAND] || fabs(N - s[S_N_HELD]) > p[P_ADAPT_BAND_N]) return 0.0;
    return s[S_R_TIME] + p[P_TS];
}

static int input_faults(double x, double lo, double hi, int bit_nonfinite, int bit_range)
{
    if (!isfinite(x)) return bit_nonfinite;
    if (x < lo || x > hi) return bit_range;
    return 0;
}

static double fail_safe(const double *p, double *s, double *out, int faults)
{
    double u = p[P_FAILSAFE];
    s[S_RESTART] = 1.0;
    out[OUT_U] = u; out[OUT_U_FF] = 0.0; out[OUT_P] = 0.0; out[OUT_I] = s[S_I];
    out[OUT_D] = 0.0; out[OUT_KP] = 0.0; out[OUT_SAT] = 0.0; out[OUT_FAULT] = faults; out[OUT_FF_LEARN] = 0.0;
    return u;
}

double tick(const double *p, double *s, double *out, double r, double y, double N)
{
    /* setpoint -> observe */
    int faults = input_faults(r, p[P_R_MIN], p[P_R_MAX], FAULT_R_NONFINITE, FAULT_R_RANGE);
    int y_bits = input_faults(y, p[P_Y_MIN], p[P_Y_MAX], FAULT_Y_NONFINITE, FAULT_Y_RANGE);
    if (y_bits == 0) {
        if (y > p[P_OVERBOOST]) s[S_OVERBOOST] = 1.0;
        else if (y < p[P_OVERBOOST] - p[P_OB_HYST]) s[S_OVERBOOST] = 0.0;
    }
    faults |= y_bits | input_faults(N, p[P_N_MIN], p[P_N_MAX], FAULT_N_NONFINITE, FAULT_N_RANGE);
    if (s[S_OVERBOOST] != 0.0) faults |= FAULT_OVERBOOST;
    if (faults) return fail_safe(p, s, out, faults);
    /* feedforward: map plus learned correction */
    int n_p = (int)p[P_FF_P_LEN], adapt = p[P_ADAPT_ON] != 0.0;
    loc_t col = locate(p, (int)p[P_FF_P_OFF], n_p, r), row = locate(p, (int)p[P_FF_N_OFF], (int)p[P_FF_N_LEN], N);
    double u_ff = bilinear(p, (int)p[P_FF_DUTY_OFF], n_p, col, row), learned = 0.0;
    if (adapt) { learned = bilinear(s, S_LEARNED, n_p, col, row); u_ff += learned; }
    /* feedback */
    double e = r - y, mag = fabs(e);
    double beta = e > 0.0 ? p[P_KP_BETA] : p[P_KP_BETA_NEG];
    double kp = gain_at(p, P_KP_OFF, P_KP_LEN, N) * schedule_factor(mag, p[P_E1], p[P_E2], beta);
    double pt = kp * e;
    double e_d = p[P_BETA_D] * r - y;
    double tf = gain_at(p, P_TF_OFF, P_TF_LEN, N);
    double step_d = s[S_RESTART] != 0.0 ? 0.0 : e_d - s[S_ED_PREV];
    double d_filt = (tf * s[S_D] + step_d) / (tf + p[P_TS]);
    double d = gain_at(p, P_KD_OFF, P_KD_LEN, N) * d_filt;
    double held_s = reference_held_s(p, s, r, N);
    double i = integrate(p, s, e, N, u_ff + pt + d, u_ff, d_filt, held_s);
    /* output */
    double u = u_ff + pt + i + d, sat = 0.0;
    if (!isfinite(u)) return fail_safe(p, s, out, FAULT_NUMERIC);
    if (u >= p[P_U_HI]) { u = p[P_U_HI]; sat = 1.0; }
    else if (u <= p[P_U_LO]) { u = p[P_U_LO]; sat = -1.0; }
    /* adaptation */
    if (adapt && held_s >= p[P_ADAPT_SETTLE] && sat == 0.0 && mag <= p[P_ADAPT_BAND]) {
        double moved = learn(p, s, i * p[P_ADAPT_RATE] * p[P_TS], col, row);
        i -= moved; u_ff += moved; learned += moved;
    }
    s[S_I] = i; s[S_D] = d_filt; s[S_ED_PREV] = e_d; s[S_RESTART] = 0.0;
    if (held_s == 0.0) { s[S_R_HELD] = r; s[S_N_HELD] = N; }
    s[S_R_TIME] = held_s;
    out[OUT_U] = u; out[OUT_U_FF] = u_ff; out[OUT_P] = pt; out[OUT_I] = i;
    out[OUT_D] = d; out[OUT_KP] = kp; out[OUT_SAT] = sat; out[OUT_FAULT] = 0.0; out[OUT_FF_LEARN] = learned;
    return u;
}

/* Run n ticks over r, y, N; write each duty to u; return their sum. */
double run_loop(const double *p, double *s, double *out, const double *r, const double *y,
                const double *N, double *u, long n)
{
    double total = 0.0;
    for (long k = 0; k < n; k++) {
        u[k] = tick(p, s, out, r[k], y[k], N[k]);
        total += u[k];
    }
    return total;
}
