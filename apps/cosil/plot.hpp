// `cosil plot`: learning curves of run folders, mean ± sample std over the seeds of each configuration, one line
// per configuration (labelled by what differs: the method, mostly), one panel per domain and metric, with the
// state expert's and a uniform-random policy's level as reference lines. Drawn by gnuplot (Debian gnuplot-nox),
// which the program drives: it writes the data (FIGURE.dat, one block per curve, each headed by its panel and
// label) and the script (FIGURE.gp) beside the figure (FIGURE being the figure's file name, curves.png.dat),
// then runs gnuplot on them — so every figure can be
// redrawn or restyled from its own files. gnuplot rather than matplotlib: one small Debian package, no Python at
// run time, and PNG (cairo) and SVG from the same script.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "runs.hpp"
#include "shell.hpp"

namespace cosil::app {

/// A quantity of progress.csv to plot.
struct Metric {
  std::string name, column, axis;
  bool has_reference;  // the expert's and the random policy's level exist for it
};
inline Metric metric_named(const std::string& name) {
  if (name == "success") return {name, "eval_success", "success rate", true};
  if (name == "return") return {name, "eval_return", "return", true};
  if (name == "alpha") return {name, "alpha", "alpha", false};
  if (name == "divergence") return {name, "divergence", "divergence D (COSIL)", false};
  if (name == "entropy") return {name, "entropy", "entropy (SAC and the hybrids)", false};
  throw Error("--metric = '" + name + "': must be success, return, alpha, divergence or entropy (a comma-separated list draws one panel each)");
}

namespace detail {
inline std::string gnuplot_quoted(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}
inline std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
}  // namespace detail

/// Whether the positive values of `curves`' means span more than `decades` powers of ten, with none ≤ 0 (a log axis
/// could not show it).
inline bool spans_decades(const std::vector<Curve>& curves, double decades) {
  double lo = 0, hi = 0;
  bool any = false;
  for (const auto& c : curves)
    for (const double v : c.mean) {
      if (!(v > 0)) return false;
      lo = any ? std::min(lo, v) : v;
      hi = any ? std::max(hi, v) : v;
      any = true;
    }
  return any && hi > lo * std::pow(10.0, decades);
}

/// Draws `groups` (grouped runs, cosil/apps runs.hpp) into `figure` (.png or .svg). `reference(domain)` gives the
/// expert's and random policy's mean success and return, or nothing. Returns the number of curves drawn.
inline int write_figure(const std::vector<Group>& groups, const std::vector<Metric>& metrics,
                        const std::function<std::optional<Reference>(const std::string&)>& reference,
                        const std::filesystem::path& figure, const std::string& title) {
  namespace fs = std::filesystem;
  const std::string ext = figure.extension().string();
  if (ext != ".png" && ext != ".svg") throw Error("--out " + figure.string() + ": the figure must be a .png or an .svg file");
  if (figure.has_parent_path()) fs::create_directories(figure.parent_path());
  // FIGURE.png.dat and FIGURE.png.gp: a PNG and an SVG of the same name keep their own data and script
  const fs::path data = figure.string() + ".dat", script = figure.string() + ".gp";
  std::vector<std::string> domains;
  for (const auto& g : groups)
    if (std::find(domains.begin(), domains.end(), g.domain) == domains.end()) domains.push_back(g.domain);
  const int panels = static_cast<int>(domains.size() * metrics.size());
  const int cols = std::min(panels, 3), rows = (panels + cols - 1) / cols;
  // Okabe and Ito's colour-blind-safe set first (without its black, which the expert's line uses), then darker tones
  // of Tol's muted set: neighbouring curves never share a hue family (tab10's red and brown could not be told apart
  // in an 8-method panel)
  static constexpr const char* colours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
                                            "#56B4E9", "#332288", "#999933", "#882255", "#44AA99"};
  std::ostringstream dat, gp;
  dat << "# cosil plot: one block per curve (gnuplot index), columns env_step mean std runs\n";
  gp << "# cosil plot: redraw with  gnuplot " << script.filename().string() << "\n";
  // the key goes below each panel (it would hide the curves inside): room for it grows with the curves
  std::size_t most = 1;
  for (const auto& d : domains) most = std::max<std::size_t>(most, std::count_if(groups.begin(), groups.end(), [&](const Group& g) { return g.domain == d; }));
  const int height = 330 + 14 * static_cast<int>((most + 2 + 1) / 2);
  if (ext == ".png") gp << "set terminal pngcairo size " << 560 * cols << "," << height * rows << " font \"DejaVu Sans,10\" noenhanced\n";
  else gp << "set terminal svg size " << 560 * cols << "," << height * rows << " font \"DejaVu Sans,10\" noenhanced\n";
  gp << "set output " << detail::gnuplot_quoted(figure.filename().string()) << "\nset grid\nset key noenhanced font \",8\"\n";
  gp << "set multiplot layout " << rows << "," << cols << (title.empty() ? "" : " title " + detail::gnuplot_quoted(title)) << "\n";
  int block = 0, curves = 0;
  for (const auto& domain : domains) {
    for (const auto& m : metrics) {
      gp << "set title " << detail::gnuplot_quoted(domain) << "\nset xlabel \"environment steps\"\nset ylabel "
         << detail::gnuplot_quoted(m.axis) << "\nset key below left horizontal maxcols 2\n";
      if (m.name == "success") gp << "set yrange [-0.02:1.02]\n";
      else gp << "set autoscale y\n";
      std::vector<const Group*> drawn;
      std::vector<Curve> panel;
      for (const auto& g : groups)
        if (g.domain == domain) {
          drawn.push_back(&g);
          panel.push_back(curve_of(g, m.column));
        }
      // α is exp(ℓ_α) > 0 and moves multiplicatively (each update changes ℓ_α by about its learning rate): when a
      // panel's mean curves span more than two decades (one arm's α grows to 1e4 while another settles at 0.07), a
      // linear axis flattens all but the largest, so the axis is logarithmic and the band's lower edge, mean − std,
      // is kept at least a decade below the mean (it can be ≤ 0 when seeds scatter, which a log axis cannot draw)
      const bool log_axis = m.name == "alpha" && spans_decades(panel, 2);
      gp << (log_axis ? "set logscale y\n" : "unset logscale y\n");
      const std::string lower = log_axis ? "($2-$3 > $2/10 ? $2-$3 : $2/10)" : "($2-$3)";
      std::vector<std::string> parts;
      int colour = 0;
      for (std::size_t i = 0; i < drawn.size(); ++i) {
        const Group& g = *drawn[i];
        const Curve& c = panel[i];
        dat << "# panel " << domain << " " << m.name << ", curve " << g.label << ", " << g.runs.size() << " runs\n";
        for (std::size_t k = 0; k < c.steps.size(); ++k)
          dat << detail::number(c.steps[k]) << ' ' << detail::number(c.mean[k]) << ' ' << detail::number(c.std[k]) << ' ' << g.runs.size() << '\n';
        dat << "\n\n";
        const std::string lc = std::string("lc rgb \"") + colours[colour++ % 10] + "\"";
        const std::string name = g.label + " (" + std::to_string(g.runs.size()) + (g.runs.size() == 1 ? " seed)" : " seeds)");
        parts.push_back(detail::gnuplot_quoted(data.filename().string()) + " index " + std::to_string(block) +
                        " using 1:" + lower + ":($2+$3) with filledcurves " + lc + " fs transparent solid 0.18 noborder notitle");
        parts.push_back("'' index " + std::to_string(block) + " using 1:2 with lines lw 2 " + lc + " title " + detail::gnuplot_quoted(name));
        ++block;
        ++curves;
      }
      if (m.has_reference)
        if (const auto r = reference(domain)) {
          const bool success = m.name == "success";
          parts.push_back(detail::number(success ? r->expert_success : r->expert_return) +
                          " with lines dt 2 lw 1.5 lc rgb \"black\" title \"state expert\"");
          parts.push_back(detail::number(success ? r->random_success : r->random_return) +
                          " with lines dt 3 lw 1.5 lc rgb \"gray40\" title \"uniform random\"");
        }
      gp << "plot ";
      for (std::size_t i = 0; i < parts.size(); ++i) gp << (i ? ", \\\n     " : "") << parts[i];
      gp << "\n";
    }
  }
  gp << "unset multiplot\n";
  const auto text = [](const std::string& s) { return std::vector<unsigned char>(s.begin(), s.end()); };
  io::write_atomically(data, text(dat.str()));
  io::write_atomically(script, text(gp.str()));
  // gnuplot runs in the figure's folder, so that the script names its files relatively (it can be moved with them)
  const fs::path folder = figure.has_parent_path() ? figure.parent_path() : fs::path(".");
  const auto [output, status] =
      run_capturing("cd " + shell_quote(folder.string()) + " && gnuplot " + shell_quote(script.filename().string()));
  if (status != 0 || !fs::exists(figure)) {
    if (output.find("not found") != std::string::npos || status == 127)
      throw Error("cosil plot needs gnuplot: apt-get install gnuplot-nox (the data and script are in " + data.string() + ", " +
                  script.string() + ")");
    throw Error("gnuplot failed on " + script.string() + ": " + output);
  }
  return curves;
}

}  // namespace cosil::app
