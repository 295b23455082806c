/* cos and sin of a frame kernel's joint angles, four at a time (armdyn.compiled.frame_c puts
   this before each frame kernel's source and calls armdyn_sincos in place of its cos and sin
   calls). libm's sincos costs about 12 ns an angle, three quarters of a 7-joint placement;
   this is the same method as libm's (fdlibm's, as FreeBSD's msun): the angle reduced by
   Cody-Waite with pi/2 in three parts (about 118 bits) to y0 + y1, |y0| <= pi/4, then
   fdlibm's polynomials __kernel_sin and __kernel_cos (under 1 ulp each), in GCC/Clang vector
   types (AVX where the flags allow it). Angles of magnitude 2^19 and more (where fn * pio2_1
   would no longer be exact) go to libm's cos and sin instead.

   The reduction constants and the polynomials' coefficients are fdlibm's (e_rem_pio2.c,
   k_sin.c, k_cos.c), whose notice says:
   Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
   Developed at SunPro, a Sun Microsystems, Inc. business.
   Permission to use, copy, modify, and distribute this software is freely granted, provided
   that this notice is preserved. */
#include <math.h>
#include <stdint.h>
#include <string.h>

typedef double armdyn_v4d __attribute__((vector_size(32)));
typedef uint64_t armdyn_v4u __attribute__((vector_size(32)));

static void armdyn_sincos4(const double *x, double *c, double *s) {
    armdyn_v4d X;
    memcpy(&X, x, sizeof X);
    const armdyn_v4d shift = X * 0.0 + 0x1.8p52; /* adding it rounds to an integer */
    const armdyn_v4d shifted = X * 6.36619772367581382433e-01 + shift;
    const armdyn_v4d fn = shifted - shift;
    const armdyn_v4d t = X - fn * 1.57079632673412561417e+00; /* exact for |fn| < 2^20 */
    armdyn_v4d w = fn * 6.07710050630396597660e-11;
    const armdyn_v4d r = t - w;
    w = fn * 2.02226624879595063154e-21 - ((t - r) - w);
    const armdyn_v4d y0 = r - w;
    const armdyn_v4d y1 = (r - y0) - w;
    const armdyn_v4d z = y0 * y0, v = z * y0;
    const armdyn_v4d rs = 8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04
        + z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08
        + z * 1.58969099521155010221e-10)));
    const armdyn_v4d sn = y0 - ((z * (0.5 * y1 - v * rs) - y1)
                                - v * -1.66666666666666324348e-01);
    const armdyn_v4d rc = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03
        + z * (2.48015872894767294178e-05 + z * (-2.75573143513906633035e-07
        + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    const armdyn_v4d hz = 0.5 * z, wc = 1.0 - hz;
    const armdyn_v4d cs = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));
    /* the quadrant n mod 4: odd swaps sine and cosine; the signs by quadrant. n's low bits
       are those of the shifted sum's significand (1.5 2^52 + fn, two's complement for a
       negative fn): no conversion to integers, which AVX does one lane at a time */
    const armdyn_v4u n = (armdyn_v4u)shifted;
    const armdyn_v4u swap = (armdyn_v4u){0, 0, 0, 0} - (n & 1);
    const armdyn_v4u sbits = (armdyn_v4u)sn, cbits = (armdyn_v4u)cs;
    const armdyn_v4u sine = ((sbits & ~swap) | (cbits & swap)) ^ ((n & 2) << 62);
    const armdyn_v4u cosine = ((cbits & ~swap) | (sbits & swap)) ^ (((n + 1) & 2) << 62);
    memcpy(s, &sine, sizeof sine);
    memcpy(c, &cosine, sizeof cosine);
}

/* c[k], s[k] = cos, sin of x[k] for k < count (count a multiple of 4, x padded). */
static void armdyn_sincos(const double *x, int count, double *c, double *s) {
    for (int k = 0; k < count; ++k)
        if (!(fabs(x[k]) < 0x1p19)) {
            for (int j = 0; j < count; ++j) {
                c[j] = cos(x[j]);
                s[j] = sin(x[j]);
            }
            return;
        }
    for (int k = 0; k < count; k += 4) armdyn_sincos4(x + k, c + k, s + k);
}
