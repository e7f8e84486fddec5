/*
 * modelgen C runtime: the fixed, hand-written integrators, compiled once
 * into modelgen._runtime and run over any model through its rt_model
 * record (rt_model.h):
 *
 * - rt_rk4: a fixed-step classical Runge-Kutta loop that integrates a whole
 *   trajectory in one call, with output decimation.
 * - rt_dopri5: an adaptive Dormand-Prince 5(4) integrator over a whole
 *   trajectory in one call, with dense output and event location; the
 *   error norm may cover only the leading states, and the step size is
 *   handed back so that a run continues without restarting step control.
 * - rt_tangent_rhs: the model together with its variational (tangent-linear)
 *   equations dY/dt = J(t, x) Y (+ df/dp for one parameter), integrated by
 *   the same two loops: monodromy matrices, Lyapunov spectra, sensitivities.
 * - rt_ens_rk4 / rt_ens_dopri5: ensembles of trajectories in threads.
 */
#ifndef RAILSIM_RT_H
#define RAILSIM_RT_H

#include "rt_model.h"

/* ---- fixed-step RK4 over a whole trajectory -------------------------- */
/* Integrates n states from t0 over nsteps steps of size dt.  x holds the
 * initial state on entry and the final state on return.  Every `every`
 * steps (and at the start) the state is appended to out_x (row-major) and
 * the time to out_t; the caller sizes them for 1 + nsteps/every rows.
 * work must hold 5*n doubles; w is the model's scratch array.
 * Returns the number of steps taken; fewer than nsteps means a non-finite
 * state was produced (the last finite state is kept in x and written out).
 * *n_out receives the number of rows written. */
static long rt_rk4(rt_rhs_fn f, const double *p, const rt_context *ctx,
                   int n, double t0, double dt, long nsteps, long every,
                   double *x, double *out_t, double *out_x, long *n_out,
                   double *work, double *w)
{
    double *k1 = work, *k2 = work + n, *k3 = work + 2*n, *k4 = work + 3*n;
    double *xt = work + 4*n;
    long rows = 0, step;
    double t = t0;
    if (out_t) { out_t[0] = t; for (int i = 0; i < n; ++i) out_x[i] = x[i]; rows = 1; }
    for (step = 0; step < nsteps; ++step) {
        int finite = 1;
        t = t0 + step * dt;
        f(t, x, p, ctx, w, k1);
        for (int i = 0; i < n; ++i) xt[i] = x[i] + 0.5*dt*k1[i];
        f(t + 0.5*dt, xt, p, ctx, w, k2);
        for (int i = 0; i < n; ++i) xt[i] = x[i] + 0.5*dt*k2[i];
        f(t + 0.5*dt, xt, p, ctx, w, k3);
        for (int i = 0; i < n; ++i) xt[i] = x[i] + dt*k3[i];
        f(t + dt, xt, p, ctx, w, k4);
        for (int i = 0; i < n; ++i) {
            xt[i] = x[i] + dt/6.0*(k1[i] + 2.0*k2[i] + 2.0*k3[i] + k4[i]);
            if (!isfinite(xt[i])) finite = 0;
        }
        if (!finite) break;
        for (int i = 0; i < n; ++i) x[i] = xt[i];
        if (out_t && (step + 1) % every == 0) {
            out_t[rows] = t0 + (step + 1) * dt;
            for (int i = 0; i < n; ++i) out_x[rows*n + i] = x[i];
            ++rows;
        }
    }
    if (n_out) *n_out = rows;
    return step;
}

/* ---- adaptive Dormand-Prince 5(4) over a whole trajectory ------------ */
/* The explicit Runge-Kutta pair of Dormand and Prince with the step-size
 * control, initial-step guess and continuous extension of Hairer's DOPRI5
 * (E. Hairer, S.P. Norsett, G. Wanner, Solving Ordinary Differential
 * Equations I, 2nd ed., Springer 1993, section II.4/II.6 and the code
 * dopri5.f).  The fifth-order solution is propagated (local
 * extrapolation); the last stage is the derivative at the new point and is
 * reused as the first stage of the next step (FSAL): 6 RHS calls a step. */

/* Nodes c_i, coupling coefficients a_ij (the 7th row equals the weights b_j
 * of the propagated 5th-order solution). */
#define RT_DP_C2 (1.0/5.0)
#define RT_DP_C3 (3.0/10.0)
#define RT_DP_C4 (4.0/5.0)
#define RT_DP_C5 (8.0/9.0)
#define RT_DP_A21 (1.0/5.0)
#define RT_DP_A31 (3.0/40.0)
#define RT_DP_A32 (9.0/40.0)
#define RT_DP_A41 (44.0/45.0)
#define RT_DP_A42 (-56.0/15.0)
#define RT_DP_A43 (32.0/9.0)
#define RT_DP_A51 (19372.0/6561.0)
#define RT_DP_A52 (-25360.0/2187.0)
#define RT_DP_A53 (64448.0/6561.0)
#define RT_DP_A54 (-212.0/729.0)
#define RT_DP_A61 (9017.0/3168.0)
#define RT_DP_A62 (-355.0/33.0)
#define RT_DP_A63 (46732.0/5247.0)
#define RT_DP_A64 (49.0/176.0)
#define RT_DP_A65 (-5103.0/18656.0)
#define RT_DP_A71 (35.0/384.0)
#define RT_DP_A73 (500.0/1113.0)
#define RT_DP_A74 (125.0/192.0)
#define RT_DP_A75 (-2187.0/6784.0)
#define RT_DP_A76 (11.0/84.0)
/* Error estimate: e_j = b_j - bhat_j (5th minus embedded 4th order). */
#define RT_DP_E1 (71.0/57600.0)
#define RT_DP_E3 (-71.0/16695.0)
#define RT_DP_E4 (71.0/1920.0)
#define RT_DP_E5 (-17253.0/339200.0)
#define RT_DP_E6 (22.0/525.0)
#define RT_DP_E7 (-1.0/40.0)
/* Hairer's 4th-order continuous extension (dense output). */
#define RT_DP_D1 (-12715105075.0/11282082432.0)
#define RT_DP_D3 (87487479700.0/32700410799.0)
#define RT_DP_D4 (-10690763975.0/1880347072.0)
#define RT_DP_D5 (701980252875.0/199316789632.0)
#define RT_DP_D6 (-1453857185.0/822651844.0)
#define RT_DP_D7 (69997945.0/29380423.0)

/* Step-size control (Hairer's defaults): safety factor, bounds on the
 * ratio h_new/h, and the PI ("Lund stabilisation") exponent beta. */
#define RT_DP_SAFE 0.9
#define RT_DP_FAC_MIN 0.2
#define RT_DP_FAC_MAX 10.0
#define RT_DP_BETA 0.04

/* Event k fires where g_k = x[index] - value crosses zero; direction +1:
 * only rising crossings (g from < 0 to >= 0), -1: only falling (from > 0 to
 * <= 0), 0: both.  A zero of g at the start of a step does not fire (it was
 * reported at the end of the previous step, or it is the initial state). */
typedef struct {
    int index;
    double value;
    int direction;
} rt_event;

/* Doubles of `work` that rt_dopri5 needs: the 7 stages, the new state, the
 * 5 dense-output coefficient vectors and one root per event. */
#define RT_DOPRI5_WORK(n, n_events) (13*(long)(n) + (long)(n_events))

/* Return codes of rt_dopri5. */
#define RT_DOPRI5_DONE 0       /* reached t_end */
#define RT_DOPRI5_NONFINITE 1  /* non-finite state or derivative */
#define RT_DOPRI5_STEP_SMALL 2 /* step size below 1e-14 |t| */
#define RT_DOPRI5_MAX_STEPS 3  /* max_steps attempted */
#define RT_DOPRI5_EVENT 4      /* stopped at a terminal event */

/* Dense output on the accepted step [t_old, t_old + h] at theta in [0, 1]:
 *   x(t_old + theta h) = r0 + theta (r1 + (1-theta) (r2 + theta (r3 + (1-theta) r4)))
 * with the coefficient vectors r_j = rc + j*n (see rt_dopri5_dense_coef). */
static void rt_dopri5_dense(const double *rc, int n, double theta, double *out)
{
    const double th1 = 1.0 - theta;
    for (int i = 0; i < n; ++i)
        out[i] = rc[i] + theta*(rc[n + i] + th1*(rc[2*n + i]
                 + theta*(rc[3*n + i] + th1*rc[4*n + i])));
}

/* One component of the dense output (for event location). */
static double rt_dopri5_dense1(const double *rc, int n, int i, double theta)
{
    const double th1 = 1.0 - theta;
    return rc[i] + theta*(rc[n + i] + th1*(rc[2*n + i]
           + theta*(rc[3*n + i] + th1*rc[4*n + i])));
}

/* Coefficients of the continuous extension of the step x -> x_new of size h
 * with stages k1, k3..k7 (Hairer's CONTD5 data). */
static void rt_dopri5_dense_coef(int n, double h, const double *x, const double *x_new,
                                 const double *k1, const double *k3, const double *k4,
                                 const double *k5, const double *k6, const double *k7,
                                 double *rc)
{
    for (int i = 0; i < n; ++i) {
        double dx = x_new[i] - x[i];
        double bspl = h*k1[i] - dx;
        rc[i] = x[i];
        rc[n + i] = dx;
        rc[2*n + i] = bspl;
        rc[3*n + i] = dx - h*k7[i] - bspl;
        rc[4*n + i] = h*(RT_DP_D1*k1[i] + RT_DP_D3*k3[i] + RT_DP_D4*k4[i]
                         + RT_DP_D5*k5[i] + RT_DP_D6*k6[i] + RT_DP_D7*k7[i]);
    }
}

/* Brent's method (Brent 1973, "zeroin") for a root of the dense-output
 * event function g(theta) = x_i(theta) - value on [0, 1], given its end
 * values g0 = g(0), g1 = g(1) of opposite sign (or g1 == 0).  Returns theta
 * with |theta - root| <= tol (plus a few ulps). */
static double rt_dopri5_event_root(const double *rc, int n, int i, double value,
                                   double g0, double g1, double tol)
{
    const double eps = 2.220446049250313e-16;
    double a = 0.0, b = 1.0, c, fa = g0, fb = g1, fc, d, e;
    if (fb == 0.0) return 1.0;
    c = a; fc = fa; d = b - a; e = d;
    for (int it = 0; it < 200; ++it) {
        if (fabs(fc) < fabs(fb)) {   /* b is the best estimate so far */
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        double tol1 = 2.0*eps*fabs(b) + 0.5*tol;
        double xm = 0.5*(c - b);
        if (fabs(xm) <= tol1 || fb == 0.0) break;
        if (fabs(e) >= tol1 && fabs(fa) > fabs(fb)) {
            /* interpolate: secant (a == c) or inverse quadratic */
            double p, q, r, s = fb/fa;
            if (a == c) {
                p = 2.0*xm*s;
                q = 1.0 - s;
            } else {
                q = fa/fc;
                r = fb/fc;
                p = s*(2.0*xm*q*(q - r) - (b - a)*(r - 1.0));
                q = (q - 1.0)*(r - 1.0)*(s - 1.0);
            }
            if (p > 0.0) q = -q; else p = -p;
            if (2.0*p < fmin(3.0*xm*q - fabs(tol1*q), fabs(e*q))) {
                e = d;               /* accept the interpolation */
                d = p/q;
            } else {
                d = xm; e = d;       /* fall back to bisection */
            }
        } else {
            d = xm; e = d;           /* bisection */
        }
        a = b; fa = fb;
        b += fabs(d) > tol1 ? d : (xm > 0.0 ? tol1 : -tol1);
        fb = rt_dopri5_dense1(rc, n, i, b) - value;
        if ((fb > 0.0) == (fc > 0.0)) {  /* keep the root between b and c */
            c = a; fc = fa; d = b - a; e = d;
        }
    }
    return b;
}

/* Appends (t, x) as output row *rows if it is below max_rows; *rows counts
 * every row produced, stored or not. */
static void rt_dopri5_row(double t, const double *x, int n, double *out_t, double *out_x,
                          long max_rows, long *rows)
{
    if (out_t && *rows < max_rows) {
        out_t[*rows] = t;
        for (int i = 0; i < n; ++i) out_x[*rows*n + i] = x[i];
    }
    ++*rows;
}

/* Hairer's initial step guess (HINIT, order 5) from x, f0 = f(t, x), with
 * norms over the first n_err states; one RHS call, x1 and f1 are scratch. */
static double rt_dopri5_h_init(rt_rhs_fn f, const double *p, const rt_context *ctx, int n,
                               int n_err, double t, const double *x, const double *f0, double rtol,
                               double atol, double hmax, double *x1, double *f1, double *w)
{
    double dnf = 0.0, dny = 0.0, der2 = 0.0, h, h1;
    for (int i = 0; i < n_err; ++i) {
        double sk = atol + rtol*fabs(x[i]);
        dnf += (f0[i]/sk)*(f0[i]/sk);
        dny += (x[i]/sk)*(x[i]/sk);
    }
    h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01*sqrt(dny/dnf);
    h = fmin(h, hmax);
    /* explicit Euler step to estimate the second derivative */
    for (int i = 0; i < n; ++i) x1[i] = x[i] + h*f0[i];
    f(t + h, x1, p, ctx, w, f1);
    for (int i = 0; i < n_err; ++i) {
        double sk = atol + rtol*fabs(x[i]);
        der2 += ((f1[i] - f0[i])/sk)*((f1[i] - f0[i])/sk);
    }
    der2 = sqrt(der2)/h;
    if (!isfinite(der2)) return h;   /* the Euler step left the model's domain */
    /* h^5 * max(|f0|, |f'|) = 0.01 */
    double der12 = fmax(der2, sqrt(dnf));
    h1 = der12 <= 1e-15 ? fmax(1e-6, h*1e-3) : pow(0.01/der12, 0.2);
    return fmin(fmin(100.0*h, h1), hmax);
}

/* Integrates n states from t0 to t_end > t0 with absolute and relative
 * tolerances atol, rtol: a step is accepted when the RMS over i < n_err of
 *     err_i / (atol + rtol max(|x_i|, |x_new_i|))
 * is <= 1, err being the difference of the 5th- and 4th-order solutions.
 * n_err <= 0 or > n means all n states; with the variational equations
 * appended (rt_tangent_rhs) it is the model's own states.
 *
 * x         in: the initial state; out: the final state (at t_end, at the
 *           terminal event, or the last finite accepted state).
 * ctrl      step-size control state, in and out: ctrl[0] the step (in:
 *           <= 0 selects Hairer's automatic guess, one RHS call; out: the
 *           step the controller proposes next, ignoring the shortening of
 *           the last step to land on t_end), ctrl[1] the error of the last
 *           accepted step (in: <= 0 for none), ctrl[2] (out only) the time
 *           reached.  Passing the same array to the next call continues
 *           the run as if it had not stopped.
 *           hmax bounds the step (<= 0: t_end - t0).
 * max_steps bound on the attempted (accepted + rejected) steps.
 * out_dt    > 0: output rows at t0 + k out_dt (k = 0, 1, ...) from the dense
 *           output, then the final state if it is not the last grid row;
 *           <= 0: the initial state and the state after every accepted step.
 *           Either way the last row produced is the final state.  Rows go
 *           to out_t / out_x (row-major, n per row; out_t may be NULL); at
 *           most max_out are stored, *n_out receives the number produced
 *           (larger than max_out when rows were dropped).
 * events    n_events event functions (see rt_event), checked at both ends
 *           of every accepted step; a sign change is located on the dense
 *           output to |dt| <= 1e-13 max(1, |t|) by Brent's method, without
 *           further RHS calls.  (Two crossings of the same event within one
 *           step cancel and are missed.)  Each event produces ev_t, its
 *           dense state ev_x (row-major) and ev_k (the event's number), in
 *           time order; at most max_ev are stored, *n_ev receives the number
 *           found.  terminal != 0 stops at the first event.
 * work      RT_DOPRI5_WORK(n, n_events) doubles; w is the model's scratch.
 * n_steps, n_rejected, n_rhs receive the accepted and rejected steps and
 *           the RHS calls (1 + [automatic first step] + 6 per attempted step).
 *
 * A step that produces a non-finite state, derivative or error estimate is
 * rejected and retried with a step 0.2 times as long.
 *
 * Returns RT_DOPRI5_DONE (0) at t_end; RT_DOPRI5_NONFINITE (1) when x0 or
 * f(t0, x0) is non-finite, or the step had to shrink below 1e-14 |t|
 * because of non-finite values; RT_DOPRI5_STEP_SMALL (2) when it did so to
 * meet the tolerance; RT_DOPRI5_MAX_STEPS (3); RT_DOPRI5_EVENT (4) at a
 * terminal event (x holds the event state). */
static int rt_dopri5(rt_rhs_fn f, const double *p, const rt_context *ctx, int n, int n_err,
                     double t0, double t_end, double *x,
                     double rtol, double atol, double *ctrl, double hmax,
                     long max_steps, double out_dt,
                     double *out_t, double *out_x, long max_out, long *n_out,
                     int n_events, const rt_event *events, int terminal,
                     double *ev_t, double *ev_x, int *ev_k, long max_ev, long *n_ev,
                     double *work, double *w,
                     long *n_steps, long *n_rejected, long *n_rhs)
{
    double *k1 = work, *k2 = work + n, *k3 = work + 2*n, *k4 = work + 3*n;
    double *k5 = work + 4*n, *k6 = work + 5*n, *k7 = work + 6*n;
    double *xs = work + 7*n;          /* stage arguments, then the new state */
    double *rc = work + 8*n;          /* 5 dense-output coefficient vectors */
    double *root = work + 13*n;       /* per event: theta of its root, or -1 */
    const double expo = 0.2 - 0.75*RT_DP_BETA;  /* PI controller: err^expo / errold^beta */
    double t = t0, h = 0.0, facold = ctrl[1] > 0.0 ? fmax(ctrl[1], 1e-4) : 1e-4, t_last_row = t0;
    double h_next = 0.0;              /* the controller's proposal, for ctrl[0] */
    long rows = 0, nev = 0, accepted = 0, rejected = 0, rhs = 0;
    int status = RT_DOPRI5_DONE, reject = 0, nonfinite = 0;
    /* uniform output grid t0 + k out_dt, k = 0..k_last (the last one may be
     * snapped to t_end); k_next is the next grid row to write */
    long k_next = 1, k_last = 0;
    const int dense_grid = out_dt > 0.0;

    if (hmax <= 0.0) hmax = t_end - t0;
    if (n_err <= 0 || n_err > n) n_err = n;
    if (dense_grid) {
        double kd = floor((t_end - t0)/out_dt + 1e-9);
        k_last = kd < 1e18 ? (long)kd : 1000000000000000000L;
    }

    /* initial row and derivative */
    rt_dopri5_row(t, x, n, out_t, out_x, max_out, &rows);
    f(t, x, p, ctx, w, k1);
    ++rhs;
    for (int i = 0; i < n; ++i)
        if (!isfinite(x[i]) || !isfinite(k1[i])) status = RT_DOPRI5_NONFINITE;
    if (status != RT_DOPRI5_DONE || !(t_end > t0)) goto finish;

    if (ctrl[0] > 0.0) {
        h = fmin(ctrl[0], hmax);
    } else {
        h = rt_dopri5_h_init(f, p, ctx, n, n_err, t, x, k1, rtol, atol, hmax, xs, k2, w);
        ++rhs;
    }
    h_next = h;

    for (;;) {
        int last = 0, finite = 1;
        double err = 0.0, fac11, fac, h_new, t_new;

        if (accepted + rejected >= max_steps) { status = RT_DOPRI5_MAX_STEPS; break; }
        if (!(fabs(h) >= 1e-14*fabs(t)) || h < 1e-300) {
            status = nonfinite ? RT_DOPRI5_NONFINITE : RT_DOPRI5_STEP_SMALL;
            break;
        }
        h_next = h;
        if (t + 1.01*h >= t_end) {   /* last step: land on t_end exactly */
            h = t_end - t;
            last = 1;
        }
        t_new = last ? t_end : t + h;

        /* the six new stages; k7 = f(t_new, x_new) with x_new in xs */
        for (int i = 0; i < n; ++i) xs[i] = x[i] + h*RT_DP_A21*k1[i];
        f(t + RT_DP_C2*h, xs, p, ctx, w, k2);
        for (int i = 0; i < n; ++i) xs[i] = x[i] + h*(RT_DP_A31*k1[i] + RT_DP_A32*k2[i]);
        f(t + RT_DP_C3*h, xs, p, ctx, w, k3);
        for (int i = 0; i < n; ++i)
            xs[i] = x[i] + h*(RT_DP_A41*k1[i] + RT_DP_A42*k2[i] + RT_DP_A43*k3[i]);
        f(t + RT_DP_C4*h, xs, p, ctx, w, k4);
        for (int i = 0; i < n; ++i)
            xs[i] = x[i] + h*(RT_DP_A51*k1[i] + RT_DP_A52*k2[i] + RT_DP_A53*k3[i]
                              + RT_DP_A54*k4[i]);
        f(t + RT_DP_C5*h, xs, p, ctx, w, k5);
        for (int i = 0; i < n; ++i)
            xs[i] = x[i] + h*(RT_DP_A61*k1[i] + RT_DP_A62*k2[i] + RT_DP_A63*k3[i]
                              + RT_DP_A64*k4[i] + RT_DP_A65*k5[i]);
        f(t + h, xs, p, ctx, w, k6);
        for (int i = 0; i < n; ++i)
            xs[i] = x[i] + h*(RT_DP_A71*k1[i] + RT_DP_A73*k3[i] + RT_DP_A74*k4[i]
                              + RT_DP_A75*k5[i] + RT_DP_A76*k6[i]);
        f(t_new, xs, p, ctx, w, k7);
        rhs += 6;

        /* error estimate, RMS norm over the first n_err states */
        for (int i = 0; i < n_err; ++i) {
            double e = h*(RT_DP_E1*k1[i] + RT_DP_E3*k3[i] + RT_DP_E4*k4[i]
                          + RT_DP_E5*k5[i] + RT_DP_E6*k6[i] + RT_DP_E7*k7[i]);
            double sk = atol + rtol*fmax(fabs(x[i]), fabs(xs[i]));
            err += (e/sk)*(e/sk);
        }
        for (int i = 0; i < n; ++i)
            if (!isfinite(xs[i]) || !isfinite(k7[i])) finite = 0;
        err = sqrt(err/n_err);
        if (!finite || !isfinite(err)) {
            /* left the model's domain (or overflowed): retry shorter */
            nonfinite = 1;
            reject = 1;
            ++rejected;
            h *= RT_DP_FAC_MIN;
            continue;
        }

        /* new step size: h_new/h in [FAC_MIN, FAC_MAX] */
        fac11 = pow(err, expo);
        fac = fac11/pow(facold, RT_DP_BETA);
        fac = fmax(1.0/RT_DP_FAC_MAX, fmin(1.0/RT_DP_FAC_MIN, fac/RT_DP_SAFE));
        h_new = h/fac;

        if (err > 1.0) {
            /* rejected: plain (I) control from this error only */
            h_new = h/fmin(1.0/RT_DP_FAC_MIN, fac11/RT_DP_SAFE);
            reject = 1;
            ++rejected;
            h = h_new;
            continue;
        }

        /* ---- accepted step [t, t_new] ---- */
        facold = fmax(err, 1e-4);
        nonfinite = 0;
        ++accepted;
        rt_dopri5_dense_coef(n, h, x, xs, k1, k3, k4, k5, k6, k7, rc);

        /* events: sign changes between the ends, roots on the dense output */
        double theta_stop = 1.0;   /* end of the part of the step kept */
        int first = -1;            /* the earliest event of this step */
        for (int e = 0; e < n_events; ++e) {
            const rt_event *ev = &events[e];
            double g0 = x[ev->index] - ev->value, g1 = xs[ev->index] - ev->value;
            int up = g0 < 0.0 && g1 >= 0.0, down = g0 > 0.0 && g1 <= 0.0;
            root[e] = -1.0;
            if ((up && ev->direction >= 0) || (down && ev->direction <= 0)) {
                double tol = 1e-13*fmax(1.0, fabs(t_new))/h;
                root[e] = rt_dopri5_event_root(rc, n, ev->index, ev->value, g0, g1, tol);
                if (first < 0 || root[e] < root[first]) first = e;
            }
        }
        if (first >= 0 && terminal) theta_stop = root[first];

        /* uniform output rows inside the kept part of the step */
        if (dense_grid) {
            double t_stop = theta_stop < 1.0 ? t + theta_stop*h : t_new;
            while (k_next <= k_last) {
                double tk = t0 + k_next*out_dt;
                if (k_next == k_last && fabs(tk - t_end) <= 1e-8*out_dt) tk = t_end;
                tk = fmin(tk, t_end);
                if (tk > t_stop) break;
                if (out_t && rows < max_out) {
                    out_t[rows] = tk;
                    if (tk == t_new) {
                        for (int i = 0; i < n; ++i) out_x[rows*n + i] = xs[i];
                    } else {
                        rt_dopri5_dense(rc, n, (tk - t)/h, out_x + rows*n);
                    }
                }
                ++rows;
                t_last_row = tk;
                ++k_next;
            }
        }

        /* event rows in time order (ties: by event number); one if terminal */
        if (first >= 0) {
            double th_prev = -1.0;
            int e_prev = -1;
            for (;;) {
                int next = -1;
                for (int e = 0; e < n_events; ++e) {
                    if (root[e] < 0.0) continue;
                    if (root[e] < th_prev || (root[e] == th_prev && e <= e_prev)) continue;
                    if (next < 0 || root[e] < root[next]) next = e;
                }
                if (next < 0) break;
                if (ev_t && nev < max_ev) {
                    ev_k[nev] = next;
                    if (root[next] < 1.0) {
                        ev_t[nev] = t + root[next]*h;
                        rt_dopri5_dense(rc, n, root[next], ev_x + nev*n);
                    } else {         /* on the step's end: the step's own state */
                        ev_t[nev] = t_new;
                        for (int i = 0; i < n; ++i) ev_x[nev*n + i] = xs[i];
                    }
                }
                ++nev;
                th_prev = root[next];
                e_prev = next;
                if (terminal) break;
            }
        }

        if (first >= 0 && terminal) {
            /* stop at the event: its dense state is the final state */
            if (theta_stop < 1.0) {
                t = t + theta_stop*h;
                rt_dopri5_dense(rc, n, theta_stop, x);
            } else {
                t = t_new;
                for (int i = 0; i < n; ++i) x[i] = xs[i];
            }
            status = RT_DOPRI5_EVENT;
            break;
        }

        /* advance; FSAL: the last stage is the next step's first */
        t = t_new;
        for (int i = 0; i < n; ++i) { x[i] = xs[i]; k1[i] = k7[i]; }
        if (!dense_grid) {
            rt_dopri5_row(t, x, n, out_t, out_x, max_out, &rows);
            t_last_row = t;
        }
        if (h_new > hmax) h_new = hmax;
        if (reject) h_new = fmin(h_new, h);   /* no growth right after a rejection */
        reject = 0;
        /* a last step shortened to land on t_end says little about the
         * next one: then keep the step it was planned with */
        h_next = last && h < h_next ? fmax(h_new, h_next) : h_new;
        if (last) break;
        h = h_new;
    }

finish:
    ctrl[0] = h_next > 0.0 ? h_next : h;
    ctrl[1] = facold;
    ctrl[2] = t;
    /* the final state is always the last output row */
    if (t > t_last_row) rt_dopri5_row(t, x, n, out_t, out_x, max_out, &rows);
    if (n_out) *n_out = rows;
    if (n_ev) *n_ev = nev;
    if (n_steps) *n_steps = accepted;
    if (n_rejected) *n_rejected = rejected;
    if (n_rhs) *n_rhs = rhs;
    return status;
}

/* ---- variational (tangent-linear) equations ------------------------- */
/* The model's state x (n) followed by k tangent vectors stored row-major
 * as an n x k matrix Y (Y[i*k + c]: component i of vector c), so that the
 * augmented state is X = [x, Y] of n (1 + k) doubles and
 *     dx/dt = f(t, x; p),   dY/dt = J(t, x) Y   (J = df/dx, sparse CSC).
 * With param >= 0, column param_col of Y is the sensitivity z = dx/dp of
 * parameter p[param] and gets the forcing df/dp, by a central difference
 * of f with step param_step (two more RHS calls):
 *     dz/dt = J z + (f(p + h) - f(p - h)) / (2 h).
 * The Jacobian is the generated one, so J Y is exact (no differences of
 * the flow); integrating X with rt_rk4 or rt_dopri5 (n_err = n: step
 * control on the state only) gives the flow's derivative, e.g. the
 * monodromy matrix of a periodic orbit with Y(0) = I.
 *
 * Use: fill an rt_tangent, point ctx.user at it (ctx otherwise the
 * model's context) and integrate rt_tangent_rhs for n (1 + k) states. */
typedef struct {
    rt_rhs_fn f;            /* the model's right-hand side */
    rt_jac_fn jac;          /* its sparse Jacobian values */
    const int *indptr;      /* CSC pattern: n + 1 column pointers */
    const int *indices;     /* row of each non-zero */
    int n;                  /* model states */
    int k;                  /* tangent vectors */
    int param;              /* parameter of the sensitivity column, or -1 */
    int param_col;          /* its column of Y */
    double param_step;      /* difference step of that parameter (> 0) */
    int n_params;           /* length of p (for the copy below) */
    double *jv;             /* scratch: nnz Jacobian values */
    double *p_shift;        /* scratch: n_params */
    double *f_plus;         /* scratch: n */
    double *f_minus;        /* scratch: n */
} rt_tangent;

/* The product is the hot loop of every tangent integration (553 non-zeros
 * times k = 58 columns for the vehicle).  On x86-64 Linux with GCC it is
 * also compiled for AVX2 and the variant is chosen at load time; AVX2
 * without FMA performs the same IEEE multiplications and additions in the
 * same order, so both variants give identical results. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define RT_HOT_LOOP __attribute__((target_clones("avx2", "default"), optimize("vect-cost-model=dynamic")))
#else
#define RT_HOT_LOOP
#endif

/* dY = J Y for the sparse J (CSC: indptr, indices, values jv) and the
 * row-major n x k matrices Y, dY. */
RT_HOT_LOOP
static void rt_sparse_times_dense(int n, int k, const int *indptr, const int *indices, const double *jv,
                                  const double *restrict Y, double *restrict dY)
{
    for (long q = 0; q < (long)n*k; ++q) dY[q] = 0.0;
    /* dY[i, :] += J[i, j] Y[j, :] for every structural non-zero (i, j) */
    for (int j = 0; j < n; ++j) {
        const double *Yj = Y + (long)j*k;
        for (int q = indptr[j]; q < indptr[j + 1]; ++q) {
            const double v = jv[q];
            double *dYi = dY + (long)indices[q]*k;
            for (int c = 0; c < k; ++c) dYi[c] += v*Yj[c];
        }
    }
}

static void rt_tangent_rhs(double t, const double *X, const double *p, const rt_context *ctx,
                           double *w, double *dX)
{
    const rt_tangent *T = (const rt_tangent *) ctx->user;
    const int n = T->n, k = T->k;
    double *dY = dX + n;
    T->f(t, X, p, ctx, w, dX);
    T->jac(t, X, p, ctx, w, T->jv);
    rt_sparse_times_dense(n, k, T->indptr, T->indices, T->jv, X + n, dY);
    if (T->param >= 0) {
        const double h = T->param_step;
        for (int i = 0; i < T->n_params; ++i) T->p_shift[i] = p[i];
        T->p_shift[T->param] = p[T->param] + h;
        T->f(t, X, T->p_shift, ctx, w, T->f_plus);
        T->p_shift[T->param] = p[T->param] - h;
        T->f(t, X, T->p_shift, ctx, w, T->f_minus);
        for (int i = 0; i < n; ++i)
            dY[(long)i*k + T->param_col] += (T->f_plus[i] - T->f_minus[i]) / (2.0*h);
    }
}

/* ---- ensembles: many trajectories of one model in one call ---------- */
/* An ensemble is n_members trajectories of the same right-hand side, each
 * with its own initial state and parameter vector (so several speeds or
 * disturbances go together), integrated by RK4 (rt_ens_rk4) or DOPRI5
 * (rt_ens_dopri5) on n_threads POSIX threads that take members one at a
 * time.  A member's arithmetic is exactly that of one rt_rk4 / rt_dopri5
 * call, in the same order, so its result does not depend on the number of
 * threads or their timing.  Each thread has its own scratch (the model's
 * work array among it); the context (tables) is shared, read only.
 *
 * What every trajectory records (rt_ens_watch), in C, while it runs:
 * - its status: RT_ENS_OK; RT_ENS_DIVERGED (a non-finite state, or a guarded
 *   state beyond diverge_limit); RT_ENS_FLANGE (a guarded state, the
 *   wheelsets' lateral displacement, beyond flange_limit: past the flange);
 *   RT_ENS_LIFT (a wheel-load output below lift_load); RT_ENS_MAX_STEPS and
 *   RT_ENS_STEP_SMALL (DOPRI5 only).  A member stops at the first of these.
 * - Poincare samples: the crossings of x[section_state[m]] = section_value[m] in
 *   section_direction, located on the cubic Hermite interpolant of the
 *   step (RK4: from the end states and their derivatives, which the next
 *   step computes anyway; DOPRI5: on its dense output), with the time, the
 *   whole state and, for each watched state, half its range (max - min)
 *   over the cycle since the previous crossing.
 * - stroboscopic samples every strobe_every steps (RK4), and the range of
 *   every watched state over the record.
 * Samples and ranges are kept from step record_from on (the steps before
 * are the settling).  A run may be split into several calls (chunks): the
 * per-member carry (last state, its derivative, the cycle's running range)
 * continues the records across calls exactly. */
#include <pthread.h>
#include <stdlib.h>

#define RT_ENS_OK 0
#define RT_ENS_DIVERGED 1
#define RT_ENS_FLANGE 2
#define RT_ENS_LIFT 3
#define RT_ENS_MAX_STEPS 4
#define RT_ENS_STEP_SMALL 5

typedef struct {
    int n_watch; const int *watch;      /* states whose ranges are recorded */
    int n_guard; const int *guard;      /* states bounded by flange_limit */
    double flange_limit;                /* > 0; <= 0: no flange check */
    double diverge_limit;               /* > 0; <= 0: no check beyond finiteness */
    rt_rhs_fn outputs;                  /* the model's outputs (NULL: no wheel-lift check) */
    int n_outputs;
    int n_load; const int *load;        /* output channels of the wheel loads */
    double lift_load;                   /* a wheel load below this [N] is wheel lift */
    long check_every;                   /* steps between wheel-load checks (RK4) */
    int section;                        /* state of the Poincare section, -1: none */
    int section_direction;              /* -1 falling, +1 rising, 0 both */
    long strobe_every;                  /* steps between stroboscopic samples, 0: none */
    long record_from;                   /* first step (counted from the run's start) of the record */
    long max_sections, max_strobe;      /* rows per member */
} rt_ens_watch;

/* The arrays of one ensemble, member-major (member m's block at m * size).
 * Carry (per member, RT_ENS_CARRY(n, n_watch) doubles) must be zeroed
 * before the first call of a run. */
#define RT_ENS_CARRY(n, n_watch) (2*(long)(n) + 2*(long)(n_watch) + 2)
typedef struct {
    int n_members, n, n_params, work_size;
    const double *p;             /* n_members x n_params */
    const double *section_value; /* n_members (or NULL: 0) */
    const int *section_state;    /* n_members: each member's section state (or NULL: W->section) */
    double *t;                   /* n_members: time reached */
    double *x;                   /* n_members x n: state (in: start, out: end) */
    double *carry;               /* n_members x RT_ENS_CARRY */
    int *status;                 /* n_members, RT_ENS_OK on the first call */
    long *steps;                 /* n_members: steps taken since the run's start */
    long *n_sec;                 /* n_members: Poincare samples found (stored: at most max_sections) */
    double *sec_t;               /* n_members x max_sections */
    double *sec_x;               /* n_members x max_sections x n */
    double *sec_range;           /* n_members x max_sections x n_watch */
    long *n_strobe;              /* n_members */
    double *strobe_t;            /* n_members x max_strobe */
    double *strobe_x;            /* n_members x max_strobe x n */
    double *rec_min, *rec_max;   /* n_members x n_watch */
    /* DOPRI5 only */
    double *ctrl;                /* n_members x 3 (step control, as rt_dopri5) */
    long *n_rhs;                 /* n_members: RHS calls */
} rt_ens_io;

/* Cubic Hermite interpolation on [0, 1] between (x0, f0 h) and (x1, f1 h). */
static inline double rt_hermite(double x0, double x1, double d0, double d1, double th)
{
    const double th2 = th*th, th3 = th2*th;
    return (2*th3 - 3*th2 + 1)*x0 + (th3 - 2*th2 + th)*d0 + (-2*th3 + 3*th2)*x1 + (th3 - th2)*d1;
}

/* Root in [0, 1] of the Hermite cubic of g between g0 and g1 of opposite
 * sign (slopes dg0, dg1 per unit theta): bisection safeguarding Newton. */
static double rt_hermite_root(double g0, double g1, double dg0, double dg1)
{
    double a = 0.0, b = 1.0, th = g0 / (g0 - g1);
    for (int it = 0; it < 60; ++it) {
        const double th2 = th*th;
        const double g = rt_hermite(g0, g1, dg0, dg1, th);
        const double dg = (6*th2 - 6*th)*g0 + (3*th2 - 4*th + 1)*dg0 + (-6*th2 + 6*th)*g1 + (3*th2 - 2*th)*dg1;
        if (g == 0.0) return th;
        if ((g > 0.0) == (g0 > 0.0)) a = th; else b = th;
        double next = dg != 0.0 ? th - g/dg : -1.0;
        if (!(next > a && next < b)) next = 0.5*(a + b);
        if (fabs(next - th) <= 1e-15) return next;
        th = next;
        if (b - a <= 1e-15) break;
    }
    return th;
}

typedef struct {
    const rt_ens_watch *W;
    const rt_ens_io *io;
    int m;
    double *cmin, *cmax;   /* the cycle's running range (carry) */
    double *lo, *hi;       /* the record's range */
} rt_ens_rec;

/* The section state of member m (-1: none). */
static inline int rt_ens_section_state(const rt_ens_watch *W, const rt_ens_io *io, int m)
{
    return io->section_state ? io->section_state[m] : W->section;
}

/* Appends a Poincare sample at theta of the step [t, t + h] from (x0, f0) to
 * (x1, f1), with the cycle's ranges, if the crossing is in the direction. */
static void rt_ens_section(rt_ens_rec *R, double t, double h, const double *x0, const double *f0,
                           const double *x1, const double *f1, double value)
{
    const rt_ens_watch *W = R->W;
    const rt_ens_io *io = R->io;
    const int n = io->n, m = R->m, s = rt_ens_section_state(W, io, m);
    const double g0 = x0[s] - value, g1 = x1[s] - value;
    const int up = g0 < 0.0 && g1 >= 0.0, down = g0 > 0.0 && g1 <= 0.0;
    if (!((up && W->section_direction >= 0) || (down && W->section_direction <= 0))) return;
    const double th = rt_hermite_root(g0, g1, h*f0[s], h*f1[s]);
    const long k = io->n_sec[m];
    if (k < W->max_sections) {
        double *xs = io->sec_x + ((long)m*W->max_sections + k)*n;
        double *rg = io->sec_range + ((long)m*W->max_sections + k)*W->n_watch;
        io->sec_t[(long)m*W->max_sections + k] = t + th*h;
        for (int i = 0; i < n; ++i) xs[i] = rt_hermite(x0[i], x1[i], h*f0[i], h*f1[i], th);
        for (int j = 0; j < W->n_watch; ++j) rg[j] = 0.5*(R->cmax[j] - R->cmin[j]);
    }
    io->n_sec[m] = k + 1;
    for (int j = 0; j < W->n_watch; ++j) R->cmin[j] = R->cmax[j] = x1[W->watch[j]];
}

/* Status of a state against the guards: RT_ENS_OK, _DIVERGED or _FLANGE (the first n states checked finite). */
static int rt_ens_guard(const rt_ens_watch *W, const double *x, int n)
{
    for (int i = 0; i < n; ++i) if (!isfinite(x[i])) return RT_ENS_DIVERGED;
    for (int j = 0; j < W->n_guard; ++j) {
        const double a = fabs(x[W->guard[j]]);
        if (W->diverge_limit > 0.0 && a > W->diverge_limit) return RT_ENS_DIVERGED;
        if (W->flange_limit > 0.0 && a > W->flange_limit) return RT_ENS_FLANGE;
    }
    return RT_ENS_OK;
}

/* RT_ENS_LIFT when a wheel load at (t, x) is below the limit; out: n_outputs scratch. */
static int rt_ens_lift(const rt_ens_watch *W, rt_rhs_fn outputs, double t, const double *x, const double *p,
                       const rt_context *ctx, double *w, double *out)
{
    if (!outputs || W->n_load == 0) return RT_ENS_OK;
    outputs(t, x, p, ctx, w, out);
    for (int j = 0; j < W->n_load; ++j) if (out[W->load[j]] < W->lift_load) return RT_ENS_LIFT;
    return RT_ENS_OK;
}

/* A stroboscopic sample of the state after j steps (at time t) when j is a sampling step of the record. */
static void rt_ens_strobe(const rt_ens_watch *W, const rt_ens_io *io, int m, long j, double t, const double *x)
{
    if (W->strobe_every <= 0 || j < W->record_from || (j - W->record_from) % W->strobe_every != 0) return;
    const long k = io->n_strobe[m];
    if (k < W->max_strobe) {
        io->strobe_t[(long)m*W->max_strobe + k] = t;
        for (int i = 0; i < io->n; ++i) io->strobe_x[((long)m*W->max_strobe + k)*io->n + i] = x[i];
    }
    io->n_strobe[m] = k + 1;
}

/* Records the state at step `step` (global count) into the record ranges. */
static void rt_ens_note(rt_ens_rec *R, const double *x)
{
    const rt_ens_watch *W = R->W;
    double *lo = R->lo, *hi = R->hi;
    for (int j = 0; j < W->n_watch; ++j) {
        const double v = x[W->watch[j]];
        if (v < lo[j]) lo[j] = v;
        if (v > hi[j]) hi[j] = v;
        if (v < R->cmin[j]) R->cmin[j] = v;
        if (v > R->cmax[j]) R->cmax[j] = v;
    }
}

/* Carry layout: [valid, cycle_started, x_prev (n), f_prev (n), cmin (n_watch), cmax (n_watch)]. */
static void rt_ens_start_record(rt_ens_rec *R, const double *x)
{
    const rt_ens_watch *W = R->W;
    double *lo = R->lo, *hi = R->hi;
    for (int j = 0; j < W->n_watch; ++j) lo[j] = hi[j] = R->cmin[j] = R->cmax[j] = x[W->watch[j]];
}

typedef struct {
    rt_rhs_fn f;
    const rt_context *ctx;
    const rt_ens_watch *W;
    const rt_ens_io *io;
    double t0, dt;           /* the run's start time and step: step k is at t0 + k dt */
    long nsteps;             /* steps in this call */
    /* DOPRI5 */
    double t_end, rtol, atol, hmax, check_dt, record_t;
    long max_steps;
} rt_ens_job;

/* Scratch doubles per thread. */
static long rt_ens_scratch(const rt_ens_io *io, const rt_ens_watch *W)
{
    return 16L*io->n + io->work_size + W->n_outputs + 16 + RT_ENS_CARRY(io->n, W->n_watch) + 2L*W->n_watch;
}

/* One member, RK4: rt_rk4's arithmetic, with the watch. */
static void rt_ens_rk4_member(const rt_ens_job *J, int m, double *scratch)
{
    const rt_ens_io *io = J->io;
    const rt_ens_watch *W = J->W;
    const int n = io->n;
    const double dt = J->dt;
    const double *p = io->p + (long)m*io->n_params;
    const long n_carry = RT_ENS_CARRY(n, W->n_watch);
    double *k1 = scratch, *k2 = scratch + n, *k3 = scratch + 2*n, *k4 = scratch + 3*n, *xt = scratch + 4*n;
    double *w = scratch + 5*n, *out = w + io->work_size;
    /* the member's state, carry and record range are worked on in this thread's scratch and copied back at
     * the end: the members' rows of the shared arrays are adjacent, and writing them every step from two
     * threads would make their common cache lines travel between the cores */
    double *x = out + W->n_outputs, *carry = x + n, *lo = carry + n_carry, *hi = lo + W->n_watch;
    double *x_shared = io->x + (long)m*n, *carry_shared = io->carry + (long)m*n_carry;
    double *lo_shared = io->rec_min + (long)m*W->n_watch, *hi_shared = io->rec_max + (long)m*W->n_watch;
    double *x_prev = carry + 2, *f_prev = carry + 2 + n;
    rt_ens_rec R = { W, io, m, carry + 2 + 2*n, carry + 2 + 2*n + W->n_watch, lo, hi };
    const double value = io->section_value ? io->section_value[m] : 0.0;
    if (io->status[m] != RT_ENS_OK) return;
    for (int i = 0; i < n; ++i) x[i] = x_shared[i];
    for (long i = 0; i < n_carry; ++i) carry[i] = carry_shared[i];
    for (int j = 0; j < W->n_watch; ++j) { lo[j] = lo_shared[j]; hi[j] = hi_shared[j]; }
    long step = io->steps[m];
    const long last = step + J->nsteps;
    int status = rt_ens_guard(W, x, n);
    for (; status == RT_ENS_OK && step < last; ++step) {
        const double t = J->t0 + step*dt;
        int finite = 1;
        J->f(t, x, p, J->ctx, w, k1);
        if (step >= W->record_from) {
            if (step == W->record_from || carry[0] == 0.0) rt_ens_start_record(&R, x);
            else {
                rt_ens_note(&R, x);
                if (rt_ens_section_state(W, io, m) >= 0) rt_ens_section(&R, t - dt, dt, x_prev, f_prev, x, k1, value);
            }
            if (step == 0) rt_ens_strobe(W, io, m, 0, J->t0, x);
            carry[0] = 1.0;
            for (int i = 0; i < n; ++i) { x_prev[i] = x[i]; f_prev[i] = k1[i]; }
        }
        if (W->check_every > 0 && step % W->check_every == 0) {
            status = rt_ens_lift(W, W->outputs, t, x, p, J->ctx, w, out);
            if (status != RT_ENS_OK) break;
        }
        for (int i = 0; i < n; ++i) xt[i] = x[i] + 0.5*dt*k1[i];
        J->f(t + 0.5*dt, xt, p, J->ctx, w, k2);
        for (int i = 0; i < n; ++i) xt[i] = x[i] + 0.5*dt*k2[i];
        J->f(t + 0.5*dt, xt, p, J->ctx, w, k3);
        for (int i = 0; i < n; ++i) xt[i] = x[i] + dt*k3[i];
        J->f(t + dt, xt, p, J->ctx, w, k4);
        for (int i = 0; i < n; ++i) {
            xt[i] = x[i] + dt/6.0*(k1[i] + 2.0*k2[i] + 2.0*k3[i] + k4[i]);
            if (!isfinite(xt[i])) finite = 0;
        }
        if (!finite) { status = RT_ENS_DIVERGED; break; }
        for (int i = 0; i < n; ++i) x[i] = xt[i];
        status = rt_ens_guard(W, x, 0);   /* finite: checked above */
        rt_ens_strobe(W, io, m, step + 1, J->t0 + (step + 1)*dt, x);
    }
    for (int i = 0; i < n; ++i) x_shared[i] = x[i];
    for (long i = 0; i < n_carry; ++i) carry_shared[i] = carry[i];
    for (int j = 0; j < W->n_watch; ++j) { lo_shared[j] = lo[j]; hi_shared[j] = hi[j]; }
    io->steps[m] = step;
    io->t[m] = J->t0 + step*dt;
    io->status[m] = status;
}

/* One member, DOPRI5 from io->t[m] to t_end, in segments of check_dt (the
 * guards and wheel loads are checked at their ends; the step control goes
 * on across them), the Poincare samples as events on the dense output
 * (without cycle ranges: sec_range is 0), the record ranges at the ends of
 * the segments from record_t on. */
#define RT_ENS_EVENTS_PER_SEGMENT 16
static void rt_ens_dopri5_member(const rt_ens_job *J, int m, double *scratch)
{
    const rt_ens_io *io = J->io;
    const rt_ens_watch *W = J->W;
    const int n = io->n;
    const double *p = io->p + (long)m*io->n_params;
    double *x = io->x + (long)m*n;
    double *ctrl = io->ctrl + 3L*m;
    double *carry = io->carry + (long)m*RT_ENS_CARRY(n, W->n_watch);
    double *w = scratch, *out = w + io->work_size, *work = out + W->n_outputs + 1;
    double *ev_x = work + RT_DOPRI5_WORK(n, 1);
    double ev_t[RT_ENS_EVENTS_PER_SEGMENT];
    int ev_k[RT_ENS_EVENTS_PER_SEGMENT];
    rt_event ev;
    const int s_state = rt_ens_section_state(W, io, m);
    ev.index = s_state >= 0 ? s_state : 0;
    ev.value = io->section_value ? io->section_value[m] : 0.0;
    ev.direction = W->section_direction;
    const int n_events = s_state >= 0 ? 1 : 0;
    if (io->status[m] != RT_ENS_OK) return;
    double t = io->t[m];
    int status = rt_ens_guard(W, x, n);
    const double t_tol = 1e-12*fmax(1.0, fabs(J->t_end));   /* a remnant below this is no segment */
    while (status == RT_ENS_OK && t < J->t_end - t_tol) {
        const double t_next = t + J->check_dt > J->t_end - 0.01*J->check_dt ? J->t_end : t + J->check_dt;
        const long room = J->max_steps - io->steps[m];
        long n_ev = 0, acc = 0, rej = 0, rhs = 0;
        if (room <= 0) { status = RT_ENS_MAX_STEPS; break; }
        int st = rt_dopri5(J->f, p, J->ctx, n, n, t, t_next, x, J->rtol, J->atol, ctrl, J->hmax, room, 0.0,
                           NULL, NULL, 0, NULL, n_events, &ev, 0, ev_t, ev_x, ev_k, RT_ENS_EVENTS_PER_SEGMENT,
                           &n_ev, work, w, &acc, &rej, &rhs);
        io->steps[m] += acc + rej;
        io->n_rhs[m] += rhs;
        for (long e = 0; e < n_ev && e < RT_ENS_EVENTS_PER_SEGMENT; ++e) {
            if (ev_t[e] < J->record_t) continue;
            const long k = io->n_sec[m];
            if (k < W->max_sections) {
                io->sec_t[(long)m*W->max_sections + k] = ev_t[e];
                for (int i = 0; i < n; ++i) io->sec_x[((long)m*W->max_sections + k)*n + i] = ev_x[e*n + i];
                for (int j = 0; j < W->n_watch; ++j)
                    io->sec_range[((long)m*W->max_sections + k)*W->n_watch + j] = 0.0;
            }
            io->n_sec[m] = k + 1;
        }
        t = ctrl[2];
        if (st == RT_DOPRI5_NONFINITE) { status = RT_ENS_DIVERGED; break; }
        if (st == RT_DOPRI5_STEP_SMALL) { status = RT_ENS_STEP_SMALL; break; }
        if (st == RT_DOPRI5_MAX_STEPS) { status = RT_ENS_MAX_STEPS; break; }
        status = rt_ens_guard(W, x, n);
        if (status == RT_ENS_OK) status = rt_ens_lift(W, W->outputs, t, x, p, J->ctx, w, out);
        if (t >= J->record_t) {
            double *lo = io->rec_min + (long)m*W->n_watch, *hi = io->rec_max + (long)m*W->n_watch;
            for (int j = 0; j < W->n_watch; ++j) {
                const double v = x[W->watch[j]];
                if (carry[0] == 0.0 || v < lo[j]) lo[j] = v;
                if (carry[0] == 0.0 || v > hi[j]) hi[j] = v;
            }
            carry[0] = 1.0;
        }
    }
    io->t[m] = t;
    io->status[m] = status;
}

typedef struct {
    const rt_ens_job *job;
    void (*member)(const rt_ens_job *, int, double *);
    long scratch;
    long next;
    int failed;
} rt_ens_pool;

static void *rt_ens_worker(void *arg)
{
    rt_ens_pool *P = (rt_ens_pool *) arg;
    double *scratch = (double *) malloc(sizeof(double) * (size_t) P->scratch);
    if (!scratch) { __atomic_store_n(&P->failed, 1, __ATOMIC_SEQ_CST); return NULL; }
    for (;;) {
        const long m = __atomic_fetch_add(&P->next, 1, __ATOMIC_SEQ_CST);
        if (m >= P->job->io->n_members) break;
        P->member(P->job, (int) m, scratch);
    }
    free(scratch);
    return NULL;
}

/* Runs every member on up to n_threads threads (the calling one among
 * them).  Returns 0, or -1 when scratch memory could not be allocated (the
 * members not run keep their state). */
static int rt_ens_run(const rt_ens_job *J, void (*member)(const rt_ens_job *, int, double *), int n_threads)
{
    rt_ens_pool P = { J, member, 0, 0, 0 };
    pthread_t tid[64];
    int started = 0;
    P.scratch = rt_ens_scratch(J->io, J->W) + RT_DOPRI5_WORK(J->io->n, 1)
                + (long)RT_ENS_EVENTS_PER_SEGMENT*J->io->n;
    if (n_threads > J->io->n_members) n_threads = J->io->n_members;
    if (n_threads > 64) n_threads = 64;
    for (int k = 1; k < n_threads; ++k) {
        if (pthread_create(&tid[started], NULL, rt_ens_worker, &P) != 0) break;  /* fewer threads */
        ++started;
    }
    rt_ens_worker(&P);
    for (int k = 0; k < started; ++k) pthread_join(tid[k], NULL);
    return P.failed ? -1 : 0;
}

static int rt_ens_rk4(const rt_ens_job *J, int n_threads)
{
    return rt_ens_run(J, rt_ens_rk4_member, n_threads);
}

static int rt_ens_dopri5(const rt_ens_job *J, int n_threads)
{
    return rt_ens_run(J, rt_ens_dopri5_member, n_threads);
}

#endif /* RAILSIM_RT_H */
