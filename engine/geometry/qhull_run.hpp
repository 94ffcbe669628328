// One qhull run (libqhull_r) owned for a scope: its state, its memory and a temporary error file
// that keeps qhull's messages out of stdout and stderr. Used by the convex hulls of meshes
// (engine/geometry/shape.cpp) and the grasp wrench space (engine/grasp/quality.cpp).
#pragma once

#include <cstdio>
#include <memory>
#include <string>

// qhull last in any file that includes this: it defines macros such as True/False.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#include <libqhull_r/qhull_ra.h>
#pragma GCC diagnostic pop

namespace graspd::engine {

/// Owns a qhull run and frees it on scope exit.
class QhullRun {
 public:
  QhullRun() : qh_(std::make_unique<qhT>()), err_(std::tmpfile()) {
    if (err_ == nullptr) err_ = std::fopen("/dev/null", "w+");
    qh_zero(qh_.get(), err_);
  }
  ~QhullRun() {
    qh_freeqhull(qh_.get(), !qh_ALL);
    int cur_long = 0;
    int tot_long = 0;
    qh_memfreeshort(qh_.get(), &cur_long, &tot_long);
    if (err_ != nullptr) std::fclose(err_);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;

  qhT* qh() { return qh_.get(); }
  FILE* err() { return err_; }

  /// The first line qhull wrote to its error file ("" if none).
  std::string first_error_line() {
    if (err_ == nullptr) return {};
    std::fflush(err_);
    std::rewind(err_);
    char line[512] = {};
    std::string out;
    while (std::fgets(line, sizeof line, err_) != nullptr) {
      out = line;
      while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
      if (!out.empty()) break;
    }
    return out;
  }

 private:
  std::unique_ptr<qhT> qh_;
  FILE* err_;  // a temporary file: qhull's messages are kept out of stdout/stderr
};

}  // namespace graspd::engine
