#pragma once
// numpy views of C++-owned buffers for the bindings.  A view's `base` is the
// Python object that owns the memory (the bound struct, or a capsule holding
// a moved-out buffer), so the buffer lives as long as any view of it.  Views
// of results are read-only: a result changed in place would no longer be the
// one the library computed.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <utility>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/geometry.hpp"

namespace grainwave::python {

namespace py = pybind11;

/// C-order strides of `shape` for elements of type T.
template <class T>
std::vector<py::ssize_t> c_strides(const std::vector<py::ssize_t>& shape) {
  std::vector<py::ssize_t> s(shape.size(), py::ssize_t(sizeof(T)));
  for (std::size_t d = shape.size(); d-- > 1;) s[d - 1] = s[d] * shape[d];
  return s;
}

/// Read-only C-order array of `shape` over `data`, kept alive by `base`.
template <class T>
py::array_t<T> view(const T* data, std::vector<py::ssize_t> shape, py::handle base) {
  py::array_t<T> a(shape, c_strides<T>(shape), data, base);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// A flat buffer (std::vector or HugeVector) as an array of `shape`
/// (default: its length), kept alive by `base`.
template <class V>
py::array_t<typename V::value_type> view(const V& v, py::handle base, std::vector<py::ssize_t> shape = {}) {
  if (shape.empty()) shape = {py::ssize_t(v.size())};
  return view(v.data(), std::move(shape), base);
}

/// Positions or vectors per particle, shape (N, 3), kept alive by `base`.
/// Eigen::Vector3d is three packed doubles, so the vector is an N x 3 block.
inline py::array_t<double> view_vec3(const std::vector<Vec3>& v, py::handle base) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  return view(v.empty() ? nullptr : v.front().data(), {py::ssize_t(v.size()), 3}, base);
}

/// Move `v` to the heap and view it: the array owns it through a capsule.
template <class V>
py::array_t<typename V::value_type> own(V&& v, std::vector<py::ssize_t> shape = {}) {
  using T = std::remove_cvref_t<V>;
  auto* held = new T(std::forward<V>(v));
  py::capsule owner(held, [](void* p) { delete static_cast<T*>(p); });
  if (shape.empty()) shape = {py::ssize_t(held->size())};
  return view(held->data(), std::move(shape), owner);
}

/// K as scipy.sparse.csr_matrix: the row-major copy of K is moved into a
/// capsule and data, indices and indptr view it (scipy keeps int32 indices
/// and does not copy).
inline py::object csr_matrix(const SparseMatrix& K) {
  using RowMajor = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  auto* r = new RowMajor(K);
  r->makeCompressed();
  py::capsule owner(r, [](void* p) { delete static_cast<RowMajor*>(p); });
  const py::ssize_t nnz = r->nonZeros(), rows = r->rows();
  auto data = view(r->valuePtr(), {nnz}, owner);
  auto indices = view(r->innerIndexPtr(), {nnz}, owner);
  auto indptr = view(r->outerIndexPtr(), {rows + 1}, owner);
  return py::module_::import("scipy.sparse")
      .attr("csr_matrix")(py::make_tuple(data, indices, indptr), py::arg("shape") = py::make_tuple(rows, r->cols()),
                          py::arg("copy") = false);
}

}  // namespace grainwave::python
