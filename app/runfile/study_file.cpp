// DIR/study.h5 (study_file.h).
#include "study_file.h"

#include "h5.h"
#include "run_file.h"
#include "version.h"

#include <fmt/format.h>

#include <ctime>
#include <filesystem>
#include <stdexcept>

namespace gs {

namespace {

constexpr const char* kMarker = "grainscope_study";
constexpr std::int64_t kLayout = 1;

template <class C>
const C* findColumn(const std::vector<C>& v, const std::string& n) {
    for (const auto& c : v)
        if (c.name == n) return &c;
    return nullptr;
}

} // namespace

const StudyColumn* StudyData::summaryColumn(const std::string& n) const { return findColumn(summary, n); }
const StudyColumn* StudyData::param(const std::string& n) const { return findColumn(params, n); }
const StudyTextColumn* StudyData::text(const std::string& n) const { return findColumn(cases, n); }

void writeStudyFile(const std::string& path, const StudyData& d) {
    const std::string tmp = path + ".tmp";
    {
        h5::silenceErrors();
        h5::Handle f = h5::createFile(tmp);
        h5::setAttr(f, kMarker, kLayout);
        h5::setAttr(f, "name", d.name);
        h5::setAttr(f, "grainscope_version", std::string(grainscopeVersion()));
        h5::setAttr(f, "git_commit", std::string(gitCommit()));
        h5::setAttr(f, "created_utc", utcNow());
        h5::writeString(f, "study", d.study_text);
        h5::writeString(f, "scene", d.scene_text);
        h5::writeStrings(f, "axes", d.axes);
        h5::Handle cases = h5::openOrCreateGroup(f, "cases");
        for (const auto& c : d.cases) h5::writeStrings(cases, c.name, c.values);
        h5::Handle params = h5::openOrCreateGroup(cases, "params");
        for (const auto& c : d.params) h5::writeDoubles(params, c.name, c.values);
        for (const auto& c : d.text_params) h5::writeStrings(params, c.name, c.values);
        h5::Handle summary = h5::openOrCreateGroup(cases, "summary");
        for (const auto& c : d.summary) h5::writeDoubles(summary, c.name, c.values);
        h5::Handle events = h5::openOrCreateGroup(f, "events");
        h5::Handle pre = h5::openOrCreateGroup(events, "precursors");
        for (const auto& c : d.events) h5::writeDoubles(pre, c.name, c.values);
        h5::flush(f);
    }
    std::filesystem::rename(tmp, path);
}

bool isStudyFile(const std::string& path) {
    if (!looksLikeHdf5(path)) return false;
    try {
        h5::silenceErrors();
        h5::Handle f = h5::openFile(path, false);
        return h5::hasAttr(f, kMarker);
    } catch (const std::exception&) {
        return false;
    }
}

StudyData readStudyFile(const std::string& path) {
    StudyData d;
    try {
        h5::silenceErrors();
        h5::Handle f = h5::openFile(path, false);
        if (!h5::hasAttr(f, kMarker))
            throw std::runtime_error(fmt::format("{} is not a study file (no {} attribute): `grainscope study` writes "
                                                 "DIR/study.h5",
                                                 path, kMarker));
        d.name = h5::getAttrString(f, "name");
        d.study_text = h5::readString(f, "study");
        d.scene_text = h5::readString(f, "scene");
        d.axes = h5::readStrings(f, "axes");
        h5::Handle cases = h5::openGroup(f, "cases");
        for (const char* n : {"id", "file", "status", "message", "git_commit"})
            d.cases.push_back({n, h5::readStrings(cases, n)});
        h5::Handle params = h5::openGroup(cases, "params");
        for (const auto& n : h5::children(params)) {
            try {
                d.params.push_back({n, h5::readDoubles(params, n)});
            } catch (const h5::H5Error&) {
                d.text_params.push_back({n, h5::readStrings(params, n)});
            }
        }
        h5::Handle summary = h5::openGroup(cases, "summary");
        for (const auto& n : h5::children(summary)) d.summary.push_back({n, h5::readDoubles(summary, n)});
        h5::Handle pre = h5::openGroup(f, "events/precursors");
        for (const auto& n : h5::children(pre)) d.events.push_back({n, h5::readDoubles(pre, n)});
    } catch (const h5::H5Error& e) {
        throw std::runtime_error(fmt::format("{}: cannot read it as a study file: {}", path, e.what()));
    }
    return d;
}

} // namespace gs
