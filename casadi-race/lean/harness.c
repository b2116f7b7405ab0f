/* A lean C harness for CasADi's generated C, to check the race's Rust wrapper against it:
   the function called directly from C (gcc -O3, no -fPIC), work arrays allocated once,
   inputs cycled from 1,024 random states, thread CPU time, median of 301 passes.
   Build (see lean.sh): -DFN=<symbol> -DN=<active coordinates> -DSPLIT=1 for the inputs
   q1, q2, q1dot, q2dot, p (parameters as an input or folded), -DSPLIT=0 for q, qd
   (textbook formulation). */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#ifndef STATES
#define STATES 1024
#endif
#define PASSES 301

typedef long long int cs_int;
int FN(const double **arg, double **res, cs_int *iw, double *w, int mem);
int CAT(FN, _work)(cs_int *sz_arg, cs_int *sz_res, cs_int *sz_iw, cs_int *sz_w);

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(void) {
  cs_int sa, sr, si, sw;
  CAT(FN, _work)(&sa, &sr, &si, &sw);
  if (sa < 5) sa = 5;
  if (sr < 9) sr = 9;
  /* One state per row: q1 (N), q2, q1dot (N), q2dot; angles in [-3.2, 3.2], rates in [-3, 3]. */
  static double x[STATES][2 * N + 2];
  static double p[64];
  srand(7);
  for (int j = 0; j < STATES; j++)
    for (int i = 0; i < 2 * N + 2; i++) {
      double u = rand() / (double)RAND_MAX;
      x[j][i] = i < N + 1 ? -3.2 + 6.4 * u : -3.0 + 6.0 * u;
    }
  const double **arg = calloc(STATES * sa, sizeof *arg);
  static double out[9][64];
  double **res = calloc(sr, sizeof *res);
  cs_int *iw = calloc(si + 1, sizeof *iw);
  double *w = calloc(sw + 1, sizeof *w);
  if (!arg || !res || !iw || !w) return 1;
  for (int k = 0; k < 9; k++) res[k] = out[k];
  for (int j = 0; j < STATES; j++) {
    const double **a = arg + j * sa;
#if SPLIT
    a[0] = &x[j][0], a[1] = &x[j][N], a[2] = &x[j][N + 1], a[3] = &x[j][2 * N + 1], a[4] = p;
#else
    a[0] = &x[j][0], a[1] = &x[j][N + 1];
#endif
  }
  static double t[PASSES];
  for (int r = 0; r <= PASSES; r++) {
    double t0 = now_ns();
    for (int j = 0; j < STATES; j++) {
      FN(arg + j * sa, res, iw, w, 0);
      __asm__ volatile("" ::: "memory");
    }
    double dt = (now_ns() - t0) / STATES;
    if (r > 0) t[r - 1] = dt; /* the first pass warms up */
  }
  qsort(t, PASSES, sizeof t[0], cmp);
  printf("%.1f ns per call (median of %d passes of %d states; fastest pass %.1f)\n", t[PASSES / 2],
         PASSES, STATES, t[0]);
  return 0;
}
