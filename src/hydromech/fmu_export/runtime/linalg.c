/* linalg.c - dense LU factorisation with partial pivoting, for the integrator's iteration matrix
 * and for the Newton loops of the generated code (declared in hm_model.h). */
#include <math.h>

#include "hm_model.h"

/* Factor the row-major n x n matrix A in place as P A = L U (unit lower L below the diagonal,
 * U on and above it); piv[k] is the row swapped with row k at step k.  Returns 1 if a pivot is
 * exactly zero or not finite (singular or poisoned matrix), else 0. */
int hm_lu_factor(int n, double *A, int *piv)
{
    int i, j, k, p;

    for (k = 0; k < n; k++) {
        double amax = fabs(A[k * n + k]);
        p = k;
        for (i = k + 1; i < n; i++) {
            double a = fabs(A[i * n + k]);
            if (a > amax) { amax = a; p = i; }
        }
        piv[k] = p;
        if (!(amax > 0.0) || !isfinite(amax)) return 1;
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
        }
        for (i = k + 1; i < n; i++) {
            double l = A[i * n + k] / A[k * n + k];
            A[i * n + k] = l;
            if (l != 0.0)
                for (j = k + 1; j < n; j++) A[i * n + j] -= l * A[k * n + j];
        }
    }
    return 0;
}

/* Solve A x = b with the factors from hm_lu_factor; b is overwritten by x. */
void hm_lu_solve(int n, const double *A, const int *piv, double *b)
{
    int i, j;

    for (i = 0; i < n; i++) {          /* apply the row swaps in the order they were made */
        int p = piv[i];
        if (p != i) { double t = b[i]; b[i] = b[p]; b[p] = t; }
    }
    for (i = 1; i < n; i++) {          /* L y = P b */
        double s = b[i];
        for (j = 0; j < i; j++) s -= A[i * n + j] * b[j];
        b[i] = s;
    }
    for (i = n - 1; i >= 0; i--) {     /* U x = y */
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= A[i * n + j] * b[j];
        b[i] = s / A[i * n + i];
    }
}
