// `grainscope report`: a recorded biaxial_tiny run made into its report; the folder holds
// what index.html links and nothing it links is missing; report.json's run is `info --json`
// and every claim of the paper's table is there with a verdict; what a run cannot give is
// listed with its reason; the bad inputs are refused with exit 2 and a message naming them.
#include "commands/report.h"
#include "helpers.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace gs {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kGs = test::grainscope();
std::string tiny() { return test::sharedRun(test::sourceDir() + "/scenes/biaxial_tiny.toml"); }

// Text as the page writes it (html-escaped).
std::string escaped(const std::string& s) {
    std::string o;
    for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : c == '"' ? "&quot;" : std::string(1, c);
    return o;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TEST(Report, ATinyRunsReportHoldsWhatItLinksAndTheNumbersOfInfo) {
    const std::string file = tiny(), dir = test::scratchDir("report") + "/rep";
    const auto r = test::runCommand(kGs + " report " + file + " -o " + dir);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("grainscope report: [1/"), std::string::npos) << "no progress: " << r.output;
    EXPECT_NE(r.output.find("the paper's findings:"), std::string::npos) << r.output;
    const std::string html = slurp(dir + "/index.html");
    ASSERT_FALSE(html.empty());
    // Every src and href of the page is a file of the folder (no network, nothing outside).
    const std::regex link("(?:src|href)=\"([^\"#]+)\"");
    std::set<std::string> linked;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator(); ++it)
        linked.insert((*it)[1]);
    ASSERT_GE(linked.size(), 10u);
    for (const std::string& l : linked) {
        EXPECT_EQ(l.find('/'), std::string::npos) << l << ": a link outside the folder";
        EXPECT_EQ(l.find(':'), std::string::npos) << l << ": a link to the network";
        EXPECT_TRUE(fs::is_regular_file(fs::path(dir) / l)) << l << " is linked but not in the folder";
    }
    EXPECT_EQ(html.find("<script"), std::string::npos) << "the page needs no script";
    // report.json: its run is `info --json` of the file, its claims are the paper's table.
    const json rep = json::parse(slurp(dir + "/report.json"));
    const auto info = test::runCommand(kGs + " info " + file + " --json");
    ASSERT_EQ(info.code, 0);
    const json inf = json::parse(info.output.substr(info.output.find('{')));
    for (const char* key : {"n", "failure_f_over_f0", "sliding_max", "sliding_max_f_over_f0", "volume_min",
                            "ekin_after_grain_damping", "mean_overlap_ratio_prepared", "first_precursor_f_over_f0"})
        EXPECT_EQ(rep["run"][key], inf[key]) << key;
    EXPECT_EQ(rep["run"]["precursors"], inf["precursors"]);
    EXPECT_EQ(rep["run"]["regimes"], inf["regimes"]);
    ASSERT_EQ(rep["claims"].size(), paperClaims().size());
    for (std::size_t k = 0; k < paperClaims().size(); ++k) {
        const json& c = rep["claims"][k];
        EXPECT_EQ(c["id"], paperClaims()[k].id);
        EXPECT_EQ(c["paper"], paperClaims()[k].paper);
        const std::string v = c["verdict"];
        EXPECT_TRUE(v == "holds" || v == "differs" || v == "not measured") << v;
        if (v == "not measured") {
            EXPECT_FALSE(c["why_not"].get<std::string>().empty()) << c["id"];
        }
        EXPECT_NE(html.find(escaped(c["this_run"].get<std::string>())), std::string::npos) << c["id"];
    }
    // The failure load's claim shows the run's value.
    EXPECT_NE(rep["claims"][0]["this_run"].get<std::string>().find(fmt::format("{:.4g}", inf["failure_f_over_f0"].get<double>())),
              std::string::npos);
    // Every figure and film: drawn (its file there) or not, with the reason.
    int drawn = 0;
    for (const char* part : {"figures", "films"})
        for (const json& f : rep[part]) {
            if (f["drawn"].get<bool>()) {
                ++drawn;
                EXPECT_TRUE(fs::file_size(fs::path(dir) / f["file"].get<std::string>()) > 1000) << f["file"];
                EXPECT_NE(html.find(f["file"].get<std::string>()), std::string::npos) << f["file"];
            } else {
                EXPECT_FALSE(f["reason"].get<std::string>().empty()) << f["id"];
                EXPECT_NE(html.find("is not drawn"), std::string::npos);
            }
        }
    EXPECT_GE(drawn, 12);
    // A report there already: refused without --force, replaced with it.
    auto again = test::runCommand(kGs + " report " + file + " -o " + dir + " -q");
    EXPECT_EQ(again.code, 2) << again.output;
    EXPECT_NE(again.output.find("holds a report already"), std::string::npos) << again.output;
    again = test::runCommand(kGs + " report " + file + " -o " + dir + " -q --force --no-films");
    EXPECT_EQ(again.code, 0) << again.output;
    EXPECT_TRUE(json::parse(slurp(dir + "/report.json"))["films"].empty());
}

TEST(Report, WhatIsNotABiaxialRunWithALoadingIsRefused) {
    const std::string dir = test::scratchDir("report_bad");
    // Not a run file.
    auto r = test::runCommand(kGs + " report " + test::sourceDir() + "/scenes/biaxial_tiny.toml -o " + dir + "/a");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("biaxial_tiny.toml"), std::string::npos) << r.output;
    // A run stopped in its preparation: no loading.
    const std::string early = dir + "/early.h5";
    ASSERT_EQ(test::runCommand(kGs + " run " + test::sourceDir() + "/scenes/biaxial_tiny.toml --until 0.2 -q -o " + early).code, 0);
    r = test::runCommand(kGs + " report " + early + " -o " + dir + "/b");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("has no loading"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("grainscope resume " + early), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/b/index.html"));
    // Not a biaxial run.
    const std::string pair = dir + "/pair.h5";
    ASSERT_EQ(test::runCommand(kGs + " run " + test::sourceDir() + "/scenes/pair_head_on.toml -q -o " + pair).code, 0);
    r = test::runCommand(kGs + " report " + pair + " -o " + dir + "/c");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("only a biaxial run"), std::string::npos) << r.output;
    // -o a file.
    std::ofstream(dir + "/afile") << "x";
    r = test::runCommand(kGs + " report " + tiny() + " -o " + dir + "/afile");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("that is a file"), std::string::npos) << r.output;
}

} // namespace
} // namespace gs
