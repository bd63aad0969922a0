#pragma once
// Minimal HDF5 reading/writing for grainwave's result files.  Every dataset
// carries a "unit" attribute.  Files are written atomically: H5File::create
// writes to a temporary beside PATH (an io/atomic_file.hpp TemporaryFile, so
// SIGINT/SIGTERM/SIGHUP remove it too) and commit() moves it into place; a
// file never committed is removed by the destructor, so nothing half-written
// remains.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace grainwave {

class TemporaryFile;

class H5File {
 public:
  /// Open for writing (atomic, see above).  Throws std::runtime_error.
  static H5File create(const std::string& path);
  /// Open an existing file read-only.  Throws InputError naming the file.
  static H5File open(const std::string& path);
  H5File(H5File&&) noexcept;
  H5File& operator=(H5File&&) noexcept;
  H5File(const H5File&) = delete;
  ~H5File();

  /// Row-major dataset with the given shape (product == data.size()); groups
  /// in `name` ("a/b/c") are created as needed.
  void write(const std::string& name, std::span<const double> data, const std::vector<std::size_t>& shape,
             const std::string& unit);
  void write(const std::string& name, std::span<const std::int64_t> data, const std::vector<std::size_t>& shape,
             const std::string& unit = "1");
  void write_scalar(const std::string& name, double value, const std::string& unit);
  /// String attribute on the root group (or on an existing object `object`).
  void set_attribute(const std::string& key, const std::string& value, const std::string& object = "/");
  void set_attribute(const std::string& key, double value, const std::string& object = "/");

  // Reading.  Every refusal of what a file holds (a missing dataset or
  // attribute, a wrong rank, shape or type, a number that is not finite)
  // throws InputError naming the file, the dataset or attribute and what is
  // wrong; nothing read is trusted by the callers until it has been checked.

  /// An extent of `expected` that matches any length.
  static constexpr std::size_t any = static_cast<std::size_t>(-1);

  /// The shape of dataset `name` (empty for a scalar); InputError when it is missing.
  std::vector<std::size_t> shape(const std::string& name) const;
  /// InputError unless dataset `name` has exactly the rank and extents `dims`
  /// (an extent `any` matches every length).  Returns the actual shape.
  std::vector<std::size_t> require_shape(const std::string& name, const std::vector<std::size_t>& dims) const;

  std::vector<double> read_doubles(const std::string& name, std::vector<std::size_t>* shape = nullptr) const;
  std::vector<std::int64_t> read_ints(const std::string& name, std::vector<std::size_t>* shape = nullptr) const;
  /// Read with the shape checked (require_shape) and, with `finite`, every value finite.
  std::vector<double> read_doubles(const std::string& name, const std::vector<std::size_t>& expected,
                                   bool finite) const;
  std::vector<std::int64_t> read_ints(const std::string& name, const std::vector<std::size_t>& expected) const;
  /// read_doubles with every value checked finite.
  std::vector<double> read_finite_doubles(const std::string& name, std::vector<std::size_t>* shape = nullptr) const;
  /// A dataset of one value (rank 0, or one element).
  double read_scalar(const std::string& name) const;
  /// read_scalar, checked finite.
  double read_finite_scalar(const std::string& name) const;
  /// A string attribute, fixed or variable length (h5py writes the latter).
  std::string read_string_attribute(const std::string& key, const std::string& object = "/") const;
  /// A numeric attribute of one value.
  double read_double_attribute(const std::string& key, const std::string& object = "/") const;
  std::string unit(const std::string& name) const;
  bool exists(const std::string& name) const;

  /// Close and move the temporary file to its final path (writing mode).
  void commit();
  const std::string& path() const { return path_; }

 private:
  H5File() = default;
  std::int64_t id_ = -1;
  std::string path_;
  std::unique_ptr<TemporaryFile> tmp_;  // writing mode: the file being written
  bool writing_ = false;
};

}  // namespace grainwave
