/* C API of the CasADi shim used by dynamics-gen (feature `casadi`).
 *
 * Handles are opaque and owned by the caller: every `cs_*_new`-like call that returns a
 * handle must be paired with `cs_sx_free` / `cs_fn_free`. No entry point lets a C++
 * exception escape: failures return NULL (handles, strings) or -1 (integers), and
 * `cs_last_error` gives the message of the last failure on the calling thread. */
#ifndef DYNAMICS_GEN_CASADI_SHIM_H
#define DYNAMICS_GEN_CASADI_SHIM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs_sx cs_sx; /* a casadi::SX matrix expression */
typedef struct cs_fn cs_fn; /* a casadi::Function */

/* Message of the last failure on this thread ("" when none); valid until the next call. */
const char *cs_last_error(void);
/* CasADi's version string. */
const char *cs_version(void);

cs_sx *cs_sx_sym(const char *name, int64_t rows, int64_t cols);
cs_sx *cs_sx_const(double value);
cs_sx *cs_sx_zeros(int64_t rows, int64_t cols);
cs_sx *cs_sx_clone(const cs_sx *x);
void cs_sx_free(cs_sx *x);
/* Writes rows and columns; returns 0, or -1 on a NULL handle. */
int cs_sx_shape(const cs_sx *x, int64_t *rows, int64_t *cols);

/* 0 add, 1 sub, 2 elementwise mul, 3 div, 4 pow, 5 mtimes. */
cs_sx *cs_sx_binary(int op, const cs_sx *a, const cs_sx *b);
/* 0 neg, 1 sin, 2 cos, 3 tan, 4 sqrt, 5 exp, 6 log, 7 transpose, 8 densify, 9 inv. */
cs_sx *cs_sx_unary(int op, const cs_sx *a);
/* Element (row, col). */
cs_sx *cs_sx_get(const cs_sx *a, int64_t row, int64_t col);
/* Vertical (vertical != 0) or horizontal concatenation of n expressions. */
cs_sx *cs_sx_cat(int vertical, const cs_sx *const *xs, int64_t n);
cs_sx *cs_sx_jacobian(const cs_sx *f, const cs_sx *x);
cs_sx *cs_sx_gradient(const cs_sx *f, const cs_sx *x);
cs_sx *cs_sx_solve(const cs_sx *a, const cs_sx *b);
/* Printed form (caller frees with cs_string_free). */
char *cs_sx_repr(const cs_sx *x);

/* A Function of symbolic inputs; cse != 0 sets the "cse" option. */
cs_fn *cs_fn_new(const char *name, const cs_sx *const *inputs, int64_t n_in,
                 const cs_sx *const *outputs, int64_t n_out, int cse);
void cs_fn_free(cs_fn *f);
int64_t cs_fn_n_in(const cs_fn *f);
int64_t cs_fn_n_out(const cs_fn *f);
/* Shape of input (is_output == 0) or output (is_output != 0) number i; 0 or -1. */
int cs_fn_shape(const cs_fn *f, int is_output, int64_t i, int64_t *rows, int64_t *cols);
int64_t cs_fn_n_instructions(const cs_fn *f);
/* Work array sizes of the generated code: arg, res, iw, w. */
int cs_fn_work(const cs_fn *f, int64_t *sz_arg, int64_t *sz_res, int64_t *sz_iw, int64_t *sz_w);
/* Numeric evaluation. inputs[i] holds rows*cols doubles of input i (column-major), outputs[i]
 * receives rows*cols doubles of output i (dense, column-major). Returns 0 or -1. */
int cs_fn_eval(const cs_fn *f, const double *const *inputs, double *const *outputs);
/* C source from CasADi's CodeGenerator (caller frees with cs_string_free). */
char *cs_fn_codegen(const cs_fn *f, const char *file_name);

void cs_string_free(char *s);

#ifdef __cplusplus
}
#endif

#endif
