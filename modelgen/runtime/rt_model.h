/*
 * modelgen model ABI: what a generated model file is compiled with, and what
 * it exports.
 *
 * A model is one C file, compiled alone into a shared library.  It includes
 * this header for the runtime tables it reads and the helpers it calls:
 *
 * - rt_cubic_table: uniform-grid piecewise-cubic tables with several channels
 *   (wheel-rail contact geometry versus wheelset lateral displacement); the
 *   generated code locates the interval once and evaluates only the channels
 *   and derivative orders it needs, so that the Jacobian is exact.
 * - rt_pwl_table: odd-symmetric piecewise-linear characteristics (nonlinear
 *   dampers, bump stops) with slope and exact inverse.
 * - rt_sat_eps: Shen-Hedrick-Elkins creep-force saturation factor and its
 *   partial derivatives.
 *
 * and exports one symbol, RT_MODEL_SYMBOL: a function returning its
 * rt_model record (sizes, Jacobian sparsity, the four functions, metadata
 * JSON).  The integrators live in the runtime (rt.h, compiled once into
 * modelgen._runtime) and call a model only through that record.
 *
 * Everything here is static so that several models can live in one process.
 */
#ifndef MODELGEN_RT_MODEL_H
#define MODELGEN_RT_MODEL_H

#include <math.h>
#include <stddef.h>

/* A uniform grid y_k = y0 + k*dy, k = 0..n_nodes-1.  coef holds, for every
 * interval k and channel c, the four coefficients of the local cubic in the
 * normalised coordinate s = (y - y_k)/dy in [0, 1]:
 *     value = c0 + s*(c1 + s*(c2 + s*c3)),
 * laid out as coef[((k*n_channels) + c)*4 + j]. */
typedef struct {
    int n_nodes;
    int n_channels;
    double y0;
    double dy;
    const double *coef;
} rt_cubic_table;

/* Odd-symmetric piecewise-linear characteristic f(v) given for v >= 0 by
 * strictly increasing abscissae v[0] = 0 < v[1] < ... and values f[0] = 0,
 * f[k] non-decreasing.  f(-v) = -f(v); beyond the last point the last slope
 * continues. */
typedef struct {
    int n;
    const double *v;
    const double *f;
    const double *slope;      /* (f[k+1] - f[k]) / (v[k+1] - v[k]), n - 1 values */
    const double *inv_slope;  /* its reciprocal (0 where the slope is 0) */
} rt_pwl_table;

/* Runtime inputs of a right-hand side: the model's tables, and a pointer
 * for wrappers built on top of a model (rt_tangent_rhs reads its
 * rt_tangent there); generated models ignore `user`. */
typedef struct {
    int n_cubic;
    const rt_cubic_table *cubic;
    int n_pwl;
    const rt_pwl_table *pwl;
    void *user;
} rt_context;

/* Signature of every generated right-hand side:
 * dx = f(t, x; p), w is a scratch work array of the model's size. */
typedef void (*rt_rhs_fn)(double t, const double *x, const double *p,
                          const rt_context *ctx, double *w, double *dx);

/* Signature of the generated sparse Jacobian: the structurally non-zero
 * entries of df/dx at (t, x) in the model's CSC order
 * (model_jac_indptr / model_jac_indices). */
typedef void (*rt_jac_fn)(double t, const double *x, const double *p,
                          const rt_context *ctx, double *w, double *jv);

/* ---- cubic tables --------------------------------------------------- */

/* Locates y in T: returns the coefficients of its interval (all channels)
 * and the local coordinate *s.  Beyond the grid the end interval is used
 * with s outside [0, 1]; tables are installed with one linear interval added
 * at each end, so that is a linear extension.  A NaN y gives a NaN s. */
static const double *rt_cubic_locate(const rt_cubic_table *T, double y, double *s)
{
    const int nint = T->n_nodes - 1;
    double u = (y - T->y0) / T->dy;
    int k = 0;
    if (u >= 1.0) k = u >= (double)nint ? nint - 1 : (int)u;
    *s = u - k;
    return T->coef + (size_t)k * T->n_channels * 4;
}

/* Value, first and second derivative of one channel's cubic q[0..3] at s;
 * inv_dy = 1/dy converts derivatives to the table's abscissa. */
static inline double rt_cubic0(const double *q, double s)
{
    return q[0] + s*(q[1] + s*(q[2] + s*q[3]));
}

static inline double rt_cubic1(const double *q, double s, double inv_dy)
{
    return (q[1] + s*(2.0*q[2] + 3.0*s*q[3])) * inv_dy;
}

static inline double rt_cubic2(const double *q, double s, double inv_dy)
{
    return (2.0*q[2] + 6.0*s*q[3]) * inv_dy * inv_dy;
}

/* ---- odd-symmetric piecewise-linear characteristics ----------------- */

static int rt_pwl_segment(const double *abscissa, int n, double a)
{
    /* index k such that abscissa[k] <= a < abscissa[k+1]; n-2 beyond the end.
     * Characteristics have a handful of points: a linear scan is fastest. */
    int k = 0;
    while (k < n - 2 && a >= abscissa[k + 1]) ++k;
    return k;
}

static double rt_pwl(const rt_pwl_table *T, double v)
{
    double a = fabs(v);
    int k = rt_pwl_segment(T->v, T->n, a);
    double r = T->f[k] + T->slope[k] * (a - T->v[k]);
    return v < 0.0 ? -r : r;
}

static double rt_pwl_slope(const rt_pwl_table *T, double v)
{
    return T->slope[rt_pwl_segment(T->v, T->n, fabs(v))];
}

/* Inverse of a strictly increasing characteristic: v such that f(v) = F. */
static double rt_pwl_inv(const rt_pwl_table *T, double F)
{
    double a = fabs(F);
    int k = rt_pwl_segment(T->f, T->n, a);
    double r = T->v[k] + T->inv_slope[k] * (a - T->f[k]);
    return F < 0.0 ? -r : r;
}

static double rt_pwl_inv_slope(const rt_pwl_table *T, double F)
{
    return T->inv_slope[rt_pwl_segment(T->f, T->n, fabs(F))];
}

/* ---- creep-force saturation (Shen, Hedrick, Elkins) ----------------- */
/* eps(Fx, Fy, Fmax) = F'/F with F = sqrt(Fx^2 + Fy^2), u = F/Fmax:
 *   eps = 1 - u/3 + u^2/27   (u < 3),   eps = 1/u   (u >= 3).
 * Written this way eps*Fx is smooth at F = 0, where the partial derivatives
 * below are bounded (they are defined as 0 at F = 0). */
static double rt_sat_eps(double fx, double fy, double fmax)
{
    double F = sqrt(fx*fx + fy*fy);
    double u = F / fmax;
    if (u < 3.0) return 1.0 - u/3.0 + u*u/27.0;
    return 1.0 / u;
}

static double rt_sat_deps_du(double u)
{
    if (u < 3.0) return -1.0/3.0 + 2.0*u/27.0;
    return -1.0 / (u*u);
}

static double rt_sat_eps_dfx(double fx, double fy, double fmax)
{
    double F = sqrt(fx*fx + fy*fy);
    if (F == 0.0) return 0.0;
    return rt_sat_deps_du(F / fmax) * (fx / F) / fmax;
}

static double rt_sat_eps_dfy(double fx, double fy, double fmax)
{
    double F = sqrt(fx*fx + fy*fy);
    if (F == 0.0) return 0.0;
    return rt_sat_deps_du(F / fmax) * (fy / F) / fmax;
}

static double rt_sat_eps_dfmax(double fx, double fy, double fmax)
{
    double F = sqrt(fx*fx + fy*fy);
    double u = F / fmax;
    return -rt_sat_deps_du(u) * u / fmax;
}

/* ---- cube root of a load ratio, guarded against wheel lift ---------- */
/* Newton's iteration for x^(-1/3), which needs no division, from a
 * bit-level first guess (within ~5 %); cbrt(x) = x * r^2.  Five steps reach
 * full double precision for every positive normal number, several times
 * faster than libm's cbrt.  Below RT_CBRT_FLOOR (wheel lift) the value is held. */
#define RT_CBRT_FLOOR 1e-6
static inline double rt_cbrt_fast(double x)
{
    union { double d; unsigned long long u; } v = { x };
    v.u = 0x553EF0FF289DD796ull - v.u / 3u;   /* x^(-1/3) to a few per cent */
    double r = v.d;
    const double third = 1.0 / 3.0;
    /* unrolled, branch-free: independent calls can overlap in the pipeline */
    r = r * (4.0 - x * r * r * r) * third;
    r = r * (4.0 - x * r * r * r) * third;
    r = r * (4.0 - x * r * r * r) * third;
    r = r * (4.0 - x * r * r * r) * third;
    r = r * (4.0 - x * r * r * r) * third;
    return x * r * r;
}

static inline double rt_cbrtp(double x)
{
    return rt_cbrt_fast(x > RT_CBRT_FLOOR ? x : RT_CBRT_FLOOR);
}

static double rt_cbrtp_d(double x)
{
    if (x <= RT_CBRT_FLOOR) return 0.0;
    double c = rt_cbrt_fast(x);
    return 1.0 / (3.0 * c * c);
}

/* ---- the model ABI --------------------------------------------------- */

/* Bump when rt_model or a function signature changes: a library of another
 * ABI is refused with a message to rebuild it. */
#define RT_MODEL_ABI 1
#define RT_MODEL_SYMBOL "modelgen_model_v1"

/* The dense Jacobian df/dx, row-major n x n. */
typedef void (*rt_dense_jac_fn)(double t, const double *x, const double *p,
                                const rt_context *ctx, double *w, double *J);

typedef struct {
    int abi;                 /* RT_MODEL_ABI */
    int n_states;
    int n_params;
    int work_size;           /* doubles of the scratch array w of every call */
    int jac_nnz;
    int n_outputs;
    int n_cubic;             /* runtime tables the model reads (slots 0..n-1) */
    int n_pwl;
    const int *jac_indptr;   /* CSC pattern of df/dx: n_states + 1 entries */
    const int *jac_indices;  /* jac_nnz row indices */
    rt_rhs_fn rhs;           /* dx = f(t, x; p) */
    rt_dense_jac_fn jac;     /* dense df/dx */
    rt_jac_fn jac_values;    /* the jac_nnz entries in CSC order */
    rt_rhs_fn outputs;       /* the n_outputs output channels */
    const char *metadata;    /* JSON: names, units, roles of states, parameters, outputs, tables */
} rt_model;

typedef const rt_model *(*rt_model_entry)(void);

#if defined(_WIN32)
#define RT_EXPORT __declspec(dllexport)
#else
#define RT_EXPORT __attribute__((visibility("default")))
#endif

#endif /* MODELGEN_RT_MODEL_H */
