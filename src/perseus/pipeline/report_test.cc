#include "perseus/pipeline/report.h"

#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perseus/util/file_util.h"
#include "perseus/util/testing.h"

namespace perseus::pipeline {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

TEST(Report, PipeTablesBecomeHtmlTables) {
  const std::string html = TablesToHtml(
      "Table 1: title <x>\n\n| metric | cao-1 |\n|---|---:|\n| Chamfer (mm) | 0.281 |\n"
      "| keyframes / lost | 36 / 0 |\n| mode | RGB-D |\n| time | 32.9 ms |\n| drift | -0.8 to "
      "+0.9% "
      "|\n\nafter\n| no | rule |\n");
  EXPECT_THAT(html, HasSubstr("<p>Table 1: title &lt;x&gt;</p>"));
  EXPECT_THAT(html, HasSubstr("<tr><th>metric</th><th>cao-1</th></tr>"));
  EXPECT_THAT(html, HasSubstr("<tr><td>Chamfer (mm)</td><td class=\"n\">0.281</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"n\">36 / 0</td>"));
  EXPECT_THAT(html, HasSubstr("<td>RGB-D</td>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"n\">32.9 ms</td>"));
  EXPECT_THAT(html, HasSubstr("<td class=\"n\">-0.8 to +0.9%</td>"));
  EXPECT_THAT(html, Not(HasSubstr("---")));
  EXPECT_THAT(html, HasSubstr("<p>after</p>"));
  // A table without a rule has no header row.
  EXPECT_THAT(html, HasSubstr("<table>\n<tr><td>no</td><td>rule</td></tr>\n</table>"));
  size_t tables = 0;
  for (size_t at = html.find("<table>"); at != std::string::npos;
       at = html.find("<table>", at + 1)) {
    ++tables;
  }
  EXPECT_EQ(tables, 2u);
}

TEST(Report, ARunsPageHasItsFiguresWarningsAndPictures) {
  const std::string dir = testing::TempDir();
  RunSummary s;
  s.frames = 300;
  s.keyframes = 36;
  s.points = 727269;
  s.out_dir = "/runs/cao";
  s.warnings.push_back("depth model: frame 12 <NaN> skipped");
  WriteRunReport(dir, s);
  const std::string html = ReadTextFile(dir + "/report.html");
  EXPECT_THAT(html, HasSubstr("<title>PERSEUS run: cao</title>"));
  EXPECT_THAT(html, HasSubstr("727269"));
  EXPECT_THAT(html, HasSubstr("<li>depth model: frame 12 &lt;NaN&gt; skipped</li>"));
  EXPECT_THAT(html, HasSubstr("<img src=\"map.png\""));
  EXPECT_THAT(html, HasSubstr("<img src=\"keyframes.png\""));
  EXPECT_THAT(html, Not(HasSubstr("outputs in")));
  EXPECT_THAT(html, Not(HasSubstr("map.html")));          // not written (no three.js)
  EXPECT_THAT(html, Not(HasSubstr("registration.png")));  // no robot
  s.viewer_written = true;
  s.registered = true;
  WriteRunReport(dir, s);
  EXPECT_THAT(ReadTextFile(dir + "/report.html"), HasSubstr("<a href=\"map.html\">"));
  EXPECT_THAT(ReadTextFile(dir + "/report.html"), HasSubstr("<img src=\"registration.png\""));
}

TEST(Report, ABenchmarksPageLinksEveryRunsPictures) {
  const std::string out = testing::TempDir();
  BenchRun run;
  run.sequence = DefaultBenchSequences()[0];
  run.mode = SlamMode::kRgbd;
  run.ok = true;
  run.run_dir = out + "/cao-1-rgbd";
  eval::RunEvaluation ev;
  ev.heatmap_png = run.run_dir + "/cao-1 RGB-D_heatmap.png";
  ev.heatmap_html = run.run_dir + "/cao-1 RGB-D_heatmap.html";
  run.evaluation = ev;
  run.summary.viewer_written = true;
  BenchRun failed = run;
  failed.ok = false;
  failed.run_dir = out + "/never";
  WriteBenchReport(out, {run, failed});
  const std::string html = ReadTextFile(out + "/report.html");
  EXPECT_THAT(html, HasSubstr("<table>"));
  EXPECT_THAT(html, HasSubstr("<img src=\"cao-1-rgbd/map.png\""));
  EXPECT_THAT(html, HasSubstr("<img src=\"cao-1-rgbd/keyframes.png\""));
  EXPECT_THAT(html, HasSubstr("<img src=\"cao-1-rgbd/cao-1%20RGB-D_heatmap.png\""));
  EXPECT_THAT(html, HasSubstr("<a href=\"cao-1-rgbd/report.html\">"));
  EXPECT_THAT(html, HasSubstr("<a href=\"cao-1-rgbd/map.html\">"));
  EXPECT_THAT(html, HasSubstr("<a href=\"cao-1-rgbd/cao-1%20RGB-D_heatmap.html\">"));
  EXPECT_THAT(html, Not(HasSubstr("never/map.png")));
}

}  // namespace
}  // namespace perseus::pipeline
