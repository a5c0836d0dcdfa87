// canopy-report's plots (report_plots.h).
#include "report_plots.h"

#include <algorithm>
#include <array>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "canopy/common/stages.h"
#include "report_canvas.h"
#include "report_format.h"

namespace canopy::report {
namespace {

namespace fs = std::filesystem;

constexpr int kHistogramColumns = 120;

// Bins regrouped into kHistogramColumns display columns from 0 to the
// maximum. The count axis is logarithmic: a stage's tail (the frames that
// miss) is a few frames beside thousands at the mode, one pixel high or
// less on a linear axis; on a log axis a single frame is a visible bar. The
// x axis stays linear so the gap to the deadline reads in milliseconds.
cv::Mat plotHistogram(const StageStats& s, double deadlineMs) {
    constexpr double kLogFloor = 0.5;     // below 1 frame: a count of 1 has height
    constexpr double kLogHeadroom = 2.0;  // a factor above the highest column
    Axes ax;
    ax.logY = true;
    ax.x1 = std::max(s.maxMs, s.histogram.empty() ? 1.0 : s.histogram.rbegin()->first);
    if (s.name == kEndToEnd) ax.x1 = std::max(ax.x1, deadlineMs);
    ax.x1 *= kHeadroom;
    std::vector<double> columns(kHistogramColumns, 0.0);
    for (const auto& [edge, count] : s.histogram) {
        const auto c = static_cast<size_t>(edge / ax.x1 * kHistogramColumns);
        columns[std::min(c, columns.size() - 1)] += count;
    }
    ax.y0 = kLogFloor;
    ax.y1 = std::max(1.0, *std::max_element(columns.begin(), columns.end())) * kLogHeadroom;
    cv::Mat img = drawAxes(ax,
                           format("%s: %.0f samples, p50 %.2f ms, p99 %.2f ms, max %.2f ms",
                                  s.name.c_str(), s.count, s.p50Ms, s.p99Ms, s.maxMs),
                           "latency (ms)", "frames (log)");
    const double colMs = ax.x1 / kHistogramColumns;
    for (size_t c = 0; c < columns.size(); ++c) {
        if (columns[c] <= 0) continue;
        const double left = static_cast<double>(c) * colMs;
        cv::rectangle(img, cv::Point{ax.px(left), ax.py(columns[c])},
                      cv::Point{ax.px(left + colMs) - 1, ax.py(ax.y0)}, kBlue, cv::FILLED);
    }
    drawMarkers(img, ax,
                {{s.p99Ms, format("p99 %.2f ms", s.p99Ms), kGreen},
                 {deadlineMs, format("deadline %.2f ms", deadlineMs), kRed}});
    return img;
}

// One fixed colour (BGR) per stage a miss is blamed on, in the stage
// table's order (canopy/common/stages.h).
const std::array<cv::Scalar, canopy::kStageCount> kStageBgr = {{
    {180, 119, 31},   // capture
    {14, 127, 255},   // queue_wait
    {44, 160, 44},    // rectify
    {40, 39, 214},    // disparity
    {189, 103, 148},  // vdisparity
    {75, 86, 140},    // ground
    {194, 119, 227},  // labels
    {96, 164, 244},   // trunks
    {232, 162, 0},    // water
    {112, 200, 150},  // fill
    {34, 189, 188},   // map
    {60, 60, 160},    // obstacles
    {207, 190, 23},   // publish_wait
    {127, 127, 127},  // publish
    {0, 0, 0},        // end_to_end
}};
const cv::Scalar kOtherStageBgr{190, 190, 190};  // a stage name this tool does not know

cv::Scalar stageColour(const std::string& stage) {
    for (const canopy::StageInfo& s : canopy::kStages) {
        if (stage == s.name) return kStageBgr[canopy::stageIndex(s.stage)];
    }
    return kOtherStageBgr;
}

// The stages blamed in `events`, one row each (pipeline order), right of the plot area.
void drawStageLegend(cv::Mat& img, const Axes& ax, const std::vector<MissEvent>& events) {
    constexpr int kRowPx = 18, kDotPx = 4;
    std::vector<std::string> stages;
    for (const auto& m : events) {
        if (std::find(stages.begin(), stages.end(), m.stage) == stages.end())
            stages.push_back(m.stage);
    }
    std::stable_sort(stages.begin(), stages.end(), [](const std::string& a, const std::string& b) {
        return stageRank(a) < stageRank(b);
    });
    const int x = ax.area.br().x + kLabelPadPx * 4;
    int y = ax.area.y + kRowPx / 2;
    text(img, "blamed stage", {x, y});
    for (const auto& stage : stages) {
        y += kRowPx;
        cv::circle(img, {x + kDotPx, y - kDotPx}, kDotPx, stageColour(stage), cv::FILLED);
        text(img, stage, {x + kDotPx * 3, y});
    }
}

// End-to-end latency of each kept miss over time, coloured by the stage
// blamed, the deadline line and where each later run starts.
cv::Mat plotTimeline(const Report& all) {
    constexpr int kDotRadiusPx = 3, kLegendColumnPx = 130;
    Axes ax;
    ax.area.width -= kLegendColumnPx;
    ax.x1 = std::max(all.durationS, 1.0);
    double yMax = all.deadlineMs;
    for (const auto& m : all.missEvents) {
        ax.x1 = std::max(ax.x1, m.tS);
        yMax = std::max(yMax, m.endToEndMs);
    }
    ax.y1 = yMax * kHeadroom;
    cv::Mat img = drawAxes(ax,
                           format("deadline misses: %.0f (%zu kept), end-to-end latency by the "
                                  "stage blamed; deadline %.2f ms",
                                  all.misses, all.missEvents.size(), all.deadlineMs),
                           "time since start (s)", "end to end (ms)");
    cv::line(img, {ax.area.x, ax.py(all.deadlineMs)}, {ax.area.br().x, ax.py(all.deadlineMs)}, kRed,
             2);
    text(img, "deadline", {ax.area.x + 4, ax.py(all.deadlineMs) - 4}, kRed);
    std::vector<Marker> runs;
    for (double startS : all.runStartsS) runs.push_back({startS, "next run", kGreen});
    drawMarkers(img, ax, runs);
    for (const auto& m : all.missEvents) {
        cv::circle(img, {ax.px(m.tS), ax.py(m.endToEndMs)}, kDotRadiusPx, stageColour(m.stage),
                   cv::FILLED);
    }
    drawStageLegend(img, ax, all.missEvents);
    if (all.missEvents.empty()) {
        text(img, all.misses > 0 ? "misses counted, no miss events kept" : "no deadline misses",
             {ax.area.x + ax.area.width / 3, ax.area.y + ax.area.height / 2});
    }
    return img;
}

// Every map's latency over the soak, misses, fault windows (shaded and
// named) and daemon starts; `periodMs` is the deadline line.
cv::Mat plotSoakTimeline(const SoakLogData& d, double periodMs) {
    constexpr int kLabelRows = 4, kLabelRowPx = 13, kDotPx = 1, kMissPx = 3;
    const cv::Scalar kWindow{170, 220, 255};
    Axes ax;
    ax.x1 = std::max({d.endS, d.durationS, 1.0});
    // Latency during a stall can be seconds: cap the axis, clip to the top.
    ax.y1 = std::max(periodMs * 2, sortedPercentile(mapLatenciesMs(d), 0.999)) * kHeadroom;
    cv::Mat img =
        drawAxes(ax,
                 format("latency per map (blue), misses (red), faults (orange), starts (green); "
                        "deadline %.1f ms",
                        periodMs),
                 "soak time (s)", "latency (ms)");
    int row = 0;
    for (const auto& f : d.faults) {
        if (f.startS < 0) continue;
        const double end = f.windowEndS();
        cv::Mat roi =
            img(cv::Rect(cv::Point(ax.px(f.startS), ax.area.y),
                         cv::Point(std::max(ax.px(end), ax.px(f.startS) + 2), ax.area.br().y)) &
                ax.area);
        roi = roi * 0.5 + kWindow * 0.5;
        text(img, f.kind, {ax.px(f.startS) + 2, ax.area.y + kLabelRowPx * (1 + row++ % kLabelRows)},
             kBlack);
    }
    for (double s : d.startsS) {
        cv::line(img, {ax.px(s), ax.area.y}, {ax.px(s), ax.area.br().y}, kGreen, 1);
    }
    cv::line(img, {ax.area.x, ax.py(periodMs)}, {ax.area.br().x, ax.py(periodMs)}, kRed, 1);
    for (const auto& m : d.maps) {
        cv::circle(img, {ax.px(m.tS), ax.py(std::min(m.latMs, ax.y1))}, kDotPx, kBlue, cv::FILLED);
    }
    for (const auto& m : d.misses) {
        cv::circle(img, {ax.px(m.tS), ax.py(std::min(periodMs + m.lateMs, ax.y1))}, kMissPx, kRed,
                   cv::FILLED);
    }
    return img;
}

// canopyd's RSS over the soak (1 Hz /proc samples), fds in the title; each
// start a green line (a new process starts from zero).
cv::Mat plotSoakMemory(const SoakLogData& d) {
    constexpr double kKbPerMb = 1024.0;
    constexpr int kDotPx = 2;
    Axes ax;
    ax.x1 = std::max({d.endS, d.durationS, 1.0});
    double maxMb = 1;
    for (const auto& p : d.procs) maxMb = std::max(maxMb, p.rssKb / kKbPerMb);
    ax.y1 = maxMb * kHeadroom;
    const double fd0 = d.procs.empty() ? 0 : d.procs.front().fds;
    const double fd1 = d.procs.empty() ? 0 : d.procs.back().fds;
    cv::Mat img = drawAxes(ax,
                           format("canopyd RSS (MB), 1 Hz from /proc; open fds %.0f at start, %.0f "
                                  "at end; starts (green)",
                                  fd0, fd1),
                           "soak time (s)", "RSS (MB)");
    for (double s : d.startsS) {
        cv::line(img, {ax.px(s), ax.area.y}, {ax.px(s), ax.area.br().y}, kGreen, 1);
    }
    for (const auto& p : d.procs) {
        cv::circle(img, {ax.px(p.tS), ax.py(p.rssKb / kKbPerMb)}, kDotPx, kBlue, cv::FILLED);
    }
    return img;
}

}  // namespace

std::string writePlots(const fs::path& dir, const Report* all,
                       const std::vector<SoakLogData>& soaks) {
    if (all != nullptr) {
        for (const auto& s : all->stages) {
            const fs::path png = dir / ("hist-" + s.name + ".png");
            if (!cv::imwrite(png.string(), plotHistogram(s, all->deadlineMs)))
                return png.string() + ": write failed";
        }
        const fs::path timeline = dir / "timeline-misses.png";
        if (!cv::imwrite(timeline.string(), plotTimeline(*all)))
            return timeline.string() + ": write failed";
    }
    for (size_t i = 0; i < soaks.size(); ++i) {
        const std::string name =
            soaks.size() == 1 ? "timeline-latency.png" : format("timeline-latency-%zu.png", i + 1);
        if (!cv::imwrite((dir / name).string(), plotSoakTimeline(soaks[i], soaks[i].deadlineMs)))
            return (dir / name).string() + ": write failed";
        const std::string rss = soaks.size() == 1 ? "rss.png" : format("rss-%zu.png", i + 1);
        if (!cv::imwrite((dir / rss).string(), plotSoakMemory(soaks[i])))
            return (dir / rss).string() + ": write failed";
    }
    return {};
}

}  // namespace canopy::report
