// The files for viewers and Python read back in the readers this machine
// has (each part skips, saying so, when its reader is missing): the mode
// .vtu, .pvd and legacy .vtk in VTK 9 (one cell per particle) and meshio;
// contacts.vtp; K and M from modes.h5 (CSR) and the .mtx files in scipy,
// whose 20 lowest generalised eigenvalues are modes.h5's frequencies.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grainwave/io/h5.hpp"
#include "support/python.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// The scratch folder of modes_run, removed when the test program exits.
fs::path g_scratch;

/// `grainwave modes` on a 4 x 4 x 4 crystal: full spectrum, the lowest modes, VTK of two, the matrices.
fs::path modes_run() {
  static const fs::path out = [] {
    const fs::path d = fs::temp_directory_path() / ("grainwave-viewers-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    g_scratch = d;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(g_scratch, ec);
    });
    std::ofstream(d / "case.toml") << "[packing]\nnz = 4\nseed = 1\nradius_spread_m = 2e-5\n"
                                      "[modes]\nspectrum = \"full\"\nnev = 8\nlowest = true\n"
                                      "vtk_modes = [0, 3]\nwrite_matrices = true\n";
    const ProgramResult r =
        run_program({GRAINWAVE_CLI, "modes", (d / "case.toml").string(), "-o", (d / "out").string(), "-q"}, {},
                    d / "log");
    REQUIRE(r.ok());
    return d / "out";
  }();
  return out;
}

}  // namespace

TEST_CASE("mode files: .vtu and .vtk show one cell per particle in VTK 9, the .pvd animates", "[io][python]") {
  const fs::path out = modes_run();
  const std::size_t n = H5File::open((out / "packing.h5").string()).require_shape("packing/radius", {H5File::any})[0];
  bool any = false;
  if (test::python_module("vtk")) {
    any = true;
    const std::string script = R"(import sys, os, math, vtk
d, n = sys.argv[1], int(sys.argv[2])
def vtu(path):
    r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(path); r.Update(); return r.GetOutput()
for m in (0, 3):
    g = vtu(os.path.join(d, "mode-%d.vtu" % m))
    print("mode", m, g.GetNumberOfPoints(), g.GetNumberOfCells(), g.GetCellType(0))
    assert g.GetNumberOfPoints() == n and g.GetNumberOfCells() == n and g.GetCellType(0) == vtk.VTK_VERTEX
    assert g.GetPointData().GetArray("displacement").GetNumberOfTuples() == n
    legacy = vtk.vtkPolyDataReader(); legacy.SetFileName(os.path.join(d, "mode-%d.vtk" % m)); legacy.Update()
    assert legacy.GetOutput().GetNumberOfCells() == n, legacy.GetOutput().GetNumberOfCells()
# the series: 16 frames, times increasing, frame 4 (a quarter period) displaced by the largest amount
import xml.etree.ElementTree as ET
sets = ET.parse(os.path.join(d, "mode-0.pvd")).getroot().findall("./Collection/DataSet")
assert len(sets) == 16, len(sets)
times = [float(s.get("timestep")) for s in sets]
assert all(b > a for a, b in zip(times, times[1:]))
frames = [vtu(os.path.join(d, s.get("file"))) for s in sets]
amp = [max(math.sqrt(sum(c * c for c in f.GetPointData().GetArray("displacement").GetTuple3(i))) for i in range(n)) for f in frames]
print("amplitudes", amp)
assert amp[0] == 0 and abs(amp[4] - max(amp)) <= 1e-12 * max(amp) and max(amp) > 0
shape = vtu(os.path.join(d, "mode-0.vtu"))
p0, p4 = shape.GetPoints(), frames[4].GetPoints()
moved = max(math.dist(p0.GetPoint(i), p4.GetPoint(i)) for i in range(n))
assert abs(moved - amp[4]) <= 1e-9 * amp[4], (moved, amp[4])
)";
    const test::PythonRun r = test::run_python("vtk", out, "check_vtk", script, {out.string(), std::to_string(n)});
    INFO(r.output);
    CHECK(r.ok);
  }
  if (test::python_module("meshio")) {
    any = true;
    const std::string script = R"(import sys, os, meshio
d, n = sys.argv[1], int(sys.argv[2])
for name in ("mode-0.vtu", "mode-3.vtu", os.path.join("mode-0", "frame-05.vtu")):
    m = meshio.read(os.path.join(d, name))
    print(name, m.points.shape, m.cells[0].type, len(m.cells[0].data), sorted(m.point_data))
    assert m.points.shape == (n, 3) and m.cells[0].type == "vertex" and len(m.cells[0].data) == n
    assert m.point_data["displacement"].shape == (n, 3)
)";
    const test::PythonRun r = test::run_python("meshio", out, "check_meshio", script, {out.string(), std::to_string(n)});
    INFO(r.output);
    CHECK(r.ok);
  }
  if (!any) WARN("skipped: neither VTK (python3-vtk9) nor meshio (python3-meshio) is available here");
}

TEST_CASE("contacts.vtp and packing.h5 /contacts/network read in VTK and h5py", "[io][python]") {
  const fs::path out = modes_run();
  const H5File f = H5File::open((out / "packing.h5").string());
  const std::size_t c = f.require_shape("contacts/network/pairs", {H5File::any, 2})[0];
  CHECK(c > 0);
  CHECK(f.unit("contacts/network/normal_force") == "N");
  CHECK(f.unit("contacts/network/overlap") == "m");
  if (!test::python_module("vtk") || !test::python_module("h5py")) {
    WARN("skipped: VTK (python3-vtk9) or h5py (python3-h5py) is not available here");
    return;
  }
  const std::string script = R"(import sys, os, vtk, h5py, numpy as np
d = sys.argv[1]
r = vtk.vtkXMLPolyDataReader(); r.SetFileName(os.path.join(d, "contacts.vtp")); r.Update()
g = r.GetOutput()
with h5py.File(os.path.join(d, "packing.h5"), "r") as f:
    net = f["contacts/network"]
    fn, pairs, branch = net["normal_force"][:], net["pairs"][:], net["branch"][:]
    assert isinstance(net["normal_force"].attrs["unit"], str)
print(g.GetNumberOfLines(), len(fn))
assert g.GetNumberOfLines() == len(fn)
vfn = np.array([g.GetCellData().GetArray("normal_force").GetValue(k) for k in range(len(fn))])
assert np.array_equal(vfn, fn) or np.max(np.abs(vfn - fn)) <= 1e-11 * np.max(fn)
# every line joins the two particle centres of its contact (or the periodic image of j)
for k in range(g.GetNumberOfLines()):
    ids = vtk.vtkIdList(); g.GetCellPoints(k, ids)
    a, b = np.array(g.GetPoint(ids.GetId(0))), np.array(g.GetPoint(ids.GetId(1)))
    assert ids.GetId(0) == pairs[k][0] and np.allclose(b - a, branch[k], rtol=0, atol=1e-11)
)";
  const test::PythonRun r = test::run_python("vtk", out, "check_contacts", script, {out.string()});
  INFO(r.output);
  CHECK(r.ok);
}

TEST_CASE("K and M from modes.h5 and the .mtx files give modes.h5's 20 lowest frequencies in scipy", "[io][python]") {
  const fs::path out = modes_run();
  if (!test::python_module("scipy") || !test::python_module("h5py")) {
    WARN("skipped: scipy (python3-scipy) or h5py (python3-h5py) is not available here");
    return;
  }
  const std::string script = R"(import sys, os, numpy as np, h5py, scipy.sparse as sp, scipy.io, scipy.linalg
d = sys.argv[1]
with h5py.File(os.path.join(d, "modes.h5"), "r") as f:
    def csr(g):
        return sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]), shape=tuple(g["shape"][:]))
    K, M = csr(f["matrices/K"]), csr(f["matrices/M"])
    units = f["matrices/K/data"].attrs["unit"], f["matrices/M/data"].attrs["unit"]
    reference = np.sort(f["full/frequency"][:])
    ndof = len(f["dofs/particle"][:])
print("units", units, "dofs", ndof, "nnz", K.nnz)
assert units == ("N/m", "kg") and K.shape == (ndof, ndof) and M.shape == (ndof, ndof)
Kx, Mx = scipy.io.mmread(os.path.join(d, "K.mtx")).tocsr(), scipy.io.mmread(os.path.join(d, "M.mtx")).tocsr()
assert (K != Kx).nnz == 0 and (M != Mx).nnz == 0, "the .mtx files differ from the CSR groups"
assert (K != K.T).nnz == 0
w2 = scipy.linalg.eigh(K.toarray(), M.toarray(), eigvals_only=True)
f = np.sqrt(w2[:20]) / (2 * np.pi)
rel = np.max(np.abs(f - reference[:20]) / reference[:20])
print("lowest", f[:4], reference[:4], "largest relative difference", rel)
assert w2[0] > 0 and rel <= 1e-10
)";
  const test::PythonRun r = test::run_python("scipy", out, "check_matrices", script, {out.string()});
  INFO(r.output);
  CHECK(r.ok);
}
