// Resident memory and its peak per stage (util/memory.hpp): the peak follows
// what a stage touches, and a reset forgets what an earlier stage held.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "grainwave/util/memory.hpp"

using namespace grainwave;

TEST_CASE("peak resident memory: a stage's peak counts the pages it touched, a reset forgets them", "[unit]") {
  constexpr std::size_t mib = std::size_t(1) << 20;
  const std::size_t base = resident_bytes();
  REQUIRE(base > 0);  // /proc/self/status is readable
  const bool resettable = reset_peak_resident();
  if (!resettable) WARN("the kernel refuses /proc/self/clear_refs: the peak is the process's since its start");
  {
    const std::size_t bytes = 256 * mib;
    std::unique_ptr<char[]> block(new char[bytes]);
    std::memset(block.get(), 1, bytes);  // every page touched
    CHECK(peak_resident_bytes() >= base + 200 * mib);
    CHECK(resident_bytes() >= base + 200 * mib);
    CHECK(block[bytes / 2] == 1);
  }
  // The block is gone; the next stage's peak no longer holds it.
  if (resettable) {
    REQUIRE(reset_peak_resident());
    CHECK(peak_resident_bytes() < base + 100 * mib);
  }
  CHECK(peak_resident_bytes() >= resident_bytes());
}

TEST_CASE("huge pages for malloc: the tunable is added once, and never over the user's own", "[unit]") {
  CHECK(tunables_with_huge_pages(nullptr) == "glibc.malloc.hugetlb=1");
  CHECK(tunables_with_huge_pages("") == "glibc.malloc.hugetlb=1");
  CHECK(tunables_with_huge_pages("glibc.malloc.check=3") == "glibc.malloc.check=3:glibc.malloc.hugetlb=1");
  CHECK(tunables_with_huge_pages("glibc.malloc.hugetlb=1").empty());
  CHECK(tunables_with_huge_pages("glibc.malloc.hugetlb=0").empty());  // the user's choice stands
  CHECK(tunables_with_huge_pages("glibc.malloc.check=3:glibc.malloc.hugetlb=2").empty());
  // A name that only starts like it is another tunable.
  CHECK(tunables_with_huge_pages("glibc.malloc.hugetlbx=1") == "glibc.malloc.hugetlbx=1:glibc.malloc.hugetlb=1");
  // What this process's malloc was told (GLIBC_TUNABLES as it stands).
  const char* given = std::getenv("GLIBC_TUNABLES");
  const std::string saved = given ? given : "";
  ::setenv("GLIBC_TUNABLES", "glibc.malloc.check=3:glibc.malloc.hugetlb=1", 1);
  CHECK(malloc_huge_pages());
  ::setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=10", 1);
  CHECK_FALSE(malloc_huge_pages());
  ::setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=0:x=1", 1);
  CHECK_FALSE(malloc_huge_pages());
  ::unsetenv("GLIBC_TUNABLES");
  CHECK_FALSE(malloc_huge_pages());
  if (given) ::setenv("GLIBC_TUNABLES", saved.c_str(), 1);
}
