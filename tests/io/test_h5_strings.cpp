// String attributes are written as variable-length UTF-8 (h5py returns str,
// not bytes), and files written the old way (fixed-length ASCII) still read.
#include <catch2/catch.hpp>

#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "grainwave/io/h5.hpp"
#include "support/python.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("grainwave-h5s-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A file as the writer before variable-length strings made it: a dataset
/// with a fixed-length, NUL-terminated ASCII "unit" and a root attribute.
void write_old_style(const fs::path& file) {
  const hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hsize_t n = 2;
  const double v[2] = {1.5, 2.5};
  const hid_t ds = H5Screate_simple(1, &n, nullptr);
  const hid_t set = H5Dcreate2(f, "x", H5T_NATIVE_DOUBLE, ds, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
  auto fixed = [](hid_t obj, const char* key, const std::string& text) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, text.empty() ? 1 : text.size());
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(obj, key, type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, type, text.c_str());
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
  };
  fixed(set, "unit", "m/s");
  fixed(f, "grainwave_version", "0.9 old");
  H5Dclose(set);
  H5Sclose(ds);
  H5Fclose(f);
}

/// Class, variable length and character set of attribute `key` on `object`.
struct StoredType {
  bool string = false, variable = false, utf8 = false;
};

StoredType stored_type(const fs::path& file, const char* object, const char* key) {
  StoredType t;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t attr = H5Aopen_by_name(f, object, key, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(attr >= 0);
  const hid_t type = H5Aget_type(attr);
  t.string = H5Tget_class(type) == H5T_STRING;
  t.variable = H5Tis_variable_str(type) > 0;
  t.utf8 = H5Tget_cset(type) == H5T_CSET_UTF8;
  H5Tclose(type);
  H5Aclose(attr);
  H5Fclose(f);
  return t;
}

}  // namespace

TEST_CASE("string attributes are variable-length UTF-8; old fixed-length files still read", "[unit][io]") {
  const fs::path dir = scratch("types");
  const fs::path file = dir / "new.h5", old = dir / "old.h5";
  const std::string text = "case = \"ünïcödé µm\"\nline two";
  {
    H5File f = H5File::create(file.string());
    f.write("x", std::vector<double>{1, 2}, {2}, "N");
    f.set_attribute("case", text);
    f.set_attribute("empty", "");
    f.commit();
  }
  for (const auto& [obj, key] : {std::pair{"/", "case"}, {"/", "empty"}, {"x", "unit"}}) {
    const StoredType t = stored_type(file, obj, key);
    CHECK(t.string);
    CHECK(t.variable);
    CHECK(t.utf8);
  }
  const H5File in = H5File::open(file.string());
  CHECK(in.read_string_attribute("case") == text);
  CHECK(in.read_string_attribute("empty").empty());
  CHECK(in.unit("x") == "N");

  write_old_style(old);
  const StoredType t = stored_type(old, "x", "unit");
  CHECK_FALSE(t.variable);
  CHECK_FALSE(t.utf8);
  const H5File o = H5File::open(old.string());
  CHECK(o.unit("x") == "m/s");
  CHECK(o.read_string_attribute("grainwave_version") == "0.9 old");
  CHECK(o.read_doubles("x") == std::vector<double>{1.5, 2.5});
  fs::remove_all(dir);
}

TEST_CASE("h5py returns str for the string attributes", "[unit][io][python]") {
  if (!test::python_module("h5py")) {
    WARN("skipped: python3 with h5py is not available here (python3-h5py)");
    return;
  }
  const fs::path dir = scratch("h5py");
  const fs::path file = dir / "a.h5";
  const std::string text = "ünïcödé, \"quoted\"\nsecond line";
  {
    H5File f = H5File::create(file.string());
    f.write("g/x", std::vector<double>{1, 2, 3}, {3}, "Pa");
    f.set_attribute("case", text);
    f.set_attribute("note", "on a group", "/g");
    f.commit();
  }
  const std::string script = R"(import sys, h5py
expected = sys.argv[2]
with h5py.File(sys.argv[1], "r") as f:
    for value, want in ((f.attrs["case"], expected), (f["g/x"].attrs["unit"], "Pa"), (f["g"].attrs["note"], "on a group")):
        print(type(value).__name__, repr(value))
        if not isinstance(value, str) or value != want:
            sys.exit(1)
)";
  const test::PythonRun r = test::run_python("h5py", dir, "strings", script, {file.string(), text});
  INFO(r.output);
  CHECK(r.ok);
  fs::remove_all(dir);
}
