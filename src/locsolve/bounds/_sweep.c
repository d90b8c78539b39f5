/* One reduction sweep of a box, compiled (locsolve.bounds.kernel).
 *
 * This is the numpy pipeline of locsolve.bounds.contract.sweep_numpy -- projection.project,
 * line.reduce_line, projection.backproject and the intersection over the combinations --
 * written as loops over one box, one axis and one point or pair at a time, depth first over
 * the projection levels.  Every bound is computed with the very IEEE double operations of the
 * numpy code, in the same order (no reassociation, no fused multiply-add: see setup.py), and
 * min/max propagate NaN as np.minimum/np.maximum do, so the results are bitwise those of the
 * numpy path (tests/bounds/test_sweep_kernel.py checks it).  Read the numpy code for the mathematics;
 * the comments here only say which numpy line a loop mirrors.
 *
 * The combinations of one sweep are independent (each one alone is a necessary condition and
 * their results are intersected), so the depth-first order changes nothing.
 *
 * Speed, without changing a bit: plain min/max where no NaN can occur (reduce_box says when),
 * AVX2 for the rows of Algorithm 1 and projection's pair loop where the processor has it
 * (chosen at import; lanes do the scalar operations), and three exact shortcuts, each said
 * where it is used: the loose candidates of fallback() are needed only where the exact ones
 * miss, an allowance max(f(a), f(b)) = f(max(a, b)) for a monotone rounded f, and an axis found
 * empty is back-projected again NaN-exact.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "../_buffers.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double rel, atol, operand_rel, slack, min_axis;
    int monotone;
} Consts;

#define INLINE static inline __attribute__((always_inline))

/* np.maximum / np.minimum: a NaN operand wins */
INLINE double mx(double a, double b) { return (a > b || a != a) ? a : b; }
INLINE double mn(double a, double b) { return (a < b || a != a) ? a : b; }

/* The same where no operand can be NaN (fast: one maxsd/minsd).  ``safe`` is a constant at
 * every call site (the functions below are instantiated twice), see reduce_box on when the
 * fast ones give the same results. */
INLINE double MX(int safe, double a, double b) { return safe ? mx(a, b) : (a > b ? a : b); }
INLINE double MN(int safe, double a, double b) { return safe ? mn(a, b) : (a < b ? a : b); }

/* interval.widen */
INLINE void widen_r(double rel, double *lo, double *hi, double atol)
{
    *lo = *lo - (rel * fabs(*lo) + atol);
    *hi = *hi + (rel * fabs(*hi) + atol);
}

#define widen(C, lo, hi, atol) widen_r((C)->rel, lo, hi, atol)

/* interval.square_iv */
INLINE void square_iv(int safe, double lo, double hi, double *slo, double *shi)
{
    double a = lo * lo, b = hi * hi;
    *shi = MX(safe, a, b);
    *slo = (lo <= 0.0 && hi >= 0.0) ? 0.0 : MN(safe, a, b);
}

/* projection._div_pos */
INLINE void div_pos(double nlo, double nhi, double dlo, double dhi, double *qlo, double *qhi)
{
    *qlo = nlo >= 0 ? nlo / dhi : nlo / dlo;
    *qhi = nhi >= 0 ? nhi / dlo : nhi / dhi;
}

/* interval.hull_of_intersections; returns e1 & e2 */
INLINE int hoi(int safe, double lo, double hi, double alo, double ahi, double blo, double bhi,
                      double *olo, double *ohi)
{
    double l1 = MX(safe, lo, alo), h1 = MN(safe, hi, ahi);
    double l2 = MX(safe, lo, blo), h2 = MN(safe, hi, bhi);
    int e1 = l1 > h1, e2 = l2 > h2;
    *olo = e1 ? l2 : (e2 ? l1 : MN(safe, l1, l2));
    *ohi = e1 ? h2 : (e2 ? h1 : MX(safe, h1, h2));
    return e1 & e2;
}

/* interval.fallback_hull with exact (a, b) and loose (c, d) candidates */
INLINE int fallback(int safe, double lo, double hi,
                           double alo, double ahi, double blo, double bhi,
                           double clo, double chi, double dlo, double dhi,
                           double *olo, double *ohi)
{
    double nl, nh, sl, sh;
    int e0 = hoi(safe, lo, hi, alo, ahi, blo, bhi, &nl, &nh);
    if (!safe && !e0) {
        /* the loose candidates hold the exact ones: they miss only where those do (e => e0),
         * and are used only there */
        *olo = nl;
        *ohi = nh;
        return 0;
    }
    int e = hoi(safe, lo, hi, clo, chi, dlo, dhi, &sl, &sh);
    int use = e0 & !e;
    *olo = use ? sl : nl;
    *ohi = use ? sh : nh;
    return e;
}

/* interval.slack_sqrt_hull: [lo, hi] in place */
INLINE int slack_sqrt_hull(int safe, double *lo, double *hi, double rlo, double rhi, double slack)
{
    double wlo = sqrt(MX(safe, rlo, 0.0)), whi = sqrt(MX(safe, rhi, 0.0));
    if (rhi < 0.0)
        whi = -INFINITY;
    if (!safe) {
        /* fallback()'s shortcut, before the loose candidates' square roots */
        double nl, nh;
        if (!hoi(0, *lo, *hi, wlo, whi, -whi, -wlo, &nl, &nh)) {
            *lo = nl;
            *hi = nh;
            return rhi < -slack;
        }
    }
    double wlo_s = sqrt(MX(safe, rlo - slack, 0.0)) - slack;
    double whi_s = sqrt(MX(safe, rhi + slack, 0.0)) + slack;
    int e = fallback(safe, *lo, *hi, wlo, whi, -whi, -wlo, wlo_s, whi_s, -whi_s, -wlo_s, lo, hi);
    return e | (rhi < -slack);
}

/* projection._t_h_monotone for one point */
INLINE void t_h_monotone(int safe, double xl, double xh, double yl, double yh, double Dl, double Dh,
                                double *tlo, double *thi, double *hlo, double *hhi)
{
    const double Ds[2] = {Dl, Dh}, xs[2] = {xl, xh}, ys[2] = {yl, yh};
    double t_lo = 0, t_hi = 0, h_lo = 0, h_hi = 0;
    int first = 1;
    for (int d = 0; d < 2; d++) {
        double D = Ds[d];
        for (int x = 0; x < 2; x++) {
            for (int y = 0; y < 2; y++) {
                double t = (xs[x] + D * D - ys[y]) / (2.0 * D);
                double h = xs[x] - t * t;
                if (first) {
                    t_lo = t_hi = t;
                    h_lo = h_hi = h;
                    first = 0;
                } else {
                    t_lo = MN(safe, t_lo, t);
                    t_hi = MX(safe, t_hi, t);
                    h_lo = MN(safe, h_lo, h);
                    h_hi = MX(safe, h_hi, h);
                }
            }
        }
    }
    double c_lo = MX(safe, xl - yh, Dl * Dl), c_hi = MN(safe, xh - yl, Dh * Dh);
    if (c_lo <= c_hi) {
        t_lo = MN(safe, t_lo, sqrt(MX(safe, c_lo, 0.0)));
        t_hi = MX(safe, t_hi, sqrt(MX(safe, c_hi, 0.0)));
    }
    double e_lo = MX(safe, yl, xl - Dh * Dh), e_hi = MN(safe, yh, xh - Dl * Dl);
    if (e_lo <= e_hi) {
        h_lo = MN(safe, h_lo, e_lo);
        h_hi = MX(safe, h_hi, e_hi);
    }
    double f_lo = MX(safe, xl, yl - Dh * Dh), f_hi = MN(safe, xh, yh - Dl * Dl);
    if (f_lo <= f_hi) {
        h_lo = MN(safe, h_lo, f_lo);
        h_hi = MX(safe, h_hi, f_hi);
    }
    *tlo = t_lo;
    *thi = t_hi;
    *hlo = h_lo;
    *hhi = h_hi;
}

/* projection._t_h_interval for one point */
INLINE void t_h_interval(int safe, double xl, double xh, double yl, double yh, double Dl, double Dh,
                                double *tlo, double *thi, double *hlo, double *hhi)
{
    double num_lo = xl + Dl * Dl - yh, num_hi = xh + Dh * Dh - yl;
    double t_lo, t_hi, t2_lo, t2_hi;
    div_pos(num_lo, num_hi, 2.0 * Dl, 2.0 * Dh, &t_lo, &t_hi);
    square_iv(safe, t_lo, t_hi, &t2_lo, &t2_hi);
    *tlo = t_lo;
    *thi = t_hi;
    *hlo = xl - t2_hi;
    *hhi = xh - t2_lo;
}

/* What back-projection needs of one projection (projection.Projected, one axis). */
typedef struct {
    int valid, empty;
    double Dl, Dh;
    double *tlo, *thi; /* k = m - 2 */
    double *dlo, *dhi; /* k x k */
    double *mag;       /* k, scratch */
    double *xl, *xh, *yl, *yh, *wq; /* k, scratch of the vectorized pair loop */
} Info;

#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__) && !defined(LOCSOLVE_NO_AVX2)
#include <immintrin.h>
#define HAVE_AVX2_ROW 1
static int use_avx2 = 0; /* set at import: the processor has AVX2 */
#define AVX2 __attribute__((target("avx2"), always_inline)) static inline
#define VSEL(m, a, b) _mm256_blendv_pd((b), (a), (m)) /* m ? a : b */
#endif

#ifdef HAVE_AVX2_ROW
/* The pair loop of project_axis(0, ...) for one row p, four r at a time (AVX2; the same IEEE
 * operations per lane as the scalar loop, see line_pivot_avx2).  One identity: the rounding
 * allowance atol + 4 orel max(mag_p, mag_r) / D is the max of the points' own, wq (every
 * rounded step of it is monotone).  lrow, hrow: row i of the box, read at o[r].  Returns the
 * row's emptiness. */
__attribute__((target("avx2"))) static int
project_row_avx2(const Consts *C, int k, int monotone, double Dl, double Dh, double tlo_p,
                 double thi_p, double nlo_p, double nhi_p, double wq_p, const Info *I,
                 const double *lrow, const double *hrow, const int *o, double *dlo, double *dhi,
                 double *crow_lo, double *crow_hi)
{
    const __m256d rel = _mm256_set1_pd(C->rel), atol = _mm256_set1_pd(C->atol);
    const __m256d orel = _mm256_set1_pd(C->operand_rel), slack = _mm256_set1_pd(C->slack);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const __m256d tl = _mm256_set1_pd(tlo_p), th = _mm256_set1_pd(thi_p);
    const __m256d nl = _mm256_set1_pd(nlo_p), nh = _mm256_set1_pd(nhi_p);
    const __m256d Dl2 = _mm256_set1_pd(2.0 * Dl), Dh2 = _mm256_set1_pd(2.0 * Dh);
    const __m256d wp = _mm256_set1_pd(wq_p);
    __m256d emask = zero;
    for (int r = 0; r < k; r += 4) {
        const int left = k - r;
        const __m256i lanes = _mm256_set_epi64x(left > 3 ? -1 : 0, left > 2 ? -1 : 0,
                                                left > 1 ? -1 : 0, -1);
        const __m256d lm = _mm256_castsi256_pd(lanes);
        /* indices of the lanes, 0 where masked (never read: the gathers are masked too) */
        const __m128i idx = _mm_and_si128(_mm_loadu_si128((const __m128i *)(o + r)),
                                          _mm_set_epi32(left > 3 ? -1 : 0, left > 2 ? -1 : 0,
                                                        left > 1 ? -1 : 0, -1));
        __m256d Tl = _mm256_maskload_pd(I->tlo + r, lanes), Th = _mm256_maskload_pd(I->thi + r, lanes);
        __m256d d_lo = _mm256_sub_pd(tl, Th), d_hi = _mm256_sub_pd(th, Tl);
        if (monotone) {
            __m256d XL = _mm256_maskload_pd(I->xl + r, lanes), XH = _mm256_maskload_pd(I->xh + r, lanes);
            __m256d YL = _mm256_maskload_pd(I->yl + r, lanes), YH = _mm256_maskload_pd(I->yh + r, lanes);
            __m256d n_lo = _mm256_add_pd(_mm256_sub_pd(nl, XH), YL);
            __m256d n_hi = _mm256_add_pd(_mm256_sub_pd(nh, XL), YH);
            /* div_pos */
            __m256d q_lo = VSEL(_mm256_cmp_pd(n_lo, zero, _CMP_GE_OQ), _mm256_div_pd(n_lo, Dh2),
                                _mm256_div_pd(n_lo, Dl2));
            __m256d q_hi = VSEL(_mm256_cmp_pd(n_hi, zero, _CMP_GE_OQ), _mm256_div_pd(n_hi, Dl2),
                                _mm256_div_pd(n_hi, Dh2));
            __m256d w = _mm256_max_pd(wp, _mm256_maskload_pd(I->wq + r, lanes));
            q_lo = _mm256_sub_pd(q_lo, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(q_lo, absmask)), w));
            q_hi = _mm256_add_pd(q_hi, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(q_hi, absmask)), w));
            d_lo = _mm256_max_pd(d_lo, q_lo);
            d_hi = _mm256_min_pd(d_hi, q_hi);
        }
        /* square_iv */
        __m256d sa = _mm256_mul_pd(d_lo, d_lo), sb = _mm256_mul_pd(d_hi, d_hi);
        __m256d d2_hi = _mm256_max_pd(sa, sb);
        __m256d straddle = _mm256_and_pd(_mm256_cmp_pd(d_lo, zero, _CMP_LE_OQ),
                                         _mm256_cmp_pd(d_hi, zero, _CMP_GE_OQ));
        __m256d d2_lo = VSEL(straddle, zero, _mm256_min_pd(sa, sb));
        __m256d SL = _mm256_mask_i32gather_pd(zero, lrow, idx, lm, 8);
        __m256d SH = _mm256_mask_i32gather_pd(zero, hrow, idx, lm, 8);
        __m256d s_lo = _mm256_sub_pd(SL, d2_hi), s_hi = _mm256_sub_pd(SH, d2_lo);
        __m256d w2 = _mm256_add_pd(atol, _mm256_mul_pd(orel, _mm256_max_pd(SH, d2_hi)));
        s_lo = _mm256_sub_pd(s_lo, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(s_lo, absmask)), w2));
        s_hi = _mm256_add_pd(s_hi, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(s_hi, absmask)), w2));
        __m256d e = _mm256_or_pd(_mm256_cmp_pd(d_lo, _mm256_add_pd(d_hi, slack), _CMP_GT_OQ),
                                 _mm256_cmp_pd(zero, _mm256_add_pd(s_hi, slack), _CMP_GT_OQ));
        emask = _mm256_or_pd(emask, _mm256_and_pd(e, lm));
        s_lo = _mm256_max_pd(s_lo, zero);
        s_hi = _mm256_max_pd(s_hi, s_lo);
        _mm256_maskstore_pd(dlo + r, lanes, d_lo);
        _mm256_maskstore_pd(dhi + r, lanes, d_hi);
        _mm256_maskstore_pd(crow_lo + r, lanes, s_lo);
        _mm256_maskstore_pd(crow_hi + r, lanes, s_hi);
    }
    return _mm256_movemask_pd(emask) != 0;
}
#endif

/* projection.project for the axis (a, b) of one box; the child is (m-1) x (m-1). */
INLINE void project_axis(int safe, const Consts *C, const double *lo, const double *hi, int m, int a, int b,
                         const int *o, double *clo, double *chi, Info *I)
{
    const int k = m - 2, mc = m - 1;
    const double slack = C->slack, atol = C->atol, orel = C->operand_rel;
    double Dl = sqrt(MX(safe, lo[a * m + b], 0.0));
    double Dh = sqrt(MX(safe, hi[a * m + b], 0.0));
    int valid = Dl > C->min_axis;
    Dl = MX(safe, Dl, C->min_axis);
    Dh = MX(safe, Dh, Dl);
    int empty = 0;
#ifdef HAVE_AVX2_ROW
    const int vec = !safe && use_avx2 && k >= 6; /* below 6 the setup costs more than it saves */
#else
    const int vec = 0;
#endif
    for (int p = 0; p < k; p++) {
        int i = o[p];
        double xl = lo[a * m + i], xh = hi[a * m + i], yl = lo[b * m + i], yh = hi[b * m + i];
        double t_lo, t_hi, h_lo, h_hi;
        if (C->monotone)
            t_h_monotone(safe, xl, xh, yl, yh, Dl, Dh, &t_lo, &t_hi, &h_lo, &h_hi);
        else
            t_h_interval(safe, xl, xh, yl, yh, Dl, Dh, &t_lo, &t_hi, &h_lo, &h_hi);
        double mag = MX(safe, MX(safe, xh, yh), Dh * Dh);
        double t_abs = MX(safe, fabs(t_lo), fabs(t_hi));
        widen(C, &t_lo, &t_hi, atol + orel * mag / Dl);
        widen(C, &h_lo, &h_hi, atol + orel * mag * (1.0 + 4.0 * t_abs / Dl));
        double xs = sqrt(MX(safe, xh, 0.0)), ys = sqrt(MX(safe, yh, 0.0));
        t_lo = MX(safe, t_lo, MX(safe, -xs, Dl - ys));
        t_hi = MN(safe, t_hi, MN(safe, xs, Dh + ys));
        h_lo = MX(safe, h_lo, 0.0);
        h_hi = MN(safe, h_hi, MN(safe, xh, yh));
        empty |= (t_lo > t_hi + slack) | (h_lo > h_hi + slack);
        h_hi = MX(safe, h_hi, h_lo);
        t_hi = MX(safe, t_hi, t_lo);
        I->tlo[p] = t_lo;
        I->thi[p] = t_hi;
        I->mag[p] = mag;
        clo[p + 1] = clo[(p + 1) * mc] = h_lo;
        chi[p + 1] = chi[(p + 1) * mc] = h_hi;
        if (vec) {
            I->xl[p] = xl;
            I->xh[p] = xh;
            I->yl[p] = yl;
            I->yh[p] = yh;
            I->wq[p] = atol + 4.0 * orel * mag / Dl;
        }
    }
    clo[0] = chi[0] = 0.0;
#ifdef HAVE_AVX2_ROW
    if (vec) {
        for (int p = 0; p < k; p++) {
            int i = o[p];
            empty |= project_row_avx2(C, k, C->monotone, Dl, Dh, I->tlo[p], I->thi[p],
                                      I->xl[p] - I->yh[p], I->xh[p] - I->yl[p], I->wq[p], I,
                                      lo + (size_t)i * m, hi + (size_t)i * m, o,
                                      I->dlo + (size_t)p * k, I->dhi + (size_t)p * k,
                                      clo + (size_t)(p + 1) * mc + 1, chi + (size_t)(p + 1) * mc + 1);
            clo[(p + 1) * mc + p + 1] = chi[(p + 1) * mc + p + 1] = 0.0;
        }
        goto done;
    }
#endif
    for (int p = 0; p < k; p++) {
        int i = o[p];
        double sai_l = lo[a * m + i], sai_h = hi[a * m + i];
        double sbi_l = lo[b * m + i], sbi_h = hi[b * m + i];
        for (int r = 0; r < k; r++) {
            int j = o[r];
            double d_lo = I->tlo[p] - I->thi[r], d_hi = I->thi[p] - I->tlo[r];
            if (C->monotone) {
                double n_lo = sai_l - sbi_h - hi[a * m + j] + lo[b * m + j];
                double n_hi = sai_h - sbi_l - lo[a * m + j] + hi[b * m + j];
                double q_lo, q_hi;
                div_pos(n_lo, n_hi, 2.0 * Dl, 2.0 * Dh, &q_lo, &q_hi);
                double pair_mag = MX(safe, I->mag[p], I->mag[r]);
                widen(C, &q_lo, &q_hi, atol + 4.0 * orel * pair_mag / Dl);
                d_lo = MX(safe, d_lo, q_lo);
                d_hi = MN(safe, d_hi, q_hi);
            }
            double d2_lo, d2_hi;
            square_iv(safe, d_lo, d_hi, &d2_lo, &d2_hi);
            double sij_h = hi[i * m + j];
            double s_lo = lo[i * m + j] - d2_hi, s_hi = sij_h - d2_lo;
            widen(C, &s_lo, &s_hi, atol + orel * MX(safe, sij_h, d2_hi));
            empty |= (d_lo > d_hi + slack) | (0.0 > s_hi + slack);
            s_lo = MX(safe, s_lo, 0.0);
            s_hi = MX(safe, s_hi, s_lo);
            I->dlo[p * k + r] = d_lo;
            I->dhi[p * k + r] = d_hi;
            int c = (p + 1) * mc + r + 1;
            clo[c] = p == r ? 0.0 : s_lo;
            chi[c] = p == r ? 0.0 : s_hi;
        }
    }
#ifdef HAVE_AVX2_ROW
done:
#endif
    I->valid = valid;
    I->empty = empty & valid;
    I->Dl = Dl;
    I->Dh = Dh;
}

/* projection._eq22 for one point */
INLINE void eq22(int safe, const Consts *C, double yl, double yh, double xl, double xh, double tl,
                        double th, double Dl, double Dh, double *r)
{
    double x_lo, x_hi, y_lo, y_hi;
    if (!C->monotone) {
        double p_lo = 2.0 * MN(safe, Dl * tl, Dh * tl);
        double p_hi = 2.0 * MX(safe, Dl * th, Dh * th);
        double D2l = Dl * Dl, D2h = Dh * Dh;
        x_lo = yl + p_lo - D2h;
        x_hi = yh + p_hi - D2l;
        y_lo = xl - p_hi + D2l;
        y_hi = xh - p_lo + D2h;
    } else {
        double Dc = MN(safe, MX(safe, th, Dl), Dh); /* np.clip */
        x_lo = yl + MN(safe, 2.0 * Dl * tl - Dl * Dl, 2.0 * Dh * tl - Dh * Dh);
        x_hi = yh + (2.0 * Dc * th - Dc * Dc);
        y_lo = xl + (Dc * Dc - 2.0 * Dc * th);
        y_hi = xh + MX(safe, Dl * Dl - 2.0 * Dl * tl, Dh * Dh - 2.0 * Dh * tl);
    }
    double mag = C->rel * (fabs(xl) + fabs(xh) + fabs(yl) + fabs(yh)
                           + 3.0 * Dh * (Dh + fabs(tl) + fabs(th))) + C->atol;
    r[0] = x_lo - mag;
    r[1] = x_hi + mag;
    r[2] = y_lo - mag;
    r[3] = y_hi + mag;
}

/* Scratch of back-projection, k = m - 2 entries each. */
typedef struct {
    double *t1lo, *t1hi, *wbl, *wbh, *wbsl, *wbsh, *t2lo, *t2hi;
    double *dlo, *dhi; /* k x k */
} BackScratch;

/* projection.backproject for one (valid) axis of one box: writes the parent's new bounds from
 * this axis to out (m x m) and returns the axis's emptiness (child's included).  I is left
 * as it is (an axis can be back-projected again). */
INLINE int backproject_axis(int safe, const Consts *C, const double *lo, const double *hi, int m, int a,
                            int b, const int *o, Info *I, const double *clo, const double *chi,
                            int child_empty, double *olo, double *ohi, BackScratch *W)
{
    const int k = m - 2, mc = m - 1;
    const double slack = C->slack, atol = C->atol;
    double Dl = I->Dl, Dh = I->Dh;
    int empty = child_empty;
    /* eq. 20 */
    for (int p = 0; p < k; p++) {
        int i = o[p];
        double Hl = clo[p + 1], Hh = chi[p + 1];
        double sai_l = lo[a * m + i], sai_h = hi[a * m + i];
        double sbi_l = lo[b * m + i], sbi_h = hi[b * m + i];
        double tl = I->tlo[p], th = I->thi[p];
        empty |= slack_sqrt_hull(safe, &tl, &th, sai_l - Hh, sai_h - Hl, slack);
        double wbl = sqrt(MX(safe, sbi_l - Hh, 0.0)), wbh = sqrt(MX(safe, sbi_h - Hl, 0.0));
        double wbsl = sqrt(MX(safe, sbi_l - Hh - slack, 0.0)) - slack;
        double wbsh = sqrt(MX(safe, sbi_h - Hl + slack, 0.0)) + slack;
        empty |= Hl > sbi_h + slack;
        empty |= fallback(safe, tl, th, Dl + wbl, Dh + wbh, Dl - wbh, Dh - wbl,
                          Dl + wbsl, Dh + wbsh, Dl - wbsh, Dh - wbsl, &tl, &th);
        widen(C, &tl, &th, atol);
        W->t1lo[p] = tl;
        W->t1hi[p] = th;
        W->wbl[p] = wbl;
        W->wbh[p] = wbh;
        W->wbsl[p] = wbsl;
        W->wbsh[p] = wbsh;
    }
    /* |t_i - t_j| = sqrt(s_ij - s'_ij) */
    for (int p = 0; p < k; p++) {
        int i = o[p];
        for (int r = 0; r < k; r++) {
            int j = o[r], c = (p + 1) * mc + r + 1;
            double d_lo = MX(safe, I->dlo[p * k + r], W->t1lo[p] - W->t1hi[r]);
            double d_hi = MN(safe, I->dhi[p * k + r], W->t1hi[p] - W->t1lo[r]);
            empty |= slack_sqrt_hull(safe, &d_lo, &d_hi, lo[i * m + j] - chi[c], hi[i * m + j] - clo[c],
                                     slack);
            widen(C, &d_lo, &d_hi, atol);
            W->dlo[p * k + r] = d_lo;
            W->dhi[p * k + r] = d_hi;
        }
    }
    /* along the axis: t_i = t_j + (t_i - t_j) */
    for (int p = 0; p < k; p++) {
        double ml = W->t1lo[0] + W->dlo[p * k], mh = W->t1hi[0] + W->dhi[p * k];
        for (int r = 1; r < k; r++) {
            ml = MX(safe, ml, W->t1lo[r] + W->dlo[p * k + r]);
            mh = MN(safe, mh, W->t1hi[r] + W->dhi[p * k + r]);
        }
        double tl = MX(safe, W->t1lo[p], ml), th = MN(safe, W->t1hi[p], mh);
        widen(C, &tl, &th, atol);
        empty |= tl > th + slack;
        W->t2lo[p] = tl;
        W->t2hi[p] = MX(safe, th, tl);
    }
    /* the axis itself */
    double nDl = Dl, nDh = Dh;
    if (m > 2) {
        double ml = 0, mh = 0;
        for (int p = 0; p < k; p++) {
            double tl = W->t2lo[p], th = W->t2hi[p], d_lo, d_hi;
            double wbl = W->wbl[p], wbh = W->wbh[p], wbsl = W->wbsl[p], wbsh = W->wbsh[p];
            empty |= fallback(safe, Dl, Dh, tl + wbl, th + wbh, tl - wbh, th - wbl,
                              tl + wbsl, th + wbsh, tl - wbsh, th - wbsl, &d_lo, &d_hi);
            ml = p == 0 ? d_lo : MX(safe, ml, d_lo);
            mh = p == 0 ? d_hi : MN(safe, mh, d_hi);
        }
        nDl = MX(safe, Dl, ml);
        nDh = MN(safe, Dh, mh);
    }
    Dl = nDl;
    Dh = nDh;
    empty |= Dl > Dh + slack;

    /* back to squared distances (eqs. 21, 22), scattered into a copy of the parent */
    memcpy(olo, lo, sizeof(double) * m * m);
    memcpy(ohi, hi, sizeof(double) * m * m);
    {
        double ab_lo = Dl * Dl, ab_hi = Dh * Dh;
        widen(C, &ab_lo, &ab_hi, atol);
        int x = a * m + b, y = b * m + a;
        olo[x] = MX(safe, lo[x], ab_lo);
        ohi[x] = MN(safe, hi[x], ab_hi);
        olo[y] = olo[x];
        ohi[y] = ohi[x];
    }
    for (int p = 0; p < k; p++) {
        int i = o[p];
        double tl = W->t2lo[p], th = W->t2hi[p];
        double Hl = clo[p + 1], Hh = chi[p + 1];
        double t2l, t2h, u2l, u2h;
        square_iv(safe, tl, th, &t2l, &t2h);
        square_iv(safe, tl - Dh, th - Dl, &u2l, &u2h);
        double ai_lo = t2l + Hl, ai_hi = t2h + Hh, bi_lo = u2l + Hl, bi_hi = u2h + Hh;
        widen(C, &ai_lo, &ai_hi, atol);
        widen(C, &bi_lo, &bi_hi, atol);
        int xa = a * m + i, xb = b * m + i;
        ai_lo = MX(safe, ai_lo, lo[xa]);
        ai_hi = MN(safe, ai_hi, hi[xa]);
        bi_lo = MX(safe, bi_lo, lo[xb]);
        bi_hi = MN(safe, bi_hi, hi[xb]);
        for (int it = 0; it < 2; it++) {
            double r4[4];
            eq22(safe, C, bi_lo, bi_hi, ai_lo, ai_hi, tl, th, Dl, Dh, r4);
            ai_lo = MX(safe, ai_lo, r4[0]);
            ai_hi = MN(safe, ai_hi, r4[1]);
            bi_lo = MX(safe, bi_lo, r4[2]);
            bi_hi = MN(safe, bi_hi, r4[3]);
        }
        olo[xa] = MX(safe, lo[xa], ai_lo);
        ohi[xa] = MN(safe, hi[xa], ai_hi);
        olo[i * m + a] = olo[xa];
        ohi[i * m + a] = ohi[xa];
        olo[xb] = MX(safe, lo[xb], bi_lo);
        ohi[xb] = MN(safe, hi[xb], bi_hi);
        olo[i * m + b] = olo[xb];
        ohi[i * m + b] = ohi[xb];
    }
    /* s_ij = s'_ij + (t_i - t_j)^2: numpy's scatter then mirror leaves at (j, i) the value
     * computed for (i, j) */
    for (int p = 0; p < k; p++) {
        int i = o[p];
        for (int r = 0; r < k; r++) {
            int j = o[r], c = (p + 1) * mc + r + 1;
            double d2l, d2h;
            square_iv(safe, W->dlo[p * k + r], W->dhi[p * k + r], &d2l, &d2h);
            double s_lo = clo[c] + d2l, s_hi = chi[c] + d2h;
            widen(C, &s_lo, &s_hi, atol);
            olo[j * m + i] = MX(safe, lo[i * m + j], s_lo);
            ohi[j * m + i] = MN(safe, hi[i * m + j], s_hi);
        }
    }
    for (int x = 0; x < m * m; x++)
        empty |= olo[x] > ohi[x] + slack;
    return empty;
}

/* One row i of Algorithm 1 at pivot j (line.reduce_line): d_ik for every k, from the row j
 * (rl, rh) and column j (lij, hij) of before this pivot; ``mi``: the row's sign mask (bit 1
 * excludes |d_ij - d_jk|, bit 2 d_ij + d_jk), NULL for none.  Returns the row's emptiness. */
INLINE int line_row(int safe, const Consts *C, int m, double lij, double hij,
                    const double *restrict rl, const double *restrict rh, double *restrict dli,
                    double *restrict dhi, const unsigned char *restrict mi)
{
    const double atol = C->atol, S = C->slack, rel = C->rel;
    int empty = 0;
    for (int kk = 0; kk < m; kk++) {
        double ljk = rl[kk], hjk = rh[kk];
        double m_lo = MX(safe, MX(safe, lij - hjk, ljk - hij), 0.0);
        double m_hi = MX(safe, hij - ljk, hjk - lij);
        double p_lo = lij + ljk, p_hi = hij + hjk;
        widen_r(rel, &m_lo, &m_hi, atol);
        widen_r(rel, &p_lo, &p_hi, atol);
        if (mi) {
            /* an excluded candidate becomes the empty interval [inf, -inf] */
            if (mi[kk] & 1) {
                m_lo = INFINITY;
                m_hi = -INFINITY;
            }
            if (mi[kk] & 2) {
                p_lo = INFINITY;
                p_hi = -INFINITY;
            }
        }
        double cur_l = dli[kk], cur_h = dhi[kk], nl, nh;
        int e = fallback(safe, cur_l, cur_h, m_lo, m_hi, p_lo, p_hi,
                         m_lo - S, m_hi + S, p_lo - S, p_hi + S, &nl, &nh);
        empty |= e;
        double l2 = MX(safe, cur_l, e ? cur_l : nl);
        double h2 = MN(safe, cur_h, e ? cur_h : nh);
        dli[kk] = l2;
        dhi[kk] = MX(safe, h2, l2);
    }
    return empty;
}

#ifdef HAVE_AVX2_ROW
/* line_row(0, ...) without signs, four k at a time with AVX2 (chosen at run time).  Every lane
 * does the scalar code's IEEE operations: vmaxpd(a, b) is a > b ? a : b and vminpd(a, b) is
 * a < b ? a : b (MX(0), MN(0)), blendv a select; no FMA is contracted (-ffp-contract=off) and
 * no NaN can occur here (see reduce_box), so the results are the same bits. */
AVX2 __m256d vwiden_lo(__m256d x, __m256d rel, __m256d atol, __m256d absmask)
{
    return _mm256_sub_pd(x, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(x, absmask)), atol));
}
AVX2 __m256d vwiden_hi(__m256d x, __m256d rel, __m256d atol, __m256d absmask)
{
    return _mm256_add_pd(x, _mm256_add_pd(_mm256_mul_pd(rel, _mm256_and_pd(x, absmask)), atol));
}

/* one block of four k: the new (cur_l, cur_h) and the lanes' emptiness mask */
AVX2 __m256d row_block(__m256d lij, __m256d hij, __m256d ljk, __m256d hjk, __m256d *cur_l_,
                       __m256d *cur_h_, __m256d rel, __m256d atol, __m256d S, __m256d absmask)
{
    const __m256d zero = _mm256_setzero_pd();
    __m256d m_lo = _mm256_max_pd(_mm256_max_pd(_mm256_sub_pd(lij, hjk), _mm256_sub_pd(ljk, hij)), zero);
    __m256d m_hi = _mm256_max_pd(_mm256_sub_pd(hij, ljk), _mm256_sub_pd(hjk, lij));
    __m256d p_lo = _mm256_add_pd(lij, ljk), p_hi = _mm256_add_pd(hij, hjk);
    m_lo = vwiden_lo(m_lo, rel, atol, absmask);
    m_hi = vwiden_hi(m_hi, rel, atol, absmask);
    p_lo = vwiden_lo(p_lo, rel, atol, absmask);
    p_hi = vwiden_hi(p_hi, rel, atol, absmask);
    __m256d cur_l = *cur_l_, cur_h = *cur_h_;
    /* fallback(): the exact candidates, then the loose ones */
    __m256d l1 = _mm256_max_pd(cur_l, m_lo), h1 = _mm256_min_pd(cur_h, m_hi);
    __m256d l2 = _mm256_max_pd(cur_l, p_lo), h2 = _mm256_min_pd(cur_h, p_hi);
    __m256d e1 = _mm256_cmp_pd(l1, h1, _CMP_GT_OQ), e2 = _mm256_cmp_pd(l2, h2, _CMP_GT_OQ);
    __m256d nl = VSEL(e1, l2, VSEL(e2, l1, _mm256_min_pd(l1, l2)));
    __m256d nh = VSEL(e1, h2, VSEL(e2, h1, _mm256_max_pd(h1, h2)));
    __m256d e0 = _mm256_and_pd(e1, e2);
    if (_mm256_movemask_pd(e0) == 0) {
        /* fallback()'s shortcut: no lane needs the loose candidates */
        __m256d l2n = _mm256_max_pd(cur_l, nl), h2n = _mm256_min_pd(cur_h, nh);
        *cur_l_ = l2n;
        *cur_h_ = _mm256_max_pd(h2n, l2n);
        return _mm256_setzero_pd();
    }
    __m256d a1 = _mm256_max_pd(cur_l, _mm256_sub_pd(m_lo, S));
    __m256d b1 = _mm256_min_pd(cur_h, _mm256_add_pd(m_hi, S));
    __m256d a2 = _mm256_max_pd(cur_l, _mm256_sub_pd(p_lo, S));
    __m256d b2 = _mm256_min_pd(cur_h, _mm256_add_pd(p_hi, S));
    __m256d f1 = _mm256_cmp_pd(a1, b1, _CMP_GT_OQ), f2 = _mm256_cmp_pd(a2, b2, _CMP_GT_OQ);
    __m256d sl = VSEL(f1, a2, VSEL(f2, a1, _mm256_min_pd(a1, a2)));
    __m256d sh = VSEL(f1, b2, VSEL(f2, b1, _mm256_max_pd(b1, b2)));
    __m256d e = _mm256_and_pd(f1, f2);
    __m256d use = _mm256_andnot_pd(e, e0);
    nl = VSEL(use, sl, nl);
    nh = VSEL(use, sh, nh);
    __m256d l2n = _mm256_max_pd(cur_l, VSEL(e, cur_l, nl));
    __m256d h2n = _mm256_min_pd(cur_h, VSEL(e, cur_h, nh));
    *cur_l_ = l2n;
    *cur_h_ = _mm256_max_pd(h2n, l2n);
    return e;
}

/* Algorithm 1 at one pivot for every row i (line_row(0, ..., NULL) for each), from the column
 * (cl, ch) and row (rl, rh) of before it. */
__attribute__((target("avx2"))) static int
line_pivot_avx2(const Consts *C, int m, const double *restrict cl, const double *restrict ch,
                const double *restrict rl, const double *restrict rh, double *restrict dl,
                double *restrict dh)
{
    const __m256d atol = _mm256_set1_pd(C->atol), S = _mm256_set1_pd(C->slack);
    const __m256d rel = _mm256_set1_pd(C->rel);
    const __m256d absmask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const int full = m & ~3, r = m - full;
    /* the last 1-3 k of a row: masked lanes (loaded as 0, never stored, emptiness ignored) */
    const __m256i lanes = _mm256_set_epi64x(r > 3 ? -1 : 0, r > 2 ? -1 : 0, r > 1 ? -1 : 0, -1);
    __m256d emask = _mm256_setzero_pd();
    for (int i = 0; i < m; i++) {
        const __m256d lij = _mm256_set1_pd(cl[i]), hij = _mm256_set1_pd(ch[i]);
        double *dli = dl + (size_t)i * m, *dhi = dh + (size_t)i * m;
        for (int kk = 0; kk < full; kk += 4) {
            __m256d ljk = _mm256_loadu_pd(rl + kk), hjk = _mm256_loadu_pd(rh + kk);
            __m256d lo = _mm256_loadu_pd(dli + kk), hi = _mm256_loadu_pd(dhi + kk);
            emask = _mm256_or_pd(emask, row_block(lij, hij, ljk, hjk, &lo, &hi, rel, atol, S, absmask));
            _mm256_storeu_pd(dli + kk, lo);
            _mm256_storeu_pd(dhi + kk, hi);
        }
        if (r) {
            __m256d ljk = _mm256_maskload_pd(rl + full, lanes), hjk = _mm256_maskload_pd(rh + full, lanes);
            __m256d lo = _mm256_maskload_pd(dli + full, lanes), hi = _mm256_maskload_pd(dhi + full, lanes);
            __m256d e = row_block(lij, hij, ljk, hjk, &lo, &hi, rel, atol, S, absmask);
            emask = _mm256_or_pd(emask, _mm256_and_pd(e, _mm256_castsi256_pd(lanes)));
            _mm256_maskstore_pd(dli + full, lanes, lo);
            _mm256_maskstore_pd(dhi + full, lanes, hi);
        }
    }
    return _mm256_movemask_pd(emask) != 0;
}

#endif

/* Algorithm 1 at one pivot, every row, fast (no signs at this pivot) */
static int line_pivot_fast(const Consts *C, int m, const double *cl, const double *ch,
                           const double *rl, const double *rh, double *dl, double *dh)
{
#ifdef HAVE_AVX2_ROW
    if (use_avx2)
        return line_pivot_avx2(C, m, cl, ch, rl, rh, dl, dh);
#endif
    int empty = 0;
    for (int i = 0; i < m; i++)
        empty |= line_row(0, C, m, cl[i], ch[i], rl, rh, dl + (size_t)i * m, dh + (size_t)i * m, NULL);
    return empty;
}

/* line.reduce_line for one box; signs: (j, i, k, which) rows, which 0 excludes |d_ij - d_jk|
 * (no_minus) and 1 excludes d_ij + d_jk (no_plus).  col: 4 m doubles of scratch; mask: m*m
 * bytes of zeros (left zero). */
INLINE int reduce_line(int safe, const Consts *C, const double *lo, const double *hi, int m,
                       const int32_t *signs, Py_ssize_t nsigns, double *olo, double *ohi,
                       double *col, unsigned char *mask, const unsigned char *piv)
{
    double *dl = olo, *dh = ohi;
    double *cl = col, *ch = col + m, *rl = col + 2 * m, *rh = col + 3 * m;
    int empty = 0;
    for (int x = 0; x < m * m; x++) {
        dl[x] = sqrt(MX(safe, lo[x], 0.0));
        dh[x] = sqrt(MX(safe, hi[x], 0.0));
    }
    for (int j = 0; j < m; j++) {
        /* every d_ik of this pivot comes from the d_ij, d_jk of before it */
        for (int i = 0; i < m; i++) {
            cl[i] = dl[i * m + j];
            ch[i] = dh[i * m + j];
        }
        memcpy(rl, dl + j * m, sizeof(double) * m);
        memcpy(rh, dh + j * m, sizeof(double) * m);
        int any_sign = 0;
        for (Py_ssize_t s = 0; s < nsigns; s++) {
            const int32_t *e = signs + 4 * s;
            if (e[0] == j) {
                mask[e[1] * m + e[2]] |= (unsigned char)(1 + e[3]);
                any_sign = 1;
            }
        }
        if (piv && !piv[j] && !any_sign)
            continue; /* line.reduce_line's pivots: not a pivot of this leaf */
        if (any_sign) {
            for (int i = 0; i < m; i++)
                empty |= line_row(safe, C, m, cl[i], ch[i], rl, rh, dl + i * m, dh + i * m,
                                  mask + i * m);
            memset(mask, 0, (size_t)m * m);
        } else if (!safe) {
            empty |= line_pivot_fast(C, m, cl, ch, rl, rh, dl, dh);
        } else {
            for (int i = 0; i < m; i++)
                empty |= line_row(1, C, m, cl[i], ch[i], rl, rh, dl + i * m, dh + i * m, NULL);
        }
    }
    for (int x = 0; x < m * m; x++) {
        double l = dl[x] * dl[x], h = dh[x] * dh[x];
        widen(C, &l, &h, C->atol);
        dl[x] = MX(safe, MX(safe, l, 0.0), lo[x]);
        dh[x] = MN(safe, h, hi[x]);
    }
    return empty;
}

/* The axes of m points in projection.axes_of order: a < b lexicographic, others ascending. */
typedef struct {
    int A;
    int *a, *b, *o; /* A, A, A x (m - 2) */
} Axes;

static int axes_init(Axes *X, int m)
{
    X->A = m * (m - 1) / 2;
    X->a = malloc(sizeof(int) * (X->A > 0 ? X->A : 1));
    X->b = malloc(sizeof(int) * (X->A > 0 ? X->A : 1));
    X->o = calloc((size_t)X->A * (m > 2 ? m - 2 : 0) + 4, sizeof(int)); /* + 4: read by fours */
    if (!X->a || !X->b || !X->o)
        return -1;
    int r = 0;
    for (int a = 0; a < m; a++)
        for (int b = a + 1; b < m; b++, r++) {
            X->a[r] = a;
            X->b[r] = b;
            int q = 0;
            for (int i = 0; i < m; i++)
                if (i != a && i != b)
                    X->o[(size_t)r * (m - 2) + q++] = i;
        }
    return 0;
}

static void axes_free(Axes *X)
{
    free(X->a);
    free(X->b);
    free(X->o);
}

/* Buffers of one projection level (its boxes have m points). */
typedef struct {
    int m;
    Axes X;
    double *clo, *chi;   /* the child, (m-1)^2 */
    double *rlo, *rhi;   /* the reduced child, (m-1)^2 */
    double *olo, *ohi;   /* this axis's back-projection, m^2 */
    double *tlo, *thi, *mag, *dlo, *dhi, *xl, *xh, *yl, *yh, *wq;
    BackScratch W;
    double *glo, *ghi;   /* an ordered level's current box, m^2 */
    double *block;
} Level;

typedef struct {
    const Consts *C;
    int levels;
    int safe; /* the box is not finite and bounded: NaN-exact kernels only (see reduce_box) */
    int ordered; /* bit lev: the boxes of level lev take their axes one after the other
                  * (reduce_box; the module's sweep sets bit 0 only, as numpy has it) */
    Level L[8];
    const int64_t *sign_ptr; /* leaves + 1, or NULL */
    const int32_t *sign_ent;
    double *col;
    unsigned char *mask;
    /* chosen combinations (contract.choose): per first-level axis of sel, npiv child points
     * (-1 padded), or NULL; pmask: a leaf's pivots; sel2: the second-level axes */
    const int32_t *piv;
    int npiv;
    unsigned char *pmask;
    int64_t *sel2;
} Sweep;

static int level_init(Level *L, int m)
{
    memset(L, 0, sizeof(*L));
    L->m = m;
    if (axes_init(&L->X, m) < 0)
        return -1;
    size_t k = m > 2 ? (size_t)m - 2 : 0, mc = m > 1 ? (size_t)m - 1 : 0;
    size_t total = 4 * mc * mc + 4 * (size_t)m * m + 3 * k + 4 * k * k + 8 * k + 5 * k;
    L->block = malloc(sizeof(double) * (total + 1));
    if (!L->block)
        return -1;
    double *p = L->block;
    L->clo = p, p += mc * mc;
    L->chi = p, p += mc * mc;
    L->rlo = p, p += mc * mc;
    L->rhi = p, p += mc * mc;
    L->olo = p, p += (size_t)m * m;
    L->ohi = p, p += (size_t)m * m;
    L->tlo = p, p += k;
    L->thi = p, p += k;
    L->mag = p, p += k;
    L->dlo = p, p += k * k;
    L->dhi = p, p += k * k;
    double **w[8] = {&L->W.t1lo, &L->W.t1hi, &L->W.wbl, &L->W.wbh,
                     &L->W.wbsl, &L->W.wbsh, &L->W.t2lo, &L->W.t2hi};
    for (int q = 0; q < 8; q++)
        *w[q] = p, p += k;
    L->W.dlo = p, p += k * k;
    L->W.dhi = p, p += k * k;
    L->xl = p, p += k;
    L->xh = p, p += k;
    L->yl = p, p += k;
    L->yh = p, p += k;
    L->wq = p, p += k;
    L->glo = p, p += (size_t)m * m;
    L->ghi = p, p += (size_t)m * m;
    return 0;
}

static void level_free(Level *L)
{
    axes_free(&L->X);
    free(L->block);
}

/* Each kernel twice: NaN-exact (safe) and fast.  They agree bitwise wherever no NaN occurs. */
static void project_safe(const Consts *C, const double *lo, const double *hi, int m, int a,
                         int b, const int *o, double *clo, double *chi, Info *I)
{
    project_axis(1, C, lo, hi, m, a, b, o, clo, chi, I);
}

static void project_fast(const Consts *C, const double *lo, const double *hi, int m, int a,
                         int b, const int *o, double *clo, double *chi, Info *I)
{
    project_axis(0, C, lo, hi, m, a, b, o, clo, chi, I);
}

static int backproject_safe(const Consts *C, const double *lo, const double *hi, int m, int a,
                            int b, const int *o, Info *I, const double *clo, const double *chi,
                            int child_empty, double *olo, double *ohi, BackScratch *W)
{
    return backproject_axis(1, C, lo, hi, m, a, b, o, I, clo, chi, child_empty, olo, ohi, W);
}

static int backproject_fast(const Consts *C, const double *lo, const double *hi, int m, int a,
                            int b, const int *o, Info *I, const double *clo, const double *chi,
                            int child_empty, double *olo, double *ohi, BackScratch *W)
{
    return backproject_axis(0, C, lo, hi, m, a, b, o, I, clo, chi, child_empty, olo, ohi, W);
}

static int reduce_line_safe(const Consts *C, const double *lo, const double *hi, int m,
                            const int32_t *signs, Py_ssize_t nsigns, double *olo, double *ohi,
                            double *col, unsigned char *mask, const unsigned char *piv)
{
    return reduce_line(1, C, lo, hi, m, signs, nsigns, olo, ohi, col, mask, piv);
}

static int reduce_line_fast(const Consts *C, const double *lo, const double *hi, int m,
                            const int32_t *signs, Py_ssize_t nsigns, double *olo, double *ohi,
                            double *col, unsigned char *mask, const unsigned char *piv)
{
    return reduce_line(0, C, lo, hi, m, signs, nsigns, olo, ohi, col, mask, piv);
}

/* The leaf's pivots (contract._leaf_pivots): point 0 and the pivot row's points, mapped
 * through the second-level axis (0, c) when c > 0. */
static const unsigned char *leaf_pivots(Sweep *S, int m, const int32_t *prow, int c)
{
    if (!prow)
        return NULL;
    memset(S->pmask, 0, (size_t)m);
    S->pmask[0] = 1;
    for (int q = 0; q < S->npiv; q++) {
        int x = prow[q];
        if (x < 0)
            continue;
        if (c > 0)
            x = x == c ? 0 : x - (x > c);
        S->pmask[x] = 1;
    }
    return S->pmask;
}

static int reduce_leaf(Sweep *S, const double *lo, const double *hi, int m, Py_ssize_t leaf,
                       double *olo, double *ohi, const int32_t *prow, int c)
{
    const int32_t *ent = NULL;
    Py_ssize_t nent = 0;
    if (S->sign_ptr) {
        ent = S->sign_ent + 4 * S->sign_ptr[leaf];
        nent = (Py_ssize_t)(S->sign_ptr[leaf + 1] - S->sign_ptr[leaf]);
    }
    const unsigned char *piv = leaf_pivots(S, m, prow, c);
    return (S->safe ? reduce_line_safe : reduce_line_fast)(S->C, lo, hi, m, ent, nent, olo, ohi,
                                                           S->col, S->mask, piv);
}

/* (olo, ohi) := (max(olo, lo), min(ohi, hi)) entrywise, NaN-exact or fast */
static void merge(int exact, int mm, double *restrict olo, double *restrict ohi,
                  const double *restrict lo, const double *restrict hi)
{
    if (exact)
        for (int x = 0; x < mm; x++) {
            olo[x] = mx(olo[x], lo[x]);
            ohi[x] = mn(ohi[x], hi[x]);
        }
    else
        for (int x = 0; x < mm; x++) {
            olo[x] = MX(0, olo[x], lo[x]);
            ohi[x] = MN(0, ohi[x], hi[x]);
        }
}

/* The box (m points) at projection level ``lev``: reduce it to (olo, ohi), return emptiness.
 * sel/nsel: the axes to use (NULL: all); leaf: this box's index among the boxes of its level
 * (its leaves are leaf * (leaves below it) + ...).
 *
 * When the sweep's box is finite and bounded (S->safe = 0), projection and the line reduction
 * cannot make a NaN or an infinity, and back-projection makes one (an empty candidate, +-inf)
 * only where it declares the axis empty: so the fast kernels run, an axis found empty (or
 * whose child is empty, whose bounds may hold NaN) is back-projected again NaN-exact, and from
 * the first empty axis on the intersection is NaN-exact too.  The result is bitwise that of
 * the NaN-exact kernels, empty boxes included. */
static int reduce_box(Sweep *S, int lev, const double *lo, const double *hi, Py_ssize_t leaf,
                      const int64_t *sel, Py_ssize_t nsel, double *olo, double *ohi,
                      const int32_t *prow, int c);

static int reduce_axes(Sweep *S, int lev, const double *lo, const double *hi, Py_ssize_t leaf,
                       const int64_t *sel, Py_ssize_t nsel, double *olo, double *ohi,
                       const int32_t *prow, int c)
{
    Level *L = &S->L[lev];
    const int m = L->m, mm = m * m;
    if (lev == S->levels)
        return reduce_leaf(S, lo, hi, m, leaf, olo, ohi, prow, c);
    const Consts *C = S->C;
    Py_ssize_t n = sel ? nsel : L->X.A;
    /* the intersection over the axes (backproject's max/min over axis 1): an axis too short to
     * project along contributes the parent, a usable one its back-projection (which need not
     * hold the parent: numpy's scatter leaves at (j, i) what it computed for (i, j), and the
     * parent need not be symmetric) */
    int empty = 0, exact = S->safe, have = 0, unusable = 0;
    Info I = {0, 0, 0.0, 0.0, L->tlo, L->thi, L->dlo, L->dhi, L->mag,
              L->xl, L->xh, L->yl, L->yh, L->wq};
    for (Py_ssize_t q = 0; q < n; q++) {
        Py_ssize_t ax = sel ? (Py_ssize_t)sel[q] : q;
        int a = L->X.a[ax], b = L->X.b[ax];
        const int *o = L->X.o + (size_t)ax * (m - 2);
        (S->safe ? project_safe : project_fast)(C, lo, hi, m, a, b, o, L->clo, L->chi, &I);
        if (!I.valid) {
            unusable = 1; /* an axis too short to project along tells nothing */
            continue;
        }
        /* chosen combinations: the first level gives each axis its pivot row; below it (3-D)
         * the axes are (0, c) for the row's c (axis number c - 1), each leaf mapping the row */
        const int32_t *crow = prow;
        const int64_t *csel = NULL;
        Py_ssize_t ncsel = 0;
        int cc = -1;
        if (S->piv && lev == 0)
            crow = S->piv + (size_t)q * S->npiv;
        if (S->piv && lev > 0)
            cc = a == 0 ? b : -1;
        if (crow && lev + 1 < S->levels) {
            for (int r = 0; r < S->npiv; r++)
                if (crow[r] >= 0)
                    S->sel2[ncsel++] = crow[r] - 1;
            csel = S->sel2;
        }
        int ce = reduce_box(S, lev + 1, L->clo, L->chi, leaf * L->X.A + ax, csel, ncsel,
                            L->rlo, L->rhi, crow, cc);
        int e = 1;
        if (!S->safe && !ce)
            e = backproject_fast(C, lo, hi, m, a, b, o, &I, L->rlo, L->rhi, ce, L->olo, L->ohi,
                                 &L->W);
        if (e)
            e = backproject_safe(C, lo, hi, m, a, b, o, &I, L->rlo, L->rhi, ce, L->olo, L->ohi,
                                 &L->W);
        e |= I.empty;
        empty |= e;
        exact |= e;
        if (!have) {
            memcpy(olo, L->olo, sizeof(double) * mm);
            memcpy(ohi, L->ohi, sizeof(double) * mm);
            have = 1;
        } else {
            merge(exact, mm, olo, ohi, L->olo, L->ohi);
        }
    }
    if (!have) {
        memcpy(olo, lo, sizeof(double) * mm);
        memcpy(ohi, hi, sizeof(double) * mm);
    } else if (unusable) {
        merge(exact, mm, olo, ohi, lo, hi);
    }
    for (int x = 0; x < mm; x++) {
        empty |= olo[x] > ohi[x] + C->slack;
        ohi[x] = exact ? mx(ohi[x], olo[x]) : MX(0, ohi[x], olo[x]);
    }
    return empty;
}

/* Whether the box is outside the fast path (not finite, or above BOUND in size: some step
 * could overflow, see reduce_box). */
static int unsafe_box(const double *l, const double *h, Py_ssize_t nn)
{
    const double BOUND = 1e30;
    for (Py_ssize_t x = 0; x < nn; x++)
        if (!(fabs(l[x]) <= BOUND && fabs(h[x]) <= BOUND))
            return 1;
    return 0;
}

/* The box at level ``lev`` (see reduce_axes).  An ordered level (bit lev of S->ordered, only
 * without chosen pivots) takes its axes one after the other, in the order of sel (or all of
 * them in axes_of order), each reducing the box the previous ones left: exactly the one-axis
 * reduction (reduce_axes with that axis alone) of that box, as contract.sweep_numpy(...,
 * ordered=True) computes it; the first axis that empties the box ends it, its result
 * returned.  Without axes, the box as reduce_axes leaves it. */
static int reduce_box(Sweep *S, int lev, const double *lo, const double *hi, Py_ssize_t leaf,
                      const int64_t *sel, Py_ssize_t nsel, double *olo, double *ohi,
                      const int32_t *prow, int c)
{
    Level *L = &S->L[lev];
    Py_ssize_t n_ax = sel ? nsel : L->X.A;
    if (lev == S->levels || !(S->ordered >> lev & 1) || n_ax == 0 || S->piv)
        return reduce_axes(S, lev, lo, hi, leaf, sel, nsel, olo, ohi, prow, c);
    const size_t bytes = sizeof(double) * (size_t)L->m * L->m;
    for (Py_ssize_t q = 0; q < n_ax; q++) {
        int64_t ax = sel ? sel[q] : (int64_t)q;
        if (reduce_axes(S, lev, q ? L->glo : lo, q ? L->ghi : hi, leaf, &ax, 1, olo, ohi, prow, c))
            return 1;
        if (q + 1 < n_ax) {
            memcpy(L->glo, olo, bytes);
            memcpy(L->ghi, ohi, bytes);
        }
    }
    return 0;
}

PyDoc_STRVAR(sweep_doc,
"sweep(lo, hi, out_lo, out_hi, levels, monotone, sel, sign_ptr, sign_ent, consts[, pivots[, ordered]]) -> bool\n\n"
"One sweep of the n x n box (lo, hi), float64 C-contiguous; writes the reduced box to\n"
"out_lo/out_hi and returns its emptiness. levels: projections down to the line; monotone:\n"
"bool; sel: int64 first-level axes (or None: all); sign_ptr (int64, leaves + 1) and sign_ent\n"
"(int32, (E, 4) rows j, i, k, which) or None; consts: (REL, ATOL, OPERAND_REL, SLACK,\n"
"MIN_AXIS); pivots: int32 (len(sel), P - 1) chosen combinations (contract.choose) or None;\n"
"ordered: the first-level axes one after the other, each reducing the box the previous ones\n"
"left (Gauss-Seidel; not with pivots), instead of all of them on the same box.");

static PyObject *py_sweep(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o_lo, *o_hi, *o_olo, *o_ohi, *o_sel, *o_ptr, *o_ent, *o_piv = Py_None;
    int levels, monotone, ordered = 0;
    Consts C;
    if (!PyArg_ParseTuple(args, "OOOOipOOO(ddddd)|Oi", &o_lo, &o_hi, &o_olo, &o_ohi, &levels,
                          &monotone, &o_sel, &o_ptr, &o_ent, &C.rel, &C.atol, &C.operand_rel,
                          &C.slack, &C.min_axis, &o_piv, &ordered))
        return NULL;
    C.monotone = monotone;
    Py_buffer b_lo = {0}, b_hi = {0}, b_olo = {0}, b_ohi = {0}, b_sel = {0}, b_ptr = {0},
              b_ent = {0}, b_piv = {0};
    int have_sel = 0, have_signs = 0, ok = 0, empty = 0, started = 0;
    Sweep S;
    memset(&S, 0, sizeof(S));
    if (get_buffer(o_lo, &b_lo, "d", 8, "lo") < 0)
        goto done;
    if (get_buffer(o_hi, &b_hi, "d", 8, "hi") < 0)
        goto done;
    if (get_buffer(o_olo, &b_olo, "d", 8, "out_lo") < 0)
        goto done;
    if (get_buffer(o_ohi, &b_ohi, "d", 8, "out_hi") < 0)
        goto done;
    Py_ssize_t nn = b_lo.len / 8;
    int n = (int)llround(sqrt((double)nn));
    if ((Py_ssize_t)n * n != nn || b_hi.len != b_lo.len || b_olo.len != b_lo.len
        || b_ohi.len != b_lo.len || b_olo.readonly || b_ohi.readonly) {
        PyErr_SetString(PyExc_ValueError, "sweep: lo, hi, out_lo, out_hi must be n x n, outs writable");
        goto done;
    }
    if (levels < 0 || levels > 7 || n - levels < 1) {
        PyErr_SetString(PyExc_ValueError, "sweep: bad number of levels");
        goto done;
    }
    if (o_sel != Py_None) {
        if (get_buffer(o_sel, &b_sel, "qlLQ", 8, "sel") < 0)
            goto done;
        have_sel = 1;
        Py_ssize_t A = (Py_ssize_t)n * (n - 1) / 2;
        for (Py_ssize_t q = 0; q < b_sel.len / 8; q++) {
            int64_t v = ((const int64_t *)b_sel.buf)[q];
            if (v < 0 || v >= A) {
                PyErr_SetString(PyExc_ValueError, "sweep: axis index out of range");
                goto done;
            }
        }
    }
    if (o_piv != Py_None) {
        if (!have_sel || levels < 1 || levels > 2) {
            PyErr_SetString(PyExc_ValueError, "sweep: pivots need sel and 1 or 2 levels");
            goto done;
        }
        if (get_buffer(o_piv, &b_piv, "iI", 4, "pivots") < 0)
            goto done;
        Py_ssize_t nsel = b_sel.len / 8, np_ = b_piv.ndim == 2 ? b_piv.shape[1] : -1;
        if (b_piv.ndim != 2 || b_piv.shape[0] != nsel || np_ < 1 || np_ > n) {
            PyErr_SetString(PyExc_ValueError, "sweep: pivots must be (len(sel), P - 1)");
            goto done;
        }
        const int32_t *pv = (const int32_t *)b_piv.buf;
        for (Py_ssize_t q = 0; q < nsel * np_; q++)
            if (pv[q] != -1 && (pv[q] < 1 || pv[q] > n - 2)) {
                PyErr_SetString(PyExc_ValueError, "sweep: pivot out of range");
                goto done;
            }
        S.piv = pv;
        S.npiv = (int)np_;
    }
    if (ordered && S.piv) {
        PyErr_SetString(PyExc_ValueError, "sweep: an ordered sweep takes no pivots");
        goto done;
    }
    if (ordered != 0 && ordered != 1) {
        PyErr_SetString(PyExc_ValueError, "sweep: ordered is 0 or 1");
        goto done;
    }
    S.ordered = ordered; /* the first level (contract.sweep_numpy's ordered) */
    if (o_ptr != Py_None) {
        if (get_buffer(o_ptr, &b_ptr, "qlLQ", 8, "sign_ptr") < 0)
            goto done;
        if (get_buffer(o_ent, &b_ent, "iI", 4, "sign_ent") < 0)
            goto done;
        have_signs = 1;
        S.sign_ptr = (const int64_t *)b_ptr.buf;
        S.sign_ent = (const int32_t *)b_ent.buf;
    }
    S.C = &C;
    S.levels = levels;
    /* finite and at most BOUND in size: no step can overflow (see reduce_box) */
    S.safe = unsafe_box((const double *)b_lo.buf, (const double *)b_hi.buf, nn);
    started = 1;
    for (int lev = 0; lev <= levels; lev++)
        if (level_init(&S.L[lev], n - lev) < 0) {
            PyErr_NoMemory();
            goto done;
        }
    int mleaf = n - levels;
    S.col = malloc(sizeof(double) * 4 * mleaf);
    S.mask = calloc((size_t)mleaf * mleaf, 1);
    S.pmask = malloc((size_t)n + 1);
    S.sel2 = malloc(sizeof(int64_t) * ((size_t)S.npiv + 1));
    if (!S.col || !S.mask || !S.pmask || !S.sel2) {
        PyErr_NoMemory();
        goto done;
    }
    if (have_signs) {
        /* leaves and entries in range */
        Py_ssize_t leaves = 1;
        for (int lev = 0; lev < levels; lev++)
            leaves *= S.L[lev].X.A;
        Py_ssize_t E = b_ent.len / 16;
        if (b_ptr.len / 8 != leaves + 1 || S.sign_ptr[0] != 0 || S.sign_ptr[leaves] != E) {
            PyErr_SetString(PyExc_ValueError, "sweep: sign_ptr does not fit the plan");
            goto done;
        }
        for (Py_ssize_t q = 0; q < 4 * E; q++)
            if (S.sign_ent[q] < 0 || S.sign_ent[q] >= mleaf || (q % 4 == 3 && S.sign_ent[q] > 1)) {
                PyErr_SetString(PyExc_ValueError, "sweep: sign entry out of range");
                goto done;
            }
        for (Py_ssize_t q = 0; q < leaves; q++)
            if (S.sign_ptr[q] > S.sign_ptr[q + 1]) {
                PyErr_SetString(PyExc_ValueError, "sweep: sign_ptr not sorted");
                goto done;
            }
    }
    Py_BEGIN_ALLOW_THREADS
    empty = reduce_box(&S, 0, (const double *)b_lo.buf, (const double *)b_hi.buf, 0,
                       have_sel ? (const int64_t *)b_sel.buf : NULL, have_sel ? b_sel.len / 8 : 0,
                       (double *)b_olo.buf, (double *)b_ohi.buf, NULL, -1);
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    if (started)
        for (int lev = 0; lev <= levels; lev++)
            level_free(&S.L[lev]);
    free(S.col);
    free(S.mask);
    free(S.pmask);
    free(S.sel2);
    if (b_piv.obj)
        PyBuffer_Release(&b_piv);
    PyBuffer_Release(&b_lo);
    PyBuffer_Release(&b_hi);
    PyBuffer_Release(&b_olo);
    PyBuffer_Release(&b_ohi);
    if (have_sel)
        PyBuffer_Release(&b_sel);
    if (b_ptr.obj)
        PyBuffer_Release(&b_ptr);
    if (b_ent.obj)
        PyBuffer_Release(&b_ent);
    if (!ok)
        return NULL;
    return PyBool_FromLong(empty);
}

PyDoc_STRVAR(project_doc,
"project(lo, hi, a, b, consts, out_lo, out_hi, t) -> (valid, empty, Dl, Dh)\n\n"
"projection.project (monotone) of the n x n box (lo, hi) along the one axis (a, b), a < b,\n"
"NaN-exact: writes the child box ((n-1) x (n-1): point 0 the merged a = b, then the other\n"
"points in order) to out_lo/out_hi and the other points' t_i to t (2 x (n-2): lower, upper\n"
"rows); returns whether the axis is long enough to project along, whether the projection\n"
"proved the box empty, and the axis length's bounds (info.D).  Bitwise numpy's.");

static PyObject *py_project(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o_lo, *o_hi, *o_clo, *o_chi, *o_t;
    int a, b;
    Consts C;
    if (!PyArg_ParseTuple(args, "OOii(ddddd)OOO", &o_lo, &o_hi, &a, &b, &C.rel, &C.atol,
                          &C.operand_rel, &C.slack, &C.min_axis, &o_clo, &o_chi, &o_t))
        return NULL;
    C.monotone = 1;
    Py_buffer b_lo = {0}, b_hi = {0}, b_clo = {0}, b_chi = {0}, b_t = {0};
    PyObject *result = NULL;
    int *o = NULL;
    double *scratch = NULL;
    if (get_buffer(o_lo, &b_lo, "d", 8, "lo") < 0)
        goto done;
    if (get_buffer(o_hi, &b_hi, "d", 8, "hi") < 0)
        goto done;
    if (get_buffer(o_clo, &b_clo, "d", 8, "out_lo") < 0)
        goto done;
    if (get_buffer(o_chi, &b_chi, "d", 8, "out_hi") < 0)
        goto done;
    if (get_buffer(o_t, &b_t, "d", 8, "t") < 0)
        goto done;
    Py_ssize_t nn = b_lo.len / 8;
    int n = (int)llround(sqrt((double)nn));
    if ((Py_ssize_t)n * n != nn || b_hi.len != b_lo.len || n < 3) {
        PyErr_SetString(PyExc_ValueError, "project: lo, hi must be n x n, n >= 3");
        goto done;
    }
    const int k = n - 2, mc = n - 1;
    if (b_clo.len != 8 * (Py_ssize_t)mc * mc || b_chi.len != b_clo.len
        || b_t.len != 16 * (Py_ssize_t)k || b_clo.readonly || b_chi.readonly || b_t.readonly) {
        PyErr_SetString(PyExc_ValueError, "project: out_lo, out_hi (n-1) x (n-1), t 2 x (n-2), writable");
        goto done;
    }
    if (a < 0 || b <= a || b >= n) {
        PyErr_SetString(PyExc_ValueError, "project: need 0 <= a < b < n");
        goto done;
    }
    o = malloc(sizeof(int) * ((size_t)k + 4)); /* + 4: read by fours */
    scratch = malloc(sizeof(double) * (2 * (size_t)k * k + 6 * (size_t)k + 1));
    if (!o || !scratch) {
        PyErr_NoMemory();
        goto done;
    }
    for (int i = 0, q = 0; i < n; i++)
        if (i != a && i != b)
            o[q++] = i;
    for (int q = k; q < k + 4; q++)
        o[q] = 0;
    double *t = (double *)b_t.buf, *p = scratch;
    Info I = {0, 0, 0.0, 0.0, t, t + k, p, p + (size_t)k * k, p + 2 * (size_t)k * k,
              NULL, NULL, NULL, NULL, NULL};
    p += 2 * (size_t)k * k + k;
    I.xl = p, p += k;
    I.xh = p, p += k;
    I.yl = p, p += k;
    I.yh = p, p += k;
    I.wq = p;
    project_safe(&C, (const double *)b_lo.buf, (const double *)b_hi.buf, n, a, b, o,
                 (double *)b_clo.buf, (double *)b_chi.buf, &I);
    result = Py_BuildValue("(OOdd)", I.valid ? Py_True : Py_False, I.empty ? Py_True : Py_False,
                           I.Dl, I.Dh);
done:
    free(o);
    free(scratch);
    PyBuffer_Release(&b_lo);
    PyBuffer_Release(&b_hi);
    PyBuffer_Release(&b_clo);
    PyBuffer_Release(&b_chi);
    PyBuffer_Release(&b_t);
    return result;
}

/* ---- bound smoothing (locsolve.bounds.smoothing._pass) -----------------------------------
 *
 * One Floyd-Warshall pass over a list of pivots, in place, with numpy's very operations for
 * each pivot j, in its order:
 *     hi = minimum(hi, hi[:, j, None] + hi[None, j, :])
 *     lo = maximum(lo, lo[:, j, None] - hi[None, j, :])
 *     lo = maximum(lo, lo[None, j, :] - hi[:, j, None])
 * Each numpy line reads row and column j as they were before it, so the three are one
 * update of each element (i, k) from six vectors of length n: row and column j of hi before
 * the pivot (hr, hc), after its first line (hr2, hc2), column j of lo before it (lc) and row j
 * of lo after its second line (lr2); every element then reads only itself and those vectors,
 * and the pass is bitwise numpy's in any order of the elements.  SMOOTH_BLOCK pivots are
 * applied per visit of an element (the vectors of pivot p are its row and column after the
 * block's earlier pivots, O(block^2 n)): one pass over memory per block instead of three per
 * pivot. */

#define SMOOTH_BLOCK 8

typedef struct {
    double *hr, *hc, *hr2, *hc2, *lc, *lr2;
} PivotVec;

/* element (i, k) after pivot p: (h, l) from the vectors */
INLINE void smooth_elem(const PivotVec *V, Py_ssize_t i, Py_ssize_t k, double *h, double *l)
{
    *h = mn(*h, V->hc[i] + V->hr[k]);
    *l = mx(*l, V->lc[i] - V->hr2[k]);
    *l = mx(*l, V->lr2[k] - V->hc2[i]);
}

/* The element loop of a block where no NaN can occur (``safe``: plain comparisons, which
 * the compiler vectorizes; with no NaN operand they pick what mn/mx pick, ties included), or
 * NaN-exact. */
#define SMOOTH_ROWS(MIN_T, MAX_T)                                                            \
    for (Py_ssize_t i = 0; i < n; i++) {                                                     \
        double *hrow = hi + i * n, *lrw = lo + i * n;                                        \
        for (int q = 0; q < P; q++) {                                                        \
            const PivotVec *W = &V[q];                                                       \
            double hci = W->hc[i], lci = W->lc[i], hc2i = W->hc2[i];                         \
            const double *hr = W->hr, *hr2 = W->hr2, *lr2 = W->lr2;                          \
            for (Py_ssize_t k = 0; k < n; k++) {                                             \
                double h = hrow[k], l = lrw[k];                                              \
                double t = hci + hr[k];                                                      \
                h = MIN_T(h, t);                                                             \
                t = lci - hr2[k];                                                            \
                l = MAX_T(l, t);                                                             \
                t = lr2[k] - hc2i;                                                           \
                l = MAX_T(l, t);                                                             \
                hrow[k] = h;                                                                 \
                lrw[k] = l;                                                                  \
            }                                                                                \
        }                                                                                    \
    }

#define FAST_MIN(a, b) ((a) < (b) ? (a) : (b))
#define FAST_MAX(a, b) ((a) > (b) ? (a) : (b))

static void smooth_block(double *lo, double *hi, Py_ssize_t n, const Py_ssize_t *J, int P,
                         double *work, int safe)
{
    PivotVec V[SMOOTH_BLOCK];
    /* per pivot: rows and columns of lo and hi as they are when it comes */
    double *lrow = work, *p = work + n;
    for (int q = 0; q < P; q++) {
        V[q].hr = p, p += n;
        V[q].hc = p, p += n;
        V[q].hr2 = p, p += n;
        V[q].hc2 = p, p += n;
        V[q].lc = p, p += n;
        V[q].lr2 = p, p += n;
    }
    for (int q = 0; q < P; q++) {
        Py_ssize_t j = J[q];
        PivotVec *W = &V[q];
        /* row j and column j of hi and lo now: as stored, then through pivots 0..q-1 */
        for (Py_ssize_t x = 0; x < n; x++) {
            double hr = hi[j * n + x], hc = hi[x * n + j];
            double lr = lo[j * n + x], lc = lo[x * n + j];
            for (int r = 0; r < q; r++) {
                smooth_elem(&V[r], j, x, &hr, &lr);
                smooth_elem(&V[r], x, j, &hc, &lc);
            }
            W->hr[x] = hr;
            W->hc[x] = hc;
            W->lc[x] = lc;
            lrow[x] = lr;
        }
        double hcj = W->hc[j], hrj = W->hr[j], lcj = W->lc[j];
        for (Py_ssize_t x = 0; x < n; x++) {
            W->hr2[x] = mn(W->hr[x], hcj + W->hr[x]);
            W->hc2[x] = mn(W->hc[x], W->hc[x] + hrj);
        }
        for (Py_ssize_t x = 0; x < n; x++)
            W->lr2[x] = mx(lrow[x], lcj - W->hr2[x]);
    }
    if (safe) {
        SMOOTH_ROWS(FAST_MIN, FAST_MAX)
    } else {
        SMOOTH_ROWS(mn, mx)
    }
}

PyDoc_STRVAR(smooth_doc,
"smooth_pass(lo, hi, first, last[, pivots]) -> None\n\n"
"One bound-smoothing pass (smoothing._pass) over the pivots first..last-1 (or the int64\n"
"pivots given, in their order) of the n x n distance bounds lo, hi (float64, C-contiguous,\n"
"written in place): bitwise numpy's.");

static PyObject *py_smooth_pass(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o_lo, *o_hi, *o_piv = Py_None;
    Py_ssize_t first, last;
    if (!PyArg_ParseTuple(args, "OOnn|O", &o_lo, &o_hi, &first, &last, &o_piv))
        return NULL;
    Py_buffer b_lo = {0}, b_hi = {0}, b_piv = {0};
    int have_piv = 0;
    PyObject *result = NULL;
    double *work = NULL;
    Py_ssize_t *J = NULL;
    if (get_buffer(o_lo, &b_lo, "d", 8, "lo") < 0)
        goto done;
    if (get_buffer(o_hi, &b_hi, "d", 8, "hi") < 0)
        goto done;
    if (o_piv != Py_None) {
        if (get_buffer(o_piv, &b_piv, "qlL", 8, "pivots") < 0)
            goto done;
        have_piv = 1;
    }
    if (b_lo.readonly || b_hi.readonly) {
        PyErr_SetString(PyExc_ValueError, "smooth_pass: lo and hi must be writable");
        goto done;
    }
    Py_ssize_t nn = b_lo.len / 8, n = 0;
    while (n * n < nn)
        n++;
    if (n * n != nn || b_hi.len != b_lo.len || first < 0 || last > n || first > last) {
        PyErr_SetString(PyExc_ValueError, "smooth_pass: two n x n boxes and 0 <= first <= last <= n");
        goto done;
    }
    Py_ssize_t count = have_piv ? b_piv.len / 8 : last - first;
    J = malloc(sizeof(Py_ssize_t) * (size_t)(count + 1));
    work = malloc(sizeof(double) * (size_t)(n + 1) * (6 * SMOOTH_BLOCK + 1));
    if (work == NULL || J == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t x = 0; x < count; x++) {
        J[x] = have_piv ? (Py_ssize_t)((const int64_t *)b_piv.buf)[x] : first + x;
        if (J[x] < 0 || J[x] >= n) {
            PyErr_SetString(PyExc_ValueError, "smooth_pass: a pivot out of range");
            goto done;
        }
    }
    Py_BEGIN_ALLOW_THREADS
    /* no NaN can arise in the pass when every lower bound is finite and no upper bound is
     * NaN or -inf: hi only takes sums of its own entries (never inf - inf), lo differences of
     * a finite bound and an upper one (finite or -inf) and stays finite */
    const double *L = (const double *)b_lo.buf, *H = (const double *)b_hi.buf;
    int safe = 1;
    for (Py_ssize_t x = 0; x < nn; x++)
        if (!isfinite(L[x]) || H[x] != H[x] || H[x] == -INFINITY) {
            safe = 0;
            break;
        }
    for (Py_ssize_t x = 0; x < count; x += SMOOTH_BLOCK) {
        int P = (int)((count - x) < SMOOTH_BLOCK ? (count - x) : SMOOTH_BLOCK);
        smooth_block((double *)b_lo.buf, (double *)b_hi.buf, n, J + x, P, work, safe);
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    free(work);
    free(J);
    PyBuffer_Release(&b_lo);
    PyBuffer_Release(&b_hi);
    if (have_piv)
        PyBuffer_Release(&b_piv);
    return result;
}

PyDoc_STRVAR(set_isa_doc,
"set_isa(name) -> str\n\n"
"Which row kernel of Algorithm 1 runs: \"avx2\" (where the processor has it) or \"scalar\";\n"
"returns the previous one. For the tests: both give the same bits.");

static PyObject *py_set_isa(PyObject *self, PyObject *arg)
{
    (void)self;
    const char *name = PyUnicode_AsUTF8(arg);
    if (name == NULL)
        return NULL;
#ifdef HAVE_AVX2_ROW
    const char *prev = use_avx2 ? "avx2" : "scalar";
    if (strcmp(name, "avx2") == 0) {
        __builtin_cpu_init();
        if (!__builtin_cpu_supports("avx2")) {
            PyErr_SetString(PyExc_ValueError, "set_isa: this processor has no AVX2");
            return NULL;
        }
        use_avx2 = 1;
    } else if (strcmp(name, "scalar") == 0) {
        use_avx2 = 0;
    } else {
        PyErr_SetString(PyExc_ValueError, "set_isa: 'avx2' or 'scalar'");
        return NULL;
    }
#else
    const char *prev = "scalar";
    if (strcmp(name, "scalar") != 0) {
        PyErr_SetString(PyExc_ValueError, "set_isa: built without AVX2");
        return NULL;
    }
#endif
    return PyUnicode_FromString(prev);
}

static PyObject *py_isa(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
#ifdef HAVE_AVX2_ROW
    return PyUnicode_FromString(use_avx2 ? "avx2" : "scalar");
#else
    return PyUnicode_FromString("scalar");
#endif
}

static PyMethodDef methods[] = {
    {"sweep", py_sweep, METH_VARARGS, sweep_doc},
    {"project", py_project, METH_VARARGS, project_doc},
    {"smooth_pass", py_smooth_pass, METH_VARARGS, smooth_doc},
    {"set_isa", py_set_isa, METH_O, set_isa_doc},
    {"isa", py_isa, METH_NOARGS, "isa() -> str: the row kernel in use, \"avx2\" or \"scalar\"."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_sweep",
    "Compiled reduction sweep of locsolve.bounds (see locsolve.bounds.kernel).", -1, methods,
};

PyMODINIT_FUNC PyInit__sweep(void)
{
    PyObject *mod = PyModule_Create(&module);
    if (mod == NULL)
        return NULL;
#ifdef HAVE_AVX2_ROW
    __builtin_cpu_init();
    use_avx2 = __builtin_cpu_supports("avx2") && getenv("LOCSOLVE_NO_AVX2") == NULL;
#endif
    return mod;
}
