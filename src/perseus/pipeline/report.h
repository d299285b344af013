// report.html: one page to open in a browser instead of a folder of files. A run's page has its
// summary table, its warnings and its pictures (map.png, keyframes.png); a benchmark's page (also
// the demo's) has Table 1 and the registration table, and every run's pictures with its distance
// heat map. The pictures are the run folder's own files, linked by relative paths, so the page
// moves with its folder.
#pragma once

#include <string>
#include <vector>

#include "perseus/pipeline/benchmark.h"
#include "perseus/pipeline/pipeline.h"
#include "perseus/util/html.h"

namespace perseus::pipeline {

// Markdown-style pipe tables ("| a | b |" rows, a "|---|" rule under the header) as HTML tables,
// numbers right-aligned; every other non-empty line as a paragraph.
std::string TablesToHtml(const std::string& text);

// Writes `dir`/report.html for a finished run (`dir` holds its outputs; the page is titled with
// the name of summary.out_dir, where they end up).
void WriteRunReport(const std::string& dir, const RunSummary& summary);

// Writes `out`/report.html for a benchmark or the demo.
void WriteBenchReport(const std::string& out, const std::vector<BenchRun>& runs,
                      const std::string& title = "PERSEUS benchmark");

}  // namespace perseus::pipeline
