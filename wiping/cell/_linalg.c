/* Small dense linear algebra of the compiled tick (wiping/cell/_physics_loop.c calls it). */
#include <math.h>

/* out = a⁻¹ (6 × 6) by Gauss-Jordan elimination with partial pivoting; a singular a gives
 * non-finite entries, as the LAPACK inverse the Python method uses. */
void wiping_inverse6(const double *a, double *out)
{
    double m[6][12];
    for (int i = 0; i < 6; i++)
        for (int k = 0; k < 12; k++)
            m[i][k] = k < 6 ? a[i * 6 + k] : (double)(k - 6 == i);
    for (int c = 0; c < 6; c++) {
        int p = c;
        for (int i = c + 1; i < 6; i++)
            if (fabs(m[i][c]) > fabs(m[p][c]))
                p = i;
        if (p != c)
            for (int k = 0; k < 12; k++) {
                const double t = m[c][k];
                m[c][k] = m[p][k];
                m[p][k] = t;
            }
        const double inv = 1.0 / m[c][c];
        for (int k = 0; k < 12; k++)
            m[c][k] *= inv;
        for (int i = 0; i < 6; i++) {
            if (i == c)
                continue;
            const double f = m[i][c];
            for (int k = 0; k < 12; k++)
                m[i][k] -= f * m[c][k];
        }
    }
    for (int i = 0; i < 6; i++)
        for (int k = 0; k < 6; k++)
            out[i * 6 + k] = m[i][k + 6];
}
