// The extern "C" shim between dynamics-gen and CasADi's C++ API. See casadi_shim.h.
// Every entry point runs inside `guard`, which turns any C++ exception into an error code.
#include "casadi_shim.h"

#include <casadi/casadi.hpp>
#include <casadi/config.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

struct cs_sx {
  casadi::SX x;
};
struct cs_fn {
  casadi::Function f;
};

namespace {

std::string &last_error() {
  static thread_local std::string message;
  return message;
}

template <class F, class R>
R guard(F &&body, R fail) {
  try {
    last_error().clear();
    return body();
  } catch (const std::exception &e) {
    last_error() = e.what();
  } catch (...) {
    last_error() = "unknown C++ exception in the CasADi shim";
  }
  return fail;
}

struct NullHandle : std::exception {
  const char *what() const noexcept override { return "NULL handle passed to the CasADi shim"; }
};

template <class T>
const T &deref(const T *p) {
  if (!p) throw NullHandle();
  return *p;
}

cs_sx *wrap(casadi::SX x) { return new cs_sx{std::move(x)}; }

char *copy_string(const std::string &s) {
  char *out = static_cast<char *>(std::malloc(s.size() + 1));
  if (!out) throw std::bad_alloc();
  std::memcpy(out, s.c_str(), s.size() + 1);
  return out;
}

std::vector<casadi::SX> collect(const cs_sx *const *xs, int64_t n) {
  if (n < 0) throw std::invalid_argument("negative number of expressions");
  if (n > 0 && !xs) throw NullHandle();
  std::vector<casadi::SX> out;
  out.reserve(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) out.push_back(deref(xs[i]).x);
  return out;
}

// Plugins (not needed for SX, AD and codegen) are looked up beside the library we linked.
struct PluginPath {
  PluginPath() {
#ifdef CASADI_SHIM_PLUGIN_DIR
    try {
      casadi::GlobalOptions::setCasadiPath(CASADI_SHIM_PLUGIN_DIR);
    } catch (...) {
    }
#endif
  }
} plugin_path;

}  // namespace

extern "C" {

const char *cs_last_error(void) { return last_error().c_str(); }

const char *cs_version(void) { return CASADI_VERSION_STRING; }

cs_sx *cs_sx_sym(const char *name, int64_t rows, int64_t cols) {
  return guard([&] {
    if (!name) throw NullHandle();
    return wrap(casadi::SX::sym(name, rows, cols));
  }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_const(double value) {
  return guard([&] { return wrap(casadi::SX(value)); }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_zeros(int64_t rows, int64_t cols) {
  return guard([&] { return wrap(casadi::SX::zeros(rows, cols)); },
               static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_clone(const cs_sx *x) {
  return guard([&] { return wrap(deref(x).x); }, static_cast<cs_sx *>(nullptr));
}

void cs_sx_free(cs_sx *x) { delete x; }

int cs_sx_shape(const cs_sx *x, int64_t *rows, int64_t *cols) {
  return guard([&] {
    const casadi::SX &e = deref(x).x;
    if (!rows || !cols) throw NullHandle();
    *rows = e.size1();
    *cols = e.size2();
    return 0;
  }, -1);
}

cs_sx *cs_sx_binary(int op, const cs_sx *a, const cs_sx *b) {
  return guard([&] {
    const casadi::SX &x = deref(a).x;
    const casadi::SX &y = deref(b).x;
    switch (op) {
      case 0: return wrap(x + y);
      case 1: return wrap(x - y);
      case 2: return wrap(x * y);
      case 3: return wrap(x / y);
      case 4: return wrap(pow(x, y));
      case 5: return wrap(mtimes(x, y));
      default: throw std::invalid_argument("unknown binary operation code " + std::to_string(op));
    }
  }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_unary(int op, const cs_sx *a) {
  return guard([&] {
    const casadi::SX &x = deref(a).x;
    switch (op) {
      case 0: return wrap(-x);
      case 1: return wrap(sin(x));
      case 2: return wrap(cos(x));
      case 3: return wrap(tan(x));
      case 4: return wrap(sqrt(x));
      case 5: return wrap(exp(x));
      case 6: return wrap(log(x));
      case 7: return wrap(x.T());
      case 8: return wrap(densify(x));
      case 9: return wrap(inv(x));
      default: throw std::invalid_argument("unknown unary operation code " + std::to_string(op));
    }
  }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_get(const cs_sx *a, int64_t row, int64_t col) {
  return guard([&] {
    const casadi::SX &x = deref(a).x;
    if (row < 0 || col < 0 || row >= x.size1() || col >= x.size2()) {
      throw std::out_of_range("element (" + std::to_string(row) + ", " + std::to_string(col) +
                              ") of a " + x.dim() + " expression");
    }
    return wrap(x(row, col));
  }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_cat(int vertical, const cs_sx *const *xs, int64_t n) {
  return guard([&] {
    std::vector<casadi::SX> parts = collect(xs, n);
    return wrap(vertical ? casadi::SX::vertcat(parts) : casadi::SX::horzcat(parts));
  }, static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_jacobian(const cs_sx *f, const cs_sx *x) {
  return guard([&] { return wrap(jacobian(deref(f).x, deref(x).x)); },
               static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_gradient(const cs_sx *f, const cs_sx *x) {
  return guard([&] { return wrap(gradient(deref(f).x, deref(x).x)); },
               static_cast<cs_sx *>(nullptr));
}

cs_sx *cs_sx_solve(const cs_sx *a, const cs_sx *b) {
  return guard([&] { return wrap(solve(deref(a).x, deref(b).x)); },
               static_cast<cs_sx *>(nullptr));
}

char *cs_sx_repr(const cs_sx *x) {
  return guard([&] { return copy_string(deref(x).x.get_str()); }, static_cast<char *>(nullptr));
}

cs_fn *cs_fn_new(const char *name, const cs_sx *const *inputs, int64_t n_in,
                 const cs_sx *const *outputs, int64_t n_out, int cse) {
  return guard([&] {
    if (!name) throw NullHandle();
    casadi::Dict opts;
    if (cse) opts["cse"] = true;
    return new cs_fn{casadi::Function(name, collect(inputs, n_in), collect(outputs, n_out), opts)};
  }, static_cast<cs_fn *>(nullptr));
}

void cs_fn_free(cs_fn *f) { delete f; }

int64_t cs_fn_n_in(const cs_fn *f) {
  return guard([&] { return static_cast<int64_t>(deref(f).f.n_in()); }, int64_t(-1));
}

int64_t cs_fn_n_out(const cs_fn *f) {
  return guard([&] { return static_cast<int64_t>(deref(f).f.n_out()); }, int64_t(-1));
}

int cs_fn_shape(const cs_fn *f, int is_output, int64_t i, int64_t *rows, int64_t *cols) {
  return guard([&] {
    const casadi::Function &fun = deref(f).f;
    if (!rows || !cols) throw NullHandle();
    int64_t n = is_output ? fun.n_out() : fun.n_in();
    if (i < 0 || i >= n) {
      throw std::out_of_range(std::string(is_output ? "output " : "input ") + std::to_string(i) +
                              " of a function with " + std::to_string(n));
    }
    const casadi::Sparsity &sp = is_output ? fun.sparsity_out(i) : fun.sparsity_in(i);
    *rows = sp.size1();
    *cols = sp.size2();
    return 0;
  }, -1);
}

int64_t cs_fn_n_instructions(const cs_fn *f) {
  return guard([&] { return static_cast<int64_t>(deref(f).f.n_instructions()); }, int64_t(-1));
}

int cs_fn_work(const cs_fn *f, int64_t *sz_arg, int64_t *sz_res, int64_t *sz_iw, int64_t *sz_w) {
  return guard([&] {
    const casadi::Function &fun = deref(f).f;
    if (!sz_arg || !sz_res || !sz_iw || !sz_w) throw NullHandle();
    *sz_arg = static_cast<int64_t>(fun.sz_arg());
    *sz_res = static_cast<int64_t>(fun.sz_res());
    *sz_iw = static_cast<int64_t>(fun.sz_iw());
    *sz_w = static_cast<int64_t>(fun.sz_w());
    return 0;
  }, -1);
}

int cs_fn_eval(const cs_fn *f, const double *const *inputs, double *const *outputs) {
  return guard([&] {
    const casadi::Function &fun = deref(f).f;
    casadi_int n_in = fun.n_in(), n_out = fun.n_out();
    if ((n_in > 0 && !inputs) || (n_out > 0 && !outputs)) throw NullHandle();
    std::vector<casadi::DM> args;
    args.reserve(n_in);
    for (casadi_int i = 0; i < n_in; ++i) {
      const casadi::Sparsity &sp = fun.sparsity_in(i);
      casadi_int numel = sp.numel();
      if (numel > 0 && !inputs[i]) throw NullHandle();
      casadi::DM dense = casadi::DM::zeros(sp.size1(), sp.size2());
      if (numel > 0) std::memcpy(dense.ptr(), inputs[i], numel * sizeof(double));
      args.push_back(project(dense, sp));
    }
    std::vector<casadi::DM> res = fun(args);
    for (casadi_int i = 0; i < n_out; ++i) {
      casadi::DM dense = densify(res[i]);
      casadi_int numel = dense.numel();
      if (numel > 0 && !outputs[i]) throw NullHandle();
      if (numel > 0) std::memcpy(outputs[i], dense.ptr(), numel * sizeof(double));
    }
    return 0;
  }, -1);
}

char *cs_fn_codegen(const cs_fn *f, const char *file_name) {
  return guard([&] {
    const casadi::Function &fun = deref(f).f;
    if (!file_name) throw NullHandle();
    casadi::Dict opts;
    opts["with_header"] = false;
    opts["casadi_real"] = "double";
    opts["casadi_int"] = "long long int";
    casadi::CodeGenerator gen(file_name, opts);
    gen.add(fun);
    return copy_string(gen.dump());
  }, static_cast<char *>(nullptr));
}

void cs_string_free(char *s) { std::free(s); }

}  // extern "C"
