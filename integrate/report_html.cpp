// index.html of `radray compare`: one self-contained page (inline CSS, no scripts,
// relative links only) with a fixed layout for the overview, so it reads the same
// offline, in any browser, and in the screenshot test.
#include <cstdio>
#include <filesystem>
#include <string>

#include "integrate/compare.h"
#include "integrate/compare_plot.h"

namespace radray {

namespace {

std::string g(double v, int digits = 4) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string px(int v) { return std::to_string(v) + "px"; }

}  // namespace

std::string compareHtml(const CompareOptions& options, const CompareResult& result) {
  const std::filesystem::path scenePath(options.scenePath);
  const std::string parent = scenePath.parent_path().filename().string();
  const std::string scene = (parent.empty() ? "" : parent + "/") + scenePath.filename().string();
  const int thumbH = result.width > 0 ? kReportThumbWidth * result.height / result.width : kReportThumbWidth;
  const int refH =
      result.width > 0 ? kReportReferenceBox[2] * result.height / result.width : kReportReferenceBox[2];
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<title>radray compare: " + escapeMarkup(scene) + "</title>\n<style>\n";
  h += "body { margin: 0; font-family: 'DejaVu Sans', sans-serif; font-size: 14px; color: #222; background: "
       "#fff; }\n";
  h += "header { position: absolute; left: 16px; top: 0; height: " + px(kReportPlotBox[1] - 8) +
       "; width: 1200px; overflow: hidden; }\n";
  h += "h1 { font-size: 22px; margin: 8px 0 2px 0; }\n";
  h += "header p { margin: 0; color: #555; font-size: 13px; max-width: 1150px; }\n";
  h += "#plot { position: absolute; left: " + px(kReportPlotBox[0]) + "; top: " + px(kReportPlotBox[1]) +
       "; width: " + px(kReportPlotBox[2]) + "; height: " + px(kReportPlotBox[3]) + "; }\n";
  h += "#reference { position: absolute; left: " + px(kReportReferenceBox[0]) +
       "; top: " + px(kReportReferenceBox[1]) + "; width: " + px(kReportReferenceBox[2] + 300) + "; }\n";
  h += "#reference img.ref { width: " + px(kReportReferenceBox[2]) + "; height: " + px(refH) +
       "; display: block; }\n";
  h += "img { image-rendering: pixelated; }\n";
  h += "#runs { position: absolute; left: 16px; top: " + px(kReportRunsTop) + "; right: 16px; }\n";
  h += "h2 { font-size: 18px; margin: 18px 0 8px 0; }\n";
  h += "table.runs td, table.runs th { vertical-align: top; padding: 4px 6px; }\n";
  h += "table.runs th { text-align: left; font-size: 16px; }\n";
  h += "figure { margin: 0; }\nfigure img { width: " + px(kReportThumbWidth) + "; height: " + px(thumbH) +
       "; display: block; }\n";
  h += "figcaption { font-size: 12px; color: #444; width: " + px(kReportThumbWidth) + "; }\n";
  h += "table.results { border-collapse: collapse; }\n";
  h +=
      "table.results td, table.results th { border: 1px solid #ccc; padding: 2px 8px; text-align: right; }\n";
  h += "table.results td:first-child, table.results th:first-child { text-align: left; }\n";
  h += ".note { color: #555; max-width: 900px; }\n";
  h += "</style>\n</head>\n<body>\n";

  // Header: what was compared, and how.
  h += "<header>\n<h1>radray compare: " + escapeMarkup(scene) + "</h1>\n<p>" + std::to_string(result.width) +
       "&times;" + std::to_string(result.height) + " pixels; methods: ";
  for (size_t i = 0; i < options.methods.size(); ++i) h += (i ? ", " : "") + escapeMarkup(options.methods[i]);
  h += ". Error against the reference: relMSE = mean of (x &minus; r)&sup2; / (r&sup2; + 0.01) over pixels "
       "and "
       "R, G, B; RMSE; SSIM of the luminance. Time: wall seconds of load + prepare + render, this machine, "
       "this run.</p>\n</header>\n";

  // Overview: the plot and the reference side by side.
  h += "<div id=\"plot\"><img src=\"plot.png\" width=\"" + std::to_string(kReportPlotBox[2]) +
       "\" height=\"" + std::to_string(kReportPlotBox[3]) +
       "\" alt=\"relMSE against wall time, log-log\" style=\"image-rendering: "
       "auto\"></div>\n";
  h += "<div id=\"reference\">\n<img class=\"ref\" src=\"reference.png\" "
       "alt=\"reference\">\n<p><b>Reference</b> (" +
       escapeMarkup(result.referenceMade ? std::string("rendered here with the path tracer")
                                         : "given: " + result.referenceSource) +
       ")";
  if (result.referenceSpp > 0) h += ", " + std::to_string(result.referenceSpp) + " spp";
  if (result.referenceNoise >= 0) h += ", estimated noise relMSE " + g(result.referenceNoise, 3);
  if (result.referenceSeconds > 0) h += ", " + g(result.referenceSeconds, 3) + " s";
  h += ".</p>\n<p>Error maps: per-pixel relMSE, log scale from " + g(kErrorMapLo) + " (dark) to " +
       g(kErrorMapHi) +
       " (bright), inferno colour map:</p>\n<img src=\"error_scale.png\" width=\"360\" height=\"44\" "
       "alt=\"error scale\" style=\"image-rendering: auto\">\n";
  h += "<p>Files: <a href=\"results.csv\">results.csv</a>, <a href=\"plot.svg\">plot.svg</a>, "
       "<a href=\"plot.png\">plot.png</a>";
  if (result.referenceMade) h += ", <a href=\"reference.exr\">reference.exr</a>";
  h += ". Every image also as linear EXR (same name, .exr).</p>\n</div>\n";

  // Every run: image over its error map, one row per method.
  h += "<div id=\"runs\">\n<h2>Images and error maps</h2>\n<table class=\"runs\">\n";
  for (const auto& method : options.methods) {
    h += "<tr><th>" + escapeMarkup(method) + "</th>";
    for (const auto& r : result.runs) {
      if (r.method != method) continue;
      h += "<td><figure><a href=\"" + escapeMarkup(r.image) + "\"><img src=\"" + escapeMarkup(r.image) +
           "\" alt=\"" + escapeMarkup(method) + " " + escapeMarkup(r.setting) + "\"></a><a href=\"" +
           escapeMarkup(r.errorMap) + "\"><img src=\"" + escapeMarkup(r.errorMap) +
           "\" alt=\"error map\"></a><figcaption>" + escapeMarkup(r.setting) + ": " + std::to_string(r.spp) +
           " spp, " + g(r.seconds, 3) + " s<br>relMSE " + g(r.error.relMse, 3) + ", SSIM " +
           g(r.error.ssim, 3) + "</figcaption></figure></td>";
    }
    h += "</tr>\n";
  }
  h += "</table>\n";

  // The numbers.
  h += "<h2>Results</h2>\n<table class=\"results\">\n<tr><th>method</th><th>setting</th><th>spp</th>"
       "<th>seconds</th><th>relMSE</th><th>RMSE</th><th>SSIM</th></tr>\n";
  for (const auto& r : result.runs)
    h += "<tr><td>" + escapeMarkup(r.method) + "</td><td>" + escapeMarkup(r.setting) + "</td><td>" +
         std::to_string(r.spp) + "</td><td>" + g(r.seconds) + "</td><td>" + g(r.error.relMse) + "</td><td>" +
         g(r.error.rmse) + "</td><td>" + g(r.error.ssim) + "</td></tr>\n";
  h += "</table>\n<p class=\"note\">Times come from one process on a shared machine: compare them as ratios "
       "within this run, not as absolute figures. The reference's own noise adds about its estimated relMSE "
       "to "
       "every run's relMSE.</p>\n</div>\n</body>\n</html>\n";
  return h;
}

}  // namespace radray
