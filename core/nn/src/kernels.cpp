// The numeric kernels of hilorl::nn, compiled once per CPU target: HILORL_TARGET names the
// target's namespace (cmake/hilorl_dispatch.cmake). Everything here but the table is local to
// this object, so the Eigen code instantiated for one target is never shared with another.
// Eigen's GEMM puts its packing blocks on the stack up to this many bytes and mallocs beyond
// it. The 256-wide layers need ~0.5 MB; keeping them on the stack means no allocation per
// product (the ABI asks for none after warm-up). Only these kernels run products.
#define EIGEN_STACK_ALLOCATION_LIMIT (1024 * 1024)
#include "kernels.hpp"

#include <cstring>

namespace hilorl::nn::HILORL_TARGET {

namespace {

template <class M>
void apply_activation(Activation a, M&& y) {
  using S = typename std::decay_t<M>::Scalar;
  if (a == Activation::relu)
    y = y.cwiseMax(S(0));
  else if (a == Activation::tanh)
    y.array() = y.array().tanh();
}
// dz = dy * f'(z), with f' written in terms of the output y = f(z).
template <class D, class Y>
void times_derivative(Activation a, D&& d, const Y& y) {
  using S = typename std::decay_t<D>::Scalar;
  if (a == Activation::relu)
    d.array() = (y.array() > S(0)).select(d.array(), S(0));
  else if (a == Activation::tanh)
    d.array() *= S(1) - y.array().square();
}

// 64 bytes: one AVX-512 register, or 2-4 narrower ones. The same on every target, so the rows
// split into blocks, vectors and a tail at the same places and each row sums its columns in the
// same order (the targets differ by FMA only). 16-vector blocks spill some sums on the
// 16-register targets but stream 1 KB of each column at a time, which measured faster there than
// blocks of 4 or 2.
template <class S>
struct VecOf;
template <>
struct VecOf<float> {
  typedef float type __attribute__((vector_size(64)));
};
template <>
struct VecOf<double> {
  typedef double type __attribute__((vector_size(64)));
};
template <class S>
using Vec = typename VecOf<S>::type;

// Rows [r0, r0 + NV lanes) of y = W x + b over the listed non-zero inputs: NV accumulators that
// stay in registers (the loops unroll fully) while the columns stream past.
template <int NV, class S>
void gemv_rows(const S* w, const S* b, int rows, int r0, const int* nz_index, const S* nz_value, int nz, S* y) {
  using V = Vec<S>;
  constexpr int kLanes = static_cast<int>(sizeof(V) / sizeof(S));
  V acc[NV];
#pragma GCC unroll 16
  for (int i = 0; i < NV; ++i) std::memcpy(&acc[i], b + r0 + i * kLanes, sizeof(V));
  for (int k = 0; k < nz; ++k) {
    const S* c = w + static_cast<size_t>(nz_index[k]) * rows + r0;
    const S v = nz_value[k];
#pragma GCC unroll 16
    for (int i = 0; i < NV; ++i) {
      V col;
      std::memcpy(&col, c + i * kLanes, sizeof(V));
      acc[i] += v * col;
    }
  }
#pragma GCC unroll 16
  for (int i = 0; i < NV; ++i) std::memcpy(y + r0 + i * kLanes, &acc[i], sizeof(V));
}

// y = W x + b for one input vector, W column-major (rows x cols). Acting at batch 1 is bound by
// reading W, so the columns whose input is 0 (about half of them after a ReLU) are skipped.
template <class S>
void sparse_gemv(const S* w, const S* b, int cols, int rows, const S* x, int* nz_index, S* nz_value, S* y) {
  int nz = 0;
  for (int j = 0; j < cols; ++j)
    if (x[j] != S(0)) nz_index[nz] = j, nz_value[nz] = x[j], ++nz;
  constexpr int kLanes = static_cast<int>(sizeof(Vec<S>) / sizeof(S));
  int r0 = 0;
  for (; r0 + 16 * kLanes <= rows; r0 += 16 * kLanes) gemv_rows<16>(w, b, rows, r0, nz_index, nz_value, nz, y);
  for (; r0 + 4 * kLanes <= rows; r0 += 4 * kLanes) gemv_rows<4>(w, b, rows, r0, nz_index, nz_value, nz, y);
  for (; r0 + kLanes <= rows; r0 += kLanes) gemv_rows<1>(w, b, rows, r0, nz_index, nz_value, nz, y);
  // The rows left over (narrow output layers), in local sums: two chains over the columns, so
  // that neither waits on the other's adds nor on stores to y.
  const int n = rows - r0;
  if (n == 0) return;
  S s0[kLanes] = {}, s1[kLanes] = {};
  int k = 0;
  for (; k + 1 < nz; k += 2) {
    const S *c0 = w + static_cast<size_t>(nz_index[k]) * rows + r0, *c1 = w + static_cast<size_t>(nz_index[k + 1]) * rows + r0;
    const S v0 = nz_value[k], v1 = nz_value[k + 1];
    for (int r = 0; r < n; ++r) s0[r] += v0 * c0[r], s1[r] += v1 * c1[r];
  }
  if (k < nz)
    for (int r = 0; r < n; ++r) s0[r] += nz_value[k] * w[static_cast<size_t>(nz_index[k]) * rows + r0 + r];
  for (int r = 0; r < n; ++r) y[r0 + r] = b[r0 + r] + (s0[r] + s1[r]);
}


template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

template <class S>
void forward(const S* w, const S* b, int rows, int cols, const S* x, int batch, Activation act, S* y,
             int* nz_index, S* nz_value) {
  if (batch == 1) {
    sparse_gemv(w, b, cols, rows, x, nz_index, nz_value, y);
    Eigen::Map<Vector<S>> out(y, rows);
    apply_activation(act, out);
    return;
  }
  Eigen::Map<Mat<S>> out(y, rows, batch);
  out.noalias() = Eigen::Map<const Mat<S>>(w, rows, cols) * Eigen::Map<const Mat<S>>(x, cols, batch);
  out.colwise() += Eigen::Map<const Vector<S>>(b, rows);
  apply_activation(act, out);
}

template <class S>
void derivative(Activation act, S* d, const S* y, size_t n) {
  const auto len = static_cast<Eigen::Index>(n);
  Eigen::Map<Vector<S>> dm(d, len);
  times_derivative(act, dm, Eigen::Map<const Vector<S>>(y, len));
}

template <class S>
void backward(const S* w, const S* dz, const S* x, int rows, int cols, int n, S* dw, S* db, S* dx) {
  Eigen::Map<const Mat<S>> d(dz, rows, n), in(x, cols, n), W(w, rows, cols);
  if (dw) {
    Eigen::Map<Mat<S>>(dw, rows, cols).noalias() += d * in.transpose();
    Eigen::Map<Vector<S>>(db, rows) += d.rowwise().sum();
  }
  if (dx) Eigen::Map<Mat<S>>(dx, cols, n).noalias() = W.transpose() * d;
}

template <class S>
using AlignedArray = Eigen::Map<Eigen::Array<S, Eigen::Dynamic, 1>, Eigen::AlignedMax>;

template <class S>
double sum_squares(const S* g, size_t n) {
  Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>, Eigen::AlignedMax> a(g, static_cast<Eigen::Index>(n));
  return a.template cast<double>().square().sum();
}

template <class S>
void adam(S* pp, S* mp, S* vp, const S* gp, size_t count, const AdamStep<S>& k) {
  const auto n = static_cast<Eigen::Index>(count);
  AlignedArray<S> p(pp, n), m(mp, n), v(vp, n);
  Eigen::Map<const Eigen::Array<S, Eigen::Dynamic, 1>, Eigen::AlignedMax> g(gp, n);
  if (k.decay != S(1)) p *= k.decay;
  if (k.gscale != S(1)) {
    m = k.b1 * m + (S(1) - k.b1) * k.gscale * g;
    v = k.b2 * v + (S(1) - k.b2) * (k.gscale * g).square();
  } else {
    m = k.b1 * m + (S(1) - k.b1) * g;
    v = k.b2 * v + (S(1) - k.b2) * g.square();
  }
  p -= k.step * m / (v.sqrt() * k.inv_sqrt_bc2 + k.eps);
}

template <class S>
void polyak(S* target, const S* source, size_t n, S tau) {
  using Arr = Eigen::Array<S, Eigen::Dynamic, 1>;
  Eigen::Map<Arr> t(target, static_cast<Eigen::Index>(n));
  Eigen::Map<const Arr> s(source, static_cast<Eigen::Index>(n));
  t = (S(1) - tau) * t + tau * s;
}

template <class S>
constexpr Ops<S> ops() {
  return {&forward<S>, &derivative<S>, &backward<S>, &sum_squares<S>, &adam<S>, &polyak<S>};
}

}  // namespace

extern const Kernels kernels;
const Kernels kernels = {ops<float>(), ops<double>()};

}  // namespace hilorl::nn::HILORL_TARGET
