// The report in a real browser: headless Chromium (Debian's `chromium`) loads report.html, its inline
// self-check lays out every <svg class="plot"> and counts those with a non-empty box and drawn content.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <regex>

#include "levelmorph/report.h"
#include "report_support.h"
#include "test_support.h"

namespace lm {
namespace {

namespace fs = std::filesystem;

std::string run(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  if (!p) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

std::string chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (fs::exists(c)) return c;
  return "";
}

TEST(ReportChromium, EveryPlotRenders) {
  const std::string browser = chromium();
  ASSERT_FALSE(browser.empty()) << "headless check needs Debian's chromium (scripts/setup installs it)";
  const std::string dir = test::reportRun("report_chromium");
  const ReportSummary s = writeReport(dir);
  const std::string profile = test::tempDir("chromium_profile");
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
      " --disable-component-update --disable-sync --user-data-dir=" +
      profile;
  const std::string url = "file://" + fs::absolute(s.path).string();
  const std::string dom = run("timeout 120 " + browser + flags + " --dump-dom '" + url + "' 2>/dev/null");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      dom, m,
      std::regex("<body[^>]*data-plots=\"(\\d+)\"[^>]*data-plots-rendered=\"(\\d+)\"[^>]*data-plots-bad=\"([^\"]*)\"")))
      << dom.substr(0, 500);
  EXPECT_EQ(std::stoi(m[1]), s.plots);
  EXPECT_EQ(std::stoi(m[2]), s.plots) << "plots not rendered: " << m[3];
  EXPECT_EQ(m[3], "");
  // A screenshot is produced too (the page paints).
  const std::string png = (fs::path(dir) / "report.png").string();
  run("timeout 120 " + browser + flags + " --window-size=1280,2400 --screenshot='" + png + "' '" + url +
      "' >/dev/null 2>&1");
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 20000u);
}

}  // namespace
}  // namespace lm
