#include "perseus/pipeline/report.h"

#include <cctype>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "perseus/util/file_util.h"

namespace perseus::pipeline {

namespace fs = std::filesystem;

namespace {

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

// The cells of a "| a | b |" row.
std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string body = Trim(row);
  if (!body.empty() && body.front() == '|') body.erase(0, 1);
  if (!body.empty() && body.back() == '|') body.pop_back();
  std::stringstream ss(body);
  std::string cell;
  while (std::getline(ss, cell, '|')) cells.push_back(Trim(cell));
  return cells;
}

bool IsRule(const std::string& row) {
  const std::string t = Trim(row);
  return t.size() > 1 && t.find_first_not_of("|-: ") == std::string::npos;
}

// A cell that starts with a number ("0.281", "36 / 0", "-3.3 / +0.8", "32.9 ms", "97.75%") is
// right-aligned.
bool LooksNumeric(const std::string& cell) {
  size_t i = 0;
  if (i < cell.size() && (cell[i] == '-' || cell[i] == '+')) ++i;
  return i < cell.size() && std::isdigit(static_cast<unsigned char>(cell[i]));
}

const char* kStyle =
    "body{font-family:sans-serif;margin:2em;max-width:1700px}"
    "table{border-collapse:collapse;margin:1em 0}"
    "th,td{border:1px solid #ccc;padding:3px 8px}th{background:#eee}"
    "td.n{text-align:right;font-variant-numeric:tabular-nums}"
    "img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}";

std::string Page(const std::string& title, const std::string& body) {
  return fmt::format(
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0}</title><style>{1}</style>"
      "</head>\n<body>\n<h1>{0}</h1>\n{2}</body></html>\n",
      HtmlEscape(title), kStyle, body);
}

// A relative path as a URL: spaces (the heat maps' names have them) percent-encoded.
std::string UrlPath(const std::string& path) {
  std::string out;
  for (char c : path) out += c == ' ' ? std::string("%20") : std::string(1, c);
  return HtmlEscape(out);
}

std::string Link(const std::string& href, const std::string& text) {
  return fmt::format("<a href=\"{}\">{}</a>", UrlPath(href), HtmlEscape(text));
}

std::string Picture(const std::string& src, const std::string& caption) {
  return fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                     UrlPath(src), HtmlEscape(caption), HtmlEscape(caption));
}

}  // namespace

std::string TablesToHtml(const std::string& text) {
  std::string html;
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) lines.push_back(line);
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string t = Trim(lines[i]);
    if (t.empty()) continue;
    if (t.front() != '|') {
      html += "<p>" + HtmlEscape(t) + "</p>\n";
      continue;
    }
    // A table: its header, the rule, its rows (a table without a rule has no header).
    const bool has_header = i + 1 < lines.size() && IsRule(lines[i + 1]);
    html += "<table>\n";
    if (has_header) {
      html += "<tr>";
      for (const auto& c : Cells(lines[i])) html += "<th>" + HtmlEscape(c) + "</th>";
      html += "</tr>\n";
      i += 2;
    }
    for (; i < lines.size() && !Trim(lines[i]).empty() && Trim(lines[i]).front() == '|'; ++i) {
      if (IsRule(lines[i])) continue;
      html += "<tr>";
      for (const auto& c : Cells(lines[i])) {
        html += (LooksNumeric(c) ? "<td class=\"n\">" : "<td>") + HtmlEscape(c) + "</td>";
      }
      html += "</tr>\n";
    }
    html += "</table>\n";
    --i;
  }
  return html;
}

void WriteRunReport(const std::string& dir, const RunSummary& summary) {
  std::string body = TablesToHtml(FormatRunSummaryTable(summary));
  if (!summary.warnings.empty()) {
    body += "<h2>Warnings</h2>\n<ul>\n";
    for (const auto& w : summary.warnings) body += "<li>" + HtmlEscape(w) + "</li>\n";
    body += "</ul>\n";
  }
  body += "<h2>The map</h2>\n";
  if (summary.viewer_written) {
    body += "<p>" + Link("map.html", "the map in 3D") +
            " (turn it, hide its layers, measure between two points)</p>\n";
  }
  body +=
      Picture("map.png",
              "the lumen opened along its length: target classes in colour, the "
              "keyframes' camera path over both halves") +
      "<h2>Keyframes</h2>\n" +
      Picture("keyframes.png", "six keyframes: the frame, its segmentation, its depth after BA");
  if (summary.registered) {
    body += "<h2>Registration to the robot</h2>\n" +
            Picture("registration.png",
                    "the camera paths from above, each pose's distance to the robot's camera, "
                    "the scale drift");
  }
  body +=
      "<h2>Files</h2>\n<p>map.ply, target.ply (one PLY per target class when there are "
      "several), trajectory.tum, keyframes/, masks/, timing.csv, frames.csv, summary.json; "
      "with a robot log registration.yaml, scale_drift.csv and trajectory_corrected.tum.</p>\n";
  const std::string name =
      fs::path(summary.out_dir.empty() ? dir : summary.out_dir).filename().string();
  const std::string title = fmt::format("PERSEUS run: {}", name);
  WriteTextFileAtomically(dir + "/report.html", Page(title, body));
}

void WriteBenchReport(const std::string& out, const std::vector<BenchRun>& runs,
                      const std::string& title) {
  std::string body = TablesToHtml(FormatBenchTables(runs));
  for (const BenchRun& r : runs) {
    if (!r.ok) continue;
    const std::string rel = fs::relative(r.run_dir, out).string();
    const std::string name = fs::path(r.run_dir).filename().string();
    body += "<h2>" + HtmlEscape(name) + "</h2>\n";
    if (!r.sfm) {
      body += "<p>" + Link(rel + "/report.html", "the run's own page");
      if (r.summary.viewer_written) body += " &middot; " + Link(rel + "/map.html", "the map in 3D");
      body += "</p>\n";
      body += Picture(rel + "/map.png", name + ": the map opened along the lumen");
      body += Picture(rel + "/keyframes.png", name + ": six keyframes");
      if (r.summary.registered) {
        body += Picture(rel + "/registration.png", name + ": the registration to the robot");
      }
    }
    if (r.evaluation && !r.evaluation->heatmap_png.empty()) {
      body += Picture(fs::relative(r.evaluation->heatmap_png, out).string(),
                      name + ": each map point's distance to the CT");
      if (!r.evaluation->heatmap_html.empty()) {
        body += "<p>" +
                Link(fs::relative(r.evaluation->heatmap_html, out).string(),
                     "the distances in 3D, with the CT") +
                "</p>\n";
      }
    }
  }
  WriteTextFileAtomically(out + "/report.html", Page(title, body));
}

}  // namespace perseus::pipeline
