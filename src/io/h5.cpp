#include "grainwave/io/h5.hpp"

#include "grainwave/io/atomic_file.hpp"
#include "grainwave/util/errors.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <type_traits>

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

// Variable-length UTF-8 (what h5py writes, and reads back as str; a
// fixed-length ASCII string comes back as bytes).  The readers accept both.
void write_string_attribute(hid_t obj, const std::string& key, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, key.c_str()) > 0) H5Adelete(obj, key.c_str());
  hid_t attr = H5Acreate2(obj, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = value.c_str();
  H5Awrite(attr, type, &text);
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

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw InputError("HDF5 file " + path + ": " + what);
}

/// An HDF5 identifier closed when it goes out of scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id& operator=(Id&&) = delete;
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::string text_of(const std::vector<std::size_t>& dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i)
    s += (i ? ", " : "") + (dims[i] == H5File::any ? std::string("any") : std::to_string(dims[i]));
  return s + "]";
}

Id open_dataset(hid_t file, const std::string& path, const std::string& name) {
  if (name.empty() || H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) refuse(path, "no dataset '" + name + "'");
  Id set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) refuse(path, "'" + name + "' is not a dataset");
  return set;
}

/// The extents of a dataset's dataspace (empty for a scalar), with the
/// number of values checked to fit in memory arithmetic.
std::vector<std::size_t> dataset_shape(hid_t set, const std::string& path, const std::string& name) {
  Id space(H5Dget_space(set), H5Sclose);
  if (!space.valid()) refuse(path, "dataset " + name + ": no dataspace");
  const H5S_class_t cls = H5Sget_simple_extent_type(space);
  if (cls == H5S_SCALAR) return {};
  if (cls != H5S_SIMPLE) refuse(path, "dataset " + name + ": holds no values (null dataspace)");
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > H5S_MAX_RANK) refuse(path, "dataset " + name + ": unreadable rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0)
    refuse(path, "dataset " + name + ": unreadable extents");
  constexpr std::size_t kMaxValues = std::size_t(1) << 40;  // 8 TiB of doubles: no real file is larger
  std::size_t count = 1;
  for (hsize_t d : dims) {
    if (d != 0 && count > kMaxValues / d) refuse(path, "dataset " + name + ": extents too large");
    count *= std::size_t(d);
  }
  return std::vector<std::size_t>(dims.begin(), dims.end());
}

void check_shape(const std::string& path, const std::string& name, const std::vector<std::size_t>& actual,
                 const std::vector<std::size_t>& expected) {
  bool ok = actual.size() == expected.size();
  for (std::size_t i = 0; ok && i < actual.size(); ++i) ok = expected[i] == H5File::any || expected[i] == actual[i];
  if (!ok) refuse(path, "dataset " + name + " has shape " + text_of(actual) + ", expected " + text_of(expected));
}

template <class T>
std::vector<T> read_dataset(hid_t file, const std::string& path, const std::string& name,
                            std::vector<std::size_t>* shape, hid_t type) {
  Id set = open_dataset(file, path, name);
  Id stored(H5Dget_type(set), H5Tclose);
  const H5T_class_t cls = stored.valid() ? H5Tget_class(stored) : H5T_NO_CLASS;
  const bool integral = std::is_integral_v<T>;
  if (cls != H5T_INTEGER && (integral || cls != H5T_FLOAT))
    refuse(path, "dataset " + name + " does not hold " + (integral ? "integers" : "numbers"));
  const std::vector<std::size_t> dims = dataset_shape(set, path, name);
  std::size_t count = 1;
  for (auto d : dims) count *= d;
  std::vector<T> out(count);
  if (count && H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    refuse(path, "cannot read dataset " + name);
  if (shape) *shape = dims;
  return out;
}

/// The position of flat index `i` in a row-major array of extents `dims`: "[r, c]".
std::string position_of(std::size_t i, const std::vector<std::size_t>& dims) {
  std::vector<std::size_t> at(dims.size());
  for (std::size_t d = dims.size(); d-- > 0;) {
    at[d] = dims[d] ? i % dims[d] : 0;
    i = dims[d] ? i / dims[d] : 0;
  }
  return text_of(at);
}

void check_finite(const std::string& path, const std::string& name, const std::vector<double>& v,
                  const std::vector<std::size_t>& dims) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      refuse(path, "dataset " + name + ": value " + position_of(i, dims) + " is not finite (" + std::to_string(v[i]) + ")");
}

hid_t open_object(hid_t file, const std::string& object) {
  return H5Oopen(file, object.c_str(), H5P_DEFAULT);
}

}  // namespace

namespace {
/// Once, before any other HDF5 call: errors are reported by exceptions, not
/// printed; and no atexit clean-up, which in HDF5 1.10 crashes (SIGSEGV) on
/// a file whose close failed (a full disk).  Every file is closed by
/// H5File, so the clean-up has nothing to flush.  The thread-safe HDF5
/// keeps the error printing per thread: switched off in every thread that
/// opens a file (the realisations of an ensemble run on several).
void initialise_hdf5() {
  static const bool once = [] {
    H5dont_atexit();
    return true;
  }();
  thread_local const bool this_thread = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
  (void)this_thread;
}
}  // namespace

namespace {
/// File access without HDF5's file locks (flock).  grainwave's files are
/// written under a temporary name and renamed when complete (atomic_file),
/// so no reader sees a file being written and the locks protect nothing;
/// but a lock outlives its writer's close while a forked child (a figure's
/// program, started by another thread) still holds a copy of the
/// descriptor, and reading the renamed file back then failed ("not a
/// readable HDF5 file") in ensembles run side by side.
hid_t unlocked_access() {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl >= 0) H5Pset_file_locking(fapl, false, true);
  return fapl;
}

struct PropertyList {
  hid_t id;
  ~PropertyList() {
    if (id >= 0) H5Pclose(id);
  }
};
}  // namespace

H5File H5File::create(const std::string& path) {
  initialise_hdf5();
  H5File f;
  f.path_ = path;
  f.tmp_ = std::make_unique<TemporaryFile>(path);
  const PropertyList fapl{unlocked_access()};
  f.id_ = H5Fcreate(f.tmp_->path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id >= 0 ? fapl.id : H5P_DEFAULT);
  if (f.id_ < 0) fail(path, "cannot create (is the directory there and writable?)");
  f.writing_ = true;
  return f;
}

H5File H5File::open(const std::string& path) {
  initialise_hdf5();
  if (!std::filesystem::exists(path)) refuse(path, "does not exist");
  H5File f;
  f.path_ = path;
  const PropertyList fapl{unlocked_access()};
  f.id_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.id >= 0 ? fapl.id : H5P_DEFAULT);
  if (f.id_ < 0) refuse(path, "not a readable HDF5 file");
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

std::vector<std::size_t> H5File::shape(const std::string& name) const {
  Id set = open_dataset(hid_t(id_), path_, name);
  return dataset_shape(set, path_, name);
}

std::vector<std::size_t> H5File::require_shape(const std::string& name, const std::vector<std::size_t>& dims) const {
  std::vector<std::size_t> actual = shape(name);
  check_shape(path_, name, actual, dims);
  return actual;
}

std::vector<double> H5File::read_doubles(const std::string& name, std::vector<std::size_t>* shape) const {
  return read_dataset<double>(hid_t(id_), path_, name, shape, H5T_NATIVE_DOUBLE);
}

std::vector<std::int64_t> H5File::read_ints(const std::string& name, std::vector<std::size_t>* shape) const {
  return read_dataset<std::int64_t>(hid_t(id_), path_, name, shape, H5T_NATIVE_INT64);
}

std::vector<double> H5File::read_doubles(const std::string& name, const std::vector<std::size_t>& expected,
                                         bool finite) const {
  const std::vector<std::size_t> dims = require_shape(name, expected);
  std::vector<double> v = read_doubles(name);
  if (finite) check_finite(path_, name, v, dims);
  return v;
}

std::vector<std::int64_t> H5File::read_ints(const std::string& name, const std::vector<std::size_t>& expected) const {
  require_shape(name, expected);
  return read_ints(name);
}

std::vector<double> H5File::read_finite_doubles(const std::string& name, std::vector<std::size_t>* shape) const {
  std::vector<std::size_t> dims;
  std::vector<double> v = read_doubles(name, &dims);
  check_finite(path_, name, v, dims);
  if (shape) *shape = dims;
  return v;
}

double H5File::read_scalar(const std::string& name) const {
  auto v = read_doubles(name);
  if (v.size() != 1) refuse(path_, "dataset " + name + " is not a scalar");
  return v[0];
}

double H5File::read_finite_scalar(const std::string& name) const {
  const double v = read_scalar(name);
  if (!std::isfinite(v)) refuse(path_, "dataset " + name + " is not finite");
  return v;
}

namespace {

/// An attribute opened for reading, with its type and dataspace; refuses
/// (naming the file) when it is missing or cannot be opened.
struct OpenAttribute {
  std::string what;
  Id attr, type, space;
};

OpenAttribute open_attribute(hid_t file, const std::string& path, const std::string& key, const std::string& object) {
  Id obj(open_object(file, object), H5Oclose);
  if (!obj.valid() || H5Aexists(obj, key.c_str()) <= 0) refuse(path, "no attribute '" + key + "' on " + object);
  Id attr(H5Aopen(obj, key.c_str(), H5P_DEFAULT), H5Aclose);
  Id type(H5Aget_type(attr), H5Tclose);
  Id space(H5Aget_space(attr), H5Sclose);
  OpenAttribute a{"attribute '" + key + "' on " + object, std::move(attr), std::move(type), std::move(space)};
  if (!a.attr.valid() || !a.type.valid() || !a.space.valid()) refuse(path, "cannot open " + a.what);
  return a;
}

}  // namespace

std::string H5File::read_string_attribute(const std::string& key, const std::string& object) const {
  OpenAttribute a = open_attribute(hid_t(id_), path_, key, object);
  const std::string& what = a.what;
  const Id &attr = a.attr, &type = a.type, &space = a.space;
  if (H5Tget_class(type) != H5T_STRING) refuse(path_, what + " is not a string");
  if (H5Sget_simple_extent_npoints(space) != 1) refuse(path_, what + " does not hold exactly one string");
  Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_cset(mem, H5Tget_cset(type));  // the library does not convert between ASCII and UTF-8
  if (H5Tis_variable_str(type) > 0) {
    // Variable length (h5py's default): the library allocates the string.
    H5Tset_size(mem, H5T_VARIABLE);
    char* text = nullptr;
    if (H5Aread(attr, mem, &text) < 0) refuse(path_, "cannot read " + what);
    std::string out = text ? text : "";
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &text);
    return out;
  }
  const std::size_t size = H5Tget_size(type);
  if (size == 0 || size > (std::size_t(1) << 30)) refuse(path_, what + ": unreasonable length");
  H5Tset_size(mem, size + 1);
  H5Tset_strpad(mem, H5T_STR_NULLTERM);
  std::vector<char> buf(size + 1, '\0');
  if (H5Aread(attr, mem, buf.data()) < 0) refuse(path_, "cannot read " + what);
  return std::string(buf.data());
}

double H5File::read_double_attribute(const std::string& key, const std::string& object) const {
  OpenAttribute a = open_attribute(hid_t(id_), path_, key, object);
  const std::string& what = a.what;
  const Id &attr = a.attr, &type = a.type, &space = a.space;
  const H5T_class_t cls = H5Tget_class(type);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) refuse(path_, what + " is not a number");
  if (H5Sget_simple_extent_npoints(space) != 1) refuse(path_, what + " does not hold exactly one number");
  double v = 0.0;
  if (H5Aread(attr, H5T_NATIVE_DOUBLE, &v) < 0) refuse(path_, "cannot read " + what);
  return v;
}

std::string H5File::unit(const std::string& name) const { return read_string_attribute("unit", name); }

bool H5File::exists(const std::string& name) const { return H5Lexists(hid_t(id_), name.c_str(), H5P_DEFAULT) > 0; }

void H5File::commit() {
  if (!writing_) fail(path_, "commit() on a file opened for reading");
  // HDF5 defers writes to its cache: a full disk or a file-size limit shows
  // at the flush or the close, never later.  Either failing leaves the
  // temporary unrenamed (the destructor removes it).
  const bool flushed = H5Fflush(hid_t(id_), H5F_SCOPE_GLOBAL) >= 0;
  const bool closed = H5Fclose(hid_t(id_)) >= 0;
  id_ = -1;
  if (!flushed || !closed)
    fail(path_, "cannot write the file (is the disk full, or a file-size limit reached?); nothing was written");
  writing_ = false;
  tmp_->commit();
  tmp_.reset();
}

}  // namespace grainwave
