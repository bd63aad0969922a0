#include "grainwave/io/h5.hpp"

#include "grainwave/io/atomic_file.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace grainwave {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("HDF5 file " + path + ": " + what);
}

// Create the groups of "a/b/name" below the root; returns the dataset's leaf name.
void make_parents(hid_t file, const std::string& name) {
  std::size_t pos = 0;
  while ((pos = name.find('/', pos + 1)) != std::string::npos) {
    const std::string group = name.substr(0, pos);
    if (group.empty()) continue;
    if (H5Lexists(file, group.c_str(), H5P_DEFAULT) > 0) continue;
    hid_t g = H5Gcreate2(file, group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g >= 0) H5Gclose(g);
  }
}

void write_string_attribute(hid_t obj, const std::string& key, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, key.c_str()) > 0) H5Adelete(obj, key.c_str());
  hid_t attr = H5Acreate2(obj, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, type, value.c_str());
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

template <class T>
void write_dataset(hid_t file, const std::string& path, const std::string& name, std::span<const T> data,
                   const std::vector<std::size_t>& shape, const std::string& unit, hid_t type) {
  std::size_t count = 1;
  for (auto s : shape) count *= s;
  if (count != data.size())
    fail(path, "dataset " + name + ": shape holds " + std::to_string(count) + " values, data has " +
                   std::to_string(data.size()));
  make_parents(file, name);
  std::vector<hsize_t> dims(shape.begin(), shape.end());
  hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  hid_t set = H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set < 0) {
    H5Sclose(space);
    fail(path, "cannot create dataset " + name);
  }
  if (!data.empty() && H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0) {
    H5Dclose(set);
    H5Sclose(space);
    fail(path, "cannot write dataset " + name);
  }
  write_string_attribute(set, "unit", unit);
  H5Dclose(set);
  H5Sclose(space);
}

template <class T>
std::vector<T> read_dataset(hid_t file, const std::string& path, const std::string& name,
                            std::vector<std::size_t>* shape, hid_t type) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) fail(path, "no dataset '" + name + "'");
  hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  std::size_t count = 1;
  for (auto d : dims) count *= d;
  std::vector<T> out(count);
  if (count && H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    H5Sclose(space);
    H5Dclose(set);
    fail(path, "cannot read dataset " + name);
  }
  if (shape) shape->assign(dims.begin(), dims.end());
  H5Sclose(space);
  H5Dclose(set);
  return out;
}

hid_t open_object(hid_t file, const std::string& object) {
  return H5Oopen(file, object.c_str(), H5P_DEFAULT);
}

}  // namespace

H5File H5File::create(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions
  H5File f;
  f.path_ = path;
  f.tmp_ = std::make_unique<TemporaryFile>(path);
  f.id_ = H5Fcreate(f.tmp_->path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f.id_ < 0) fail(path, "cannot create (is the directory there and writable?)");
  f.writing_ = true;
  return f;
}

H5File H5File::open(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(path)) fail(path, "does not exist");
  H5File f;
  f.path_ = path;
  f.id_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f.id_ < 0) fail(path, "not a readable HDF5 file");
  return f;
}

H5File::H5File(H5File&& o) noexcept { *this = std::move(o); }

H5File& H5File::operator=(H5File&& o) noexcept {
  std::swap(id_, o.id_);
  std::swap(path_, o.path_);
  std::swap(tmp_, o.tmp_);
  std::swap(writing_, o.writing_);
  return *this;
}

H5File::~H5File() {
  if (id_ >= 0) H5Fclose(hid_t(id_));
  tmp_.reset();  // never committed: removes the temporary file
}

void H5File::write(const std::string& name, std::span<const double> data, const std::vector<std::size_t>& shape,
                   const std::string& unit) {
  write_dataset(hid_t(id_), path_, name, data, shape, unit, H5T_NATIVE_DOUBLE);
}

void H5File::write(const std::string& name, std::span<const std::int64_t> data,
                   const std::vector<std::size_t>& shape, const std::string& unit) {
  write_dataset(hid_t(id_), path_, name, data, shape, unit, H5T_NATIVE_INT64);
}

void H5File::write_scalar(const std::string& name, double value, const std::string& unit) {
  write_dataset(hid_t(id_), path_, name, std::span<const double>(&value, 1), {}, unit, H5T_NATIVE_DOUBLE);
}

void H5File::set_attribute(const std::string& key, const std::string& value, const std::string& object) {
  hid_t obj = open_object(hid_t(id_), object);
  if (obj < 0) fail(path_, "no object '" + object + "' for attribute " + key);
  write_string_attribute(obj, key, value);
  H5Oclose(obj);
}

void H5File::set_attribute(const std::string& key, double value, const std::string& object) {
  hid_t obj = open_object(hid_t(id_), object);
  if (obj < 0) fail(path_, "no object '" + object + "' for attribute " + key);
  hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, key.c_str()) > 0) H5Adelete(obj, key.c_str());
  hid_t attr = H5Acreate2(obj, key.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
  H5Aclose(attr);
  H5Sclose(space);
  H5Oclose(obj);
}

std::vector<double> H5File::read_doubles(const std::string& name, std::vector<std::size_t>* shape) const {
  return read_dataset<double>(hid_t(id_), path_, name, shape, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> H5File::read_ints(const std::string& name, std::vector<std::size_t>* shape) const {
  return read_dataset<std::int64_t>(hid_t(id_), path_, name, shape, H5T_NATIVE_INT64);
}

double H5File::read_scalar(const std::string& name) const {
  auto v = read_doubles(name);
  if (v.size() != 1) fail(path_, "dataset " + name + " is not a scalar");
  return v[0];
}

std::string H5File::read_string_attribute(const std::string& key, const std::string& object) const {
  hid_t obj = open_object(hid_t(id_), object);
  if (obj < 0 || H5Aexists(obj, key.c_str()) <= 0) {
    if (obj >= 0) H5Oclose(obj);
    fail(path_, "no attribute '" + key + "' on " + object);
  }
  hid_t attr = H5Aopen(obj, key.c_str(), H5P_DEFAULT);
  hid_t type = H5Aget_type(attr);
  std::string out(H5Tget_size(type), '\0');
  hid_t mem = H5Tcopy(H5T_C_S1);
  H5Tset_size(mem, out.size() + 1);
  std::vector<char> buf(out.size() + 1, '\0');
  H5Aread(attr, mem, buf.data());
  H5Tclose(mem);
  H5Tclose(type);
  H5Aclose(attr);
  H5Oclose(obj);
  return std::string(buf.data());
}

double H5File::read_double_attribute(const std::string& key, const std::string& object) const {
  hid_t obj = open_object(hid_t(id_), object);
  if (obj < 0 || H5Aexists(obj, key.c_str()) <= 0) {
    if (obj >= 0) H5Oclose(obj);
    fail(path_, "no attribute '" + key + "' on " + object);
  }
  hid_t attr = H5Aopen(obj, key.c_str(), H5P_DEFAULT);
  double v = 0.0;
  H5Aread(attr, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(attr);
  H5Oclose(obj);
  return v;
}

std::string H5File::unit(const std::string& name) const { return read_string_attribute("unit", name); }

bool H5File::exists(const std::string& name) const { return H5Lexists(hid_t(id_), name.c_str(), H5P_DEFAULT) > 0; }

void H5File::commit() {
  if (!writing_) fail(path_, "commit() on a file opened for reading");
  H5Fclose(hid_t(id_));
  id_ = -1;
  writing_ = false;
  tmp_->commit();
  tmp_.reset();
}

}  // namespace grainwave
