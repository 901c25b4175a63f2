// Minimal test runner for the plant tests (C++): TEST(name) registers a test, CHECK/CHECK_NEAR
// record failures with file:line and the values, REQUIRE stops the test.  main() (runner.cc)
// runs all or those matching argv filters, prints one line per test and a closing summary,
// and writes JUnit XML with --junit FILE.  Exit status = number of failed tests.
#pragma once
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace simtest {
struct Test {
  const char* name;
  std::function<void()> fn;
};
std::vector<Test>& registry();
struct Registrar {
  Registrar(const char* n, std::function<void()> f) { registry().push_back({n, std::move(f)}); }
};
void fail(const char* file, int line, const std::string& msg);
struct Abort {};
// a measured figure worth showing in the log (printed under the test's line)
void note(const std::string& msg);
}  // namespace simtest

#define SIMTEST_CAT2(a, b) a##b
#define SIMTEST_CAT(a, b) SIMTEST_CAT2(a, b)
#define TEST(name)                                                                  \
  static void SIMTEST_CAT(test_, name)();                                           \
  static simtest::Registrar SIMTEST_CAT(reg_, name)(#name, SIMTEST_CAT(test_, name)); \
  static void SIMTEST_CAT(test_, name)()

#define CHECK(cond)                                                   \
  do {                                                                \
    if (!(cond)) simtest::fail(__FILE__, __LINE__, "CHECK(" #cond ")"); \
  } while (0)
#define REQUIRE(cond)                                                   \
  do {                                                                  \
    if (!(cond)) {                                                      \
      simtest::fail(__FILE__, __LINE__, "REQUIRE(" #cond ")");          \
      throw simtest::Abort{};                                           \
    }                                                                   \
  } while (0)
#define CHECK_NEAR(a, b, tol)                                                              \
  do {                                                                                     \
    double va_ = (a), vb_ = (b), vt_ = (tol);                                              \
    if (!(std::fabs(va_ - vb_) <= vt_)) {                                                  \
      std::ostringstream os_;                                                              \
      os_.precision(8);                                                                    \
      os_ << "CHECK_NEAR(" #a ", " #b ", " #tol "): " << va_ << " vs " << vb_ << " (diff " \
          << (va_ - vb_) << ", tol " << vt_ << ")";                                        \
      simtest::fail(__FILE__, __LINE__, os_.str());                                        \
    }                                                                                      \
  } while (0)
// expect a scara::PlantError whose message contains every given substring
#define CHECK_THROWS_WITH(stmt, ...)                                                  \
  do {                                                                                \
    std::string what_;                                                                \
    bool threw_ = false;                                                              \
    try {                                                                             \
      stmt;                                                                           \
    } catch (const scara::PlantError& e_) {                                           \
      threw_ = true;                                                                  \
      what_ = e_.what();                                                              \
    }                                                                                 \
    if (!threw_) simtest::fail(__FILE__, __LINE__, "expected PlantError from: " #stmt); \
    for (const char* sub_ : {__VA_ARGS__})                                            \
      if (threw_ && what_.find(sub_) == std::string::npos)                            \
        simtest::fail(__FILE__, __LINE__,                                             \
                      std::string("message '") + what_ + "' lacks '" + sub_ + "'");   \
    if (threw_) simtest::note("refused: " + what_);                                   \
  } while (0)
