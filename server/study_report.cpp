// `graspd study report DIR`: the figures of a study as SVG (drawn here, at report time, so the
// report needs no script and opens offline), PNG copies through rsvg-convert, and one HTML page
// that holds them all inline with the study file and graspd's version.
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "engine/study/study.hpp"
#include "server/study.hpp"

extern char** environ;

#ifndef GRASPD_STUDY_VERSION
#define GRASPD_STUDY_VERSION "unknown"
#endif

namespace graspd::server {
namespace {

namespace fs = std::filesystem;
namespace st = graspd::engine::study;
using nlohmann::json;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string num(double v, int digits = 3) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

/// A colour of the viridis map at share u in [0, 1].
std::string viridis(double u) {
  static const double stops[][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  u = std::clamp(u, 0.0, 1.0) * 4;
  const int i = std::min(3, static_cast<int>(u));
  const double f = u - i;
  char b[16];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", static_cast<int>(stops[i][0] + f * (stops[i + 1][0] - stops[i][0])),
                static_cast<int>(stops[i][1] + f * (stops[i + 1][1] - stops[i][1])),
                static_cast<int>(stops[i][2] + f * (stops[i + 1][2] - stops[i][2])));
  return b;
}

/// A small SVG writer: the figure's elements, then the document around them.
struct Svg {
  double width, height;
  std::ostringstream body;
  void rect(double x, double y, double w, double h, const std::string& fill, const std::string& title = "") {
    body << "<rect x=\"" << num(x, 6) << "\" y=\"" << num(y, 6) << "\" width=\"" << num(w, 6) << "\" height=\""
         << num(h, 6) << "\" fill=\"" << fill << "\"";
    if (title.empty()) body << "/>";
    else body << "><title>" << esc(title) << "</title></rect>";
  }
  void text(double x, double y, const std::string& t, const std::string& anchor = "middle", int size = 11,
            const std::string& fill = "#222", double rotate = 0) {
    body << "<text x=\"" << num(x, 6) << "\" y=\"" << num(y, 6) << "\" font-size=\"" << size << "\" text-anchor=\""
         << anchor << "\" fill=\"" << fill << "\" font-family=\"sans-serif\"";
    if (rotate != 0) body << " transform=\"rotate(" << rotate << ' ' << num(x, 6) << ' ' << num(y, 6) << ")\"";
    body << ">" << esc(t) << "</text>";
  }
  void line(double x1, double y1, double x2, double y2, const std::string& stroke = "#444", double w = 1) {
    body << "<line x1=\"" << num(x1, 6) << "\" y1=\"" << num(y1, 6) << "\" x2=\"" << num(x2, 6) << "\" y2=\""
         << num(y2, 6) << "\" stroke=\"" << stroke << "\" stroke-width=\"" << w << "\"/>";
  }
  void path(const std::string& d, const std::string& stroke, double w = 1.2) {
    body << "<path d=\"" << d << "\" fill=\"none\" stroke=\"" << stroke << "\" stroke-width=\"" << w << "\"/>";
  }
  std::string str() const {
    std::ostringstream o;
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(width, 6) << "\" height=\"" << num(height, 6)
      << "\" viewBox=\"0 0 " << num(width, 6) << ' ' << num(height, 6) << "\">"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>" << body.str() << "</svg>\n";
    return o.str();
  }
};

std::string value_of(const st::RunResult& r, const std::string& key) {
  if (key == "object") return r.spec.object;
  if (key == "hand") return r.spec.hand;
  if (key == "seed") return std::to_string(r.spec.seed);
  for (const auto& [k, v] : r.spec.varied)
    if (k == key) return v;
  return "";
}

/// Values of `key` over the results, ordered as numbers when they all are, else as first seen.
std::vector<std::string> levels(const std::vector<st::RunResult>& results, const std::string& key) {
  std::vector<std::string> out;
  for (const auto& r : results)
    if (const std::string v = value_of(r, key); std::find(out.begin(), out.end(), v) == out.end()) out.push_back(v);
  const bool numeric = std::all_of(out.begin(), out.end(), [](const std::string& s) {
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    return !s.empty() && end && *end == 0;
  });
  if (numeric) std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return std::stod(a) < std::stod(b); });
  return out;
}

struct Layout {
  std::string x, y, row, col;  ///< heat map axes and the facets' row and column keys ("" : none)
};

/// The heat maps' layout: from the study's figures.heatmap, else the first two grid axes, the
/// objects as rows and the third axis as columns.
Layout layout_of(const json& figures, const std::vector<std::string>& varied) {
  Layout l;
  l.x = varied.size() > 0 ? varied[0] : "seed";
  l.y = varied.size() > 1 ? varied[1] : "object";
  l.row = "object";
  l.col = varied.size() > 2 ? varied[2] : "";
  if (figures.contains("heatmap")) {
    const json& h = figures.at("heatmap");
    l.x = h.value("x", l.x);
    l.y = h.value("y", l.y);
    l.row = h.value("rows", l.row);
    l.col = h.value("columns", l.col);
  }
  return l;
}

/// Success rate over x and y, one panel per (row, column) facet, with a colour bar.
std::string heatmap_svg(const std::vector<st::RunResult>& results, const Layout& l, int& cells) {
  const auto xs = levels(results, l.x), ys = levels(results, l.y);
  const auto rows = l.row.empty() ? std::vector<std::string>{""} : levels(results, l.row);
  const auto cols = l.col.empty() ? std::vector<std::string>{""} : levels(results, l.col);
  const double cw = 34, ch = 22, left = 150, top = 60, gap = 40;
  const double pw = cw * xs.size(), ph = ch * ys.size();
  Svg s{left + cols.size() * (pw + gap) + 60, top + rows.size() * (ph + gap + 20) + 40, {}};
  std::map<std::string, std::pair<int, int>> tally;  // key -> (successes, runs)
  for (const auto& r : results) {
    auto& t = tally[value_of(r, l.row) + "\x1f" + value_of(r, l.col) + "\x1f" + value_of(r, l.x) + "\x1f" + value_of(r, l.y)];
    t.first += r.success ? 1 : 0;
    t.second += 1;
  }
  s.text(s.width / 2, 20, "success rate over " + l.x + " x " + l.y, "middle", 14);
  cells = 0;
  for (std::size_t ri = 0; ri < rows.size(); ++ri)
    for (std::size_t ci = 0; ci < cols.size(); ++ci) {
      const double x0 = left + ci * (pw + gap), y0 = top + ri * (ph + gap + 20);
      if (ri == 0 && !l.col.empty()) s.text(x0 + pw / 2, top - 24, l.col + " = " + cols[ci], "middle", 12);
      if (ci == 0 && !l.row.empty()) s.text(20, y0 + ph / 2, rows[ri], "start", 12);
      for (std::size_t yi = 0; yi < ys.size(); ++yi) {
        if (ci == 0) s.text(x0 - 4, y0 + yi * ch + ch * 0.65, ys[yi], "end", 10);
        for (std::size_t xi = 0; xi < xs.size(); ++xi) {
          auto it = tally.find(rows[ri] + "\x1f" + cols[ci] + "\x1f" + xs[xi] + "\x1f" + ys[yi]);
          if (it == tally.end()) continue;
          const double rate = static_cast<double>(it->second.first) / it->second.second;
          s.body << "<g class=\"cell\">";
          s.rect(x0 + xi * cw, y0 + yi * ch, cw - 1, ch - 1, viridis(rate),
                 l.x + "=" + xs[xi] + ", " + l.y + "=" + ys[yi] + ": " + std::to_string(it->second.first) + "/" +
                     std::to_string(it->second.second));
          s.text(x0 + xi * cw + cw / 2, y0 + yi * ch + ch * 0.68, num(rate, 2), "middle", 9, rate > 0.6 ? "#000" : "#fff");
          s.body << "</g>";
          ++cells;
        }
      }
      for (std::size_t xi = 0; xi < xs.size(); ++xi) s.text(x0 + xi * cw + cw / 2, y0 + ph + 12, xs[xi], "middle", 9);
      s.text(x0 + pw / 2, y0 + ph + 26, l.x, "middle", 10);
      if (ci == 0) s.text(x0 - 38, y0 + ph / 2, l.y, "middle", 10, "#222", -90);
    }
  for (int i = 0; i < 10; ++i) s.rect(s.width - 40, top + (9 - i) * 12, 14, 12, viridis((i + 0.5) / 10));
  s.text(s.width - 30, top - 6, "1", "middle", 10);
  s.text(s.width - 30, top + 134, "0", "middle", 10);
  return s.str();
}

/// Box plots (median, quartiles, 5-95 %) of `figure` per value of `by`; runs without it left out.
std::string boxplot_svg(const std::vector<st::RunResult>& results, const std::string& figure, const std::string& by,
                        int& boxes) {
  const auto groups = levels(results, by);
  std::vector<std::vector<double>> values(groups.size());
  double hi = 0;
  for (const auto& r : results)
    if (auto it = r.figures.find(figure); it != r.figures.end() && it->second.is_number()) {
      const auto g = std::find(groups.begin(), groups.end(), value_of(r, by)) - groups.begin();
      values[static_cast<std::size_t>(g)].push_back(it->second.get<double>());
      hi = std::max(hi, it->second.get<double>());
    }
  if (hi <= 0) hi = 1;
  const double left = 70, top = 40, h = 220, bw = 44;
  Svg s{left + groups.size() * bw + 30, top + h + 60, {}};
  s.text(s.width / 2, 20, figure + " by " + by, "middle", 13);
  s.line(left, top, left, top + h);
  s.line(left, top + h, s.width - 20, top + h);
  auto y = [&](double v) { return top + h - v / hi * h; };
  for (int t = 0; t <= 4; ++t) {
    s.line(left - 4, y(hi * t / 4), left, y(hi * t / 4));
    s.text(left - 6, y(hi * t / 4) + 4, num(hi * t / 4), "end", 10);
  }
  boxes = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const double cx = left + g * bw + bw / 2;
    s.text(cx, top + h + 14, groups[g], "middle", 10);
    auto v = values[g];
    if (v.empty()) continue;
    std::sort(v.begin(), v.end());
    auto q = [&](double p) { return v[static_cast<std::size_t>(std::llround(p * (v.size() - 1)))]; };
    s.body << "<g class=\"box\"><title>" << esc(by + "=" + groups[g] + ": " + std::to_string(v.size()) + " runs, median " + num(q(0.5))) << "</title>";
    s.line(cx, y(q(0.05)), cx, y(q(0.95)), "#555");
    s.rect(cx - bw * 0.3, y(q(0.75)), bw * 0.6, std::max(1.0, y(q(0.25)) - y(q(0.75))), "#7aa6d6");
    s.line(cx - bw * 0.3, y(q(0.5)), cx + bw * 0.3, y(q(0.5)), "#111", 2);
    s.body << "</g>";
    ++boxes;
  }
  s.text(left + groups.size() * bw / 2, top + h + 32, by, "middle", 11);
  return s.str();
}

struct Trace {
  std::string label;
  std::vector<double> t, grasp, contact;
};

std::vector<Trace> load_traces(const fs::path& runs_dir, const std::vector<st::RunResult>& results, std::size_t max) {
  std::vector<const st::RunResult*> with;
  for (const auto& r : results)
    if (fs::exists(runs_dir / (r.spec.id + ".trace.csv"))) with.push_back(&r);
  std::vector<Trace> out;
  for (std::size_t k = 0; k < std::min(max, with.size()); ++k) {
    const st::RunResult& r = *with[with.size() <= max ? k : k * (with.size() - 1) / (max - 1)];
    std::ifstream in(runs_dir / (r.spec.id + ".trace.csv"));
    std::string line;
    std::getline(in, line);
    const auto head = st::csv_split(line);
    const auto col = [&](const char* n) { return std::find(head.begin(), head.end(), n) - head.begin(); };
    const auto gi = col("eps_grasp"), ci = col("eps_contact");
    if (gi >= static_cast<long>(head.size()) || ci >= static_cast<long>(head.size())) continue;
    Trace tr;
    tr.label = r.spec.object;
    for (const auto& [kk, v] : r.spec.varied) tr.label += " " + kk.substr(kk.find('.') + 1) + "=" + v;
    tr.label += r.success ? " (held)" : " (lost)";
    while (std::getline(in, line)) {
      const auto row = st::csv_split(line);
      if (row.size() != head.size()) continue;
      tr.t.push_back(std::stod(row[0]));
      tr.grasp.push_back(std::stod(row[static_cast<std::size_t>(gi)]));
      tr.contact.push_back(std::stod(row[static_cast<std::size_t>(ci)]));
    }
    if (!tr.t.empty()) out.push_back(std::move(tr));
  }
  return out;
}

/// eps_grasp (linear) and eps_contact (log10) over time, one line per example run.
std::string traces_svg(const std::vector<Trace>& traces, int& lines) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"};
  const double left = 70, w = 560, h = 180, top = 40, gap = 60;
  Svg s{left + w + 260, top + 2 * h + gap + 40, {}};
  double tmax = 0, gmin = 1e300, gmax = -1e300;
  for (const auto& tr : traces) {
    tmax = std::max(tmax, tr.t.back());
    for (double g : tr.grasp) gmin = std::min(gmin, g), gmax = std::max(gmax, g);
  }
  if (!(gmax > gmin)) gmax = gmin + 1;
  const double cmin = -9, cmax = -1;
  lines = 0;
  for (int panel = 0; panel < 2; ++panel) {
    const double y0 = top + panel * (h + gap);
    s.text(left + w / 2, y0 - 10, panel == 0 ? "eps_grasp" : "eps_contact (log10)", "middle", 12);
    s.line(left, y0, left, y0 + h);
    s.line(left, y0 + h, left + w, y0 + h);
    for (int t = 0; t <= 4; ++t) {
      const double v = panel == 0 ? gmin + (gmax - gmin) * t / 4 : cmin + (cmax - cmin) * t / 4;
      s.text(left - 6, y0 + h - h * t / 4 + 4, panel == 0 ? num(v) : "1e" + num(v), "end", 10);
    }
    for (int t = 0; t <= 6; ++t) s.text(left + w * t / 6, y0 + h + 14, num(tmax * t / 6) + " s", "middle", 10);
    for (std::size_t k = 0; k < traces.size(); ++k) {
      const Trace& tr = traces[k];
      std::ostringstream d;
      for (std::size_t i = 0; i < tr.t.size(); ++i) {
        const double u = panel == 0 ? (tr.grasp[i] - gmin) / (gmax - gmin)
                                    : (std::log10(std::max(tr.contact[i], 1e-9)) - cmin) / (cmax - cmin);
        d << (i ? 'L' : 'M') << num(left + tr.t[i] / tmax * w, 6) << ',' << num(y0 + h - std::clamp(u, 0.0, 1.0) * h, 6);
      }
      s.path(d.str(), colours[k % 8]);
      ++lines;
      if (panel == 0) {
        s.line(left + w + 16, top + 14 * k + 6, left + w + 30, top + 14 * k + 6, colours[k % 8], 2);
        s.text(left + w + 34, top + 14 * k + 10, tr.label, "start", 9);
      }
    }
  }
  return s.str();
}

/// PNG copies of the SVGs through rsvg-convert (librsvg), when it is installed.
bool svg_to_png(const fs::path& svg, const fs::path& png) {
  std::vector<std::string> args = {"rsvg-convert", "--zoom", "2", "--background-color", "white", "-o", png.string(), svg.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, "rsvg-convert", nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

std::string summary_table(const json& summary) {
  std::ostringstream o;
  o << "<table><tr><th>inputs</th><th>runs</th><th>success rate</th><th>process failures</th>"
       "<th>median estimate error peak (mm)</th><th>median estimate recovery (s)</th></tr>";
  for (const json& g : summary) {
    std::string inputs;
    for (const auto& [k, v] : g.at("inputs").items()) inputs += k + "=" + v.get<std::string>() + " ";
    auto cell = [&](const char* k, double scale) {
      const json& v = g.at(std::string("median.") + k);
      return v.is_null() ? std::string("-") : num(v.get<double>() * scale);
    };
    o << "<tr><td>" << esc(inputs) << "</td><td>" << g.at("runs") << "</td><td>" << num(g.at("success_rate").get<double>())
      << "</td><td>" << g.at("process_failures") << "</td><td>" << cell("grasp.pushes.0.estimate_error_peak_m", 1000)
      << "</td><td>" << cell("grasp.pushes.0.estimate_recovery_s", 1) << "</td></tr>";
  }
  return o.str() + "</table>";
}

std::vector<st::RunResult> read_all(const fs::path& runs_dir) {
  std::vector<st::RunResult> out;
  for (const auto& e : fs::directory_iterator(runs_dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() == 22 && name[0] == 'r' && e.path().extension() == ".json")
      out.push_back(st::result_from_json(json::parse(read_text(e.path()))));
  }
  return st::merge_results({out});
}

}  // namespace

int study_report(const std::string& dir_text) {
  const fs::path dir(dir_text), runs_dir = dir / "runs", out = dir / "report";
  if (!fs::is_directory(runs_dir)) throw std::runtime_error(dir_text + ": not a study results folder (no runs/)");
  const json source = json::parse(read_text(dir / "study.json"));
  const std::vector<st::RunResult> results = read_all(runs_dir);
  if (results.empty()) throw std::runtime_error(dir_text + ": no run has finished yet");
  fs::create_directories(out);
  std::vector<std::string> varied;
  for (const auto& [k, v] : results.front().spec.varied) varied.push_back(k);
  const json figures_cfg = source.value("figures", json::object());
  const Layout layout = layout_of(figures_cfg, varied);

  struct Figure {
    std::string name, caption, svg;
    int marks;
  };
  std::vector<Figure> figures;
  int marks = 0;
  figures.push_back({"heatmap", "Success rate (share of seeds whose grasp met every criterion) over " + layout.x + " and " + layout.y +
                                    (layout.row.empty() ? "" : ", one row per " + layout.row) +
                                    (layout.col.empty() ? "" : ", one column per " + layout.col) + ".",
                     heatmap_svg(results, layout, marks), marks});
  figures.back().marks = marks;
  std::vector<std::string> dists = {"grasp.pushes.0.estimate_recovery_s", "grasp.pushes.0.estimate_error_peak_m"};
  if (figures_cfg.contains("distributions")) dists = figures_cfg.at("distributions").get<std::vector<std::string>>();
  for (std::size_t i = 0; i < dists.size(); ++i) {
    std::string svg = boxplot_svg(results, dists[i], layout.y, marks);
    figures.push_back({"distribution_" + std::to_string(i), "Distribution of " + dists[i] + " over every run, by " + layout.y +
                       " (box: quartiles, whisker: 5-95 %, bar: median).", svg, marks});
    svg = boxplot_svg(results, dists[i], layout.x, marks);
    figures.push_back({"distribution_" + std::to_string(i) + "_by_x", "Distribution of " + dists[i] + " by " + layout.x + ".", svg, marks});
  }
  const std::size_t max_traces = figures_cfg.contains("traces") ? figures_cfg.at("traces").value("max", 6) : 6;
  const std::vector<Trace> traces = load_traces(runs_dir, results, max_traces);
  if (!traces.empty())
    figures.push_back({"traces", "Example traces of eps_grasp and eps_contact (runs that kept their telemetry).",
                       traces_svg(traces, marks), marks});

  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>study " << esc(source.value("name", "study"))
       << "</title><style>body{font-family:sans-serif;margin:24px;max-width:1400px}figure{margin:24px 0}"
          "figcaption{color:#444;font-size:14px}table{border-collapse:collapse;font-size:12px}"
          "td,th{border:1px solid #ccc;padding:2px 6px}pre{background:#f4f4f4;padding:8px;overflow:auto}</style></head><body>";
  html << "<h1>Study " << esc(source.value("name", "study")) << "</h1><p>" << esc(source.value("description", "")) << "</p>";
  std::size_t failed = 0;
  for (const auto& r : results) failed += r.status == "ok" ? 0 : 1;
  html << "<p id=\"counts\">" << results.size() << " runs, " << failed << " of them failed as processes (error, crash or timeout). graspd "
       << esc(GRASPD_STUDY_VERSION) << ".</p>";
  for (const Figure& f : figures) {
    std::ofstream(out / (f.name + ".svg")) << f.svg;
    svg_to_png(out / (f.name + ".svg"), out / (f.name + ".png"));
    html << "<figure data-figure=\"" << f.name << "\" data-marks=\"" << f.marks << "\">" << f.svg << "<figcaption>"
         << esc(f.caption) << "</figcaption></figure>";
  }
  html << "<h2>Summary</h2>" << summary_table(st::summarise(results));
  std::string file_text;
  for (const char* name : {"study.yaml", "study.yml", "study.json"})
    if (fs::exists(dir / name)) {
      file_text = read_text(dir / name);
      break;
    }
  html << "<h2>Study file</h2><pre id=\"study-file\">" << esc(file_text) << "</pre>";
  html << "<p id=\"version\">graspd " << esc(GRASPD_STUDY_VERSION) << "</p></body></html>\n";
  std::ofstream(out / "report.html") << html.str();
  std::printf("report: %s (%zu figures)\n", fs::absolute(out / "report.html").string().c_str(), figures.size());
  return 0;
}

}  // namespace graspd::server
