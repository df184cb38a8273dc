/* multiscatter.cl -- the albedo-table lookup of the energy compensation.
 *
 * The tables 1 - E(mu, r) and B(mu, r) of pbrviz.brdf.multiscatter are compiled
 * in as float32 constants MS_1ME and MS_B. ms_tables.h is not a file: the source
 * reader (pbrviz.kernel_source.ms_tables_source) makes it from data/ms_albedo.npz
 * for the variant of the -D define MODEL_MS_TABLE, and only where that is not 0,
 * so a program without compensation carries no table. ms_bilinear reads one with
 * bilinear interpolation in (sqrt(mu), sqrt(r)), the same lookup as its NumPy twin
 * pbrviz.brdf.multiscatter.ms_bilinear. Width-generic (common.h): 1, 8 or 16
 * pixels, a gather of four entries per pixel. The BRDF's compensation reads the
 * material's own E(mu) curve instead (brdf.cl's ms_curve: the roughness step done
 * on the host, two loads per pixel); the tables stay for ms_bilinear's other users.
 */
#ifndef PBRVIZ_MULTISCATTER_CL
#define PBRVIZ_MULTISCATTER_CL
#include "common.h"

#if MODEL_MS_TABLE != 0
#include "ms_tables.h"
#else
#define MS_N_MU 64
#define MS_N_R 64
#endif

#if PBRVIZ_WIDTH == 1
#define MS_INT(x) convert_int(x)
#define MS_REAL(i) convert_float(i)
#define MS_FETCH(t, i) (t[i])
#elif PBRVIZ_WIDTH == 8
#define MS_INT(x) convert_int8(x)
#define MS_REAL(i) convert_float8(i)
#define MS_FETCH(t, i) ((float8)(t[(i).s0], t[(i).s1], t[(i).s2], t[(i).s3], \
                                 t[(i).s4], t[(i).s5], t[(i).s6], t[(i).s7]))
#else
#define MS_INT(x) convert_int16(x)
#define MS_REAL(i) convert_float16(i)
#define MS_FETCH(t, i) ((float16)(t[(i).s0], t[(i).s1], t[(i).s2], t[(i).s3], \
                                  t[(i).s4], t[(i).s5], t[(i).s6], t[(i).s7], \
                                  t[(i).s8], t[(i).s9], t[(i).sa], t[(i).sb], \
                                  t[(i).sc], t[(i).sd], t[(i).se], t[(i).sf]))
#endif

/* t: (MS_N_MU, MS_N_R) row-major, nodes uniform in sqrt(mu) and sqrt(r); mu and
 * r clamped to [0, 1] (fmax/fmin: NaN -> 0); the cell index is clamped so
 * mu = 1, r = 1 use the last cell. */
PBRVIZ_FN REAL ms_bilinear(const constant float* t, REAL mu, REAL r)
{
    REAL x = sqrt(fmin(fmax(mu, 0.0f), 1.0f)) * (REAL)(MS_N_MU - 1);
    REAL y = sqrt(fmin(fmax(r, 0.0f), 1.0f)) * (REAL)(MS_N_R - 1);
    /* x, y >= 0: truncation is floor, inline (PoCL's floor is an out-of-line call) */
    RINT ix = min(MS_INT(x), (RINT)(MS_N_MU - 2)), iy = min(MS_INT(y), (RINT)(MS_N_R - 2));
    REAL x0 = MS_REAL(ix), y0 = MS_REAL(iy);
    REAL tx = x - x0, ty = y - y0;
    RINT i = ix * MS_N_R + iy;
    REAL e00 = MS_FETCH(t, i), e01 = MS_FETCH(t, i + 1);
    REAL e10 = MS_FETCH(t, i + MS_N_R), e11 = MS_FETCH(t, i + MS_N_R + 1);
    REAL a = e00 + (e01 - e00) * ty;                  /* OpenCL mix(a, b, t) = a + (b - a) t */
    REAL b = e10 + (e11 - e10) * ty;
    return a + (b - a) * tx;
}

#endif
