// Runner for the plant tests: see runner.h.
#include "runner.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>

namespace simtest {
namespace {
std::vector<std::string>* g_failures = nullptr;
std::vector<std::string>* g_notes = nullptr;
std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}
}  // namespace

std::vector<Test>& registry() {
  static std::vector<Test> r;
  return r;
}
void fail(const char* file, int line, const std::string& msg) {
  std::string s = std::string(file) + ":" + std::to_string(line) + ": " + msg;
  if (g_failures) g_failures->push_back(s);
}
void note(const std::string& msg) {
  if (g_notes) g_notes->push_back(msg);
}
}  // namespace simtest

int main(int argc, char** argv) {
  std::string junit;
  std::vector<std::string> filters;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help")) {
      std::printf("usage: %s [--junit FILE] [--list] [name-substring...]\n", argv[0]);
      return 0;
    } else if (!std::strcmp(argv[i], "--list")) {
      for (auto& t : simtest::registry()) std::printf("%s\n", t.name);
      return 0;
    } else if (!std::strcmp(argv[i], "--junit") && i + 1 < argc) {
      junit = argv[++i];
    } else if (argv[i][0] == '-') {
      std::fprintf(stderr, "%s: unknown option '%s' (try --help)\n", argv[0], argv[i]);
      return 2;
    } else {
      filters.push_back(argv[i]);
    }
  }
  struct Result {
    std::string name;
    double secs;
    std::vector<std::string> failures;
  };
  std::vector<Result> results;
  int failed = 0;
  auto t_all = std::chrono::steady_clock::now();
  for (auto& t : simtest::registry()) {
    if (!filters.empty()) {
      bool match = false;
      for (auto& f : filters) match = match || std::string(t.name).find(f) != std::string::npos;
      if (!match) continue;
    }
    Result r{t.name, 0, {}};
    std::vector<std::string> notes;
    simtest::g_failures = &r.failures;
    simtest::g_notes = &notes;
    auto t0 = std::chrono::steady_clock::now();
    try {
      t.fn();
    } catch (const simtest::Abort&) {
    } catch (const std::exception& e) {
      r.failures.push_back(std::string("unexpected exception: ") + e.what());
    }
    r.secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[%s] %-44s %6.2f s\n", r.failures.empty() ? " OK " : "FAIL", t.name, r.secs);
    for (auto& n : notes) std::printf("       %s\n", n.c_str());
    for (auto& f : r.failures) std::printf("       %s\n", f.c_str());
    std::fflush(stdout);
    if (!r.failures.empty()) ++failed;
    results.push_back(r);
  }
  double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  if (!junit.empty()) {
    std::string suite = junit.substr(junit.rfind('/') + 1);
    if (suite.size() > 4 && suite.compare(suite.size() - 4, 4, ".xml") == 0) suite.resize(suite.size() - 4);
    std::ofstream x(junit);
    x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"" << suite << "\" tests=\""
      << results.size() << "\" failures=\"" << failed << "\" errors=\"0\" time=\"" << total << "\">\n";
    for (auto& r : results) {
      x << "  <testcase classname=\"" << suite << "\" name=\"" << r.name << "\" time=\"" << r.secs << "\">";
      for (auto& f : r.failures) x << "<failure message=\"" << simtest::xml_escape(f) << "\"/>";
      x << "</testcase>\n";
    }
    x << "</testsuite>\n</testsuites>\n";
    if (!x) {
      std::fprintf(stderr, "%s: cannot write %s\n", argv[0], junit.c_str());
      return 2;
    }
  }
  std::printf("sim tests: %zu run, %d failed, %.1f s%s\n", results.size(), failed, total,
              failed ? "  -- FAILED" : "");
  return failed;
}
