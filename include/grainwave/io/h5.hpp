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
  /// Open an existing file read-only.  Throws std::runtime_error naming the file.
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

  std::vector<double> read_doubles(const std::string& name, std::vector<std::size_t>* shape = nullptr) const;
  std::vector<std::int64_t> read_ints(const std::string& name, std::vector<std::size_t>* shape = nullptr) const;
  double read_scalar(const std::string& name) const;
  std::string read_string_attribute(const std::string& key, const std::string& object = "/") const;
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
