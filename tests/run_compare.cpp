#include "run_compare.h"

#include "runfile/checkpoint.h"
#include "runfile/h5.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <set>

namespace gs::test {

namespace {

std::vector<std::string> objectsBelow(hid_t file, const std::string& group) {
    std::vector<std::string> out;
    if (!h5::exists(file, group)) return out;
    h5::Handle g = h5::openGroup(file, group);
    H5Ovisit(g, H5_INDEX_NAME, H5_ITER_INC,
             [](hid_t, const char* name, const H5O_info_t*, void* data) -> herr_t {
                 if (std::strcmp(name, ".") != 0) static_cast<std::vector<std::string>*>(data)->emplace_back(name);
                 return 0;
             },
             &out);
    return out;
}

std::vector<std::string> attrNames(hid_t obj) {
    std::vector<std::string> out;
    H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr,
                [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
                    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
                    return 0;
                },
                &out);
    return out;
}

// The value of an attribute or a dataset as bytes (strings as their text).
std::string attrBytes(hid_t obj, const std::string& name) {
    h5::Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
    h5::Handle t(H5Aget_type(a));
    if (H5Tget_class(t) == H5T_STRING) return "string:" + h5::getAttrString(obj, name);
    h5::Handle mt(H5Tget_native_type(t, H5T_DIR_ASCEND));
    h5::Handle sp(H5Aget_space(a));
    std::string buf(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)) * H5Tget_size(mt), '\0');
    H5Aread(a, mt, buf.data());
    return buf;
}

std::string datasetBytes(hid_t file, const std::string& path) {
    h5::Handle d(H5Dopen2(file, path.c_str(), H5P_DEFAULT));
    h5::Handle t(H5Dget_type(d));
    if (H5Tget_class(t) == H5T_STRING) return "string:" + h5::readString(file, path);
    h5::Handle mt(H5Tget_native_type(t, H5T_DIR_ASCEND));
    h5::Handle sp(H5Dget_space(d));
    const int rank = H5Sget_simple_extent_ndims(sp);
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
    std::string shape;
    for (hsize_t x : dims) shape += fmt::format("{}x", x);
    std::string buf(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)) * H5Tget_size(mt), '\0');
    if (!buf.empty()) H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    return shape + ":" + buf;
}

void compareAttrs(hid_t a, hid_t b, const std::string& where, const std::set<std::string>& skip,
                  std::vector<std::string>& diffs) {
    auto na = attrNames(a), nb = attrNames(b);
    std::erase_if(na, [&](const std::string& s) { return skip.count(s) > 0; });
    std::erase_if(nb, [&](const std::string& s) { return skip.count(s) > 0; });
    if (na != nb) {
        diffs.push_back(fmt::format("{}: attributes differ ({} against {})", where, fmt::join(na, ","),
                                    fmt::join(nb, ",")));
        return;
    }
    for (const auto& n : na)
        if (attrBytes(a, n) != attrBytes(b, n)) diffs.push_back(fmt::format("{}: attribute {} differs", where, n));
}

void compareTree(hid_t fa, hid_t fb, const std::string& ga, const std::string& gb, const std::set<std::string>& skip,
                 std::vector<std::string>& diffs) {
    const auto oa = objectsBelow(fa, ga), ob = objectsBelow(fb, gb);
    if (oa != ob) {
        std::vector<std::string> only_a, only_b;
        std::set_difference(oa.begin(), oa.end(), ob.begin(), ob.end(), std::back_inserter(only_a));
        std::set_difference(ob.begin(), ob.end(), oa.begin(), oa.end(), std::back_inserter(only_b));
        diffs.push_back(fmt::format("/{}: objects differ: only in the first [{}], only in the second [{}]", ga,
                                    fmt::join(only_a, " "), fmt::join(only_b, " ")));
        return;
    }
    {
        h5::Handle a = h5::openGroup(fa, ga), b = h5::openGroup(fb, gb);
        compareAttrs(a, b, "/" + ga, skip, diffs);
    }
    for (const auto& rel : oa) {
        const std::string pa = ga + "/" + rel, pb = gb + "/" + rel;
        h5::Handle a(H5Oopen(fa, pa.c_str(), H5P_DEFAULT)), b(H5Oopen(fb, pb.c_str(), H5P_DEFAULT));
        compareAttrs(a, b, "/" + pa, skip, diffs);
        if (H5Iget_type(a) == H5I_DATASET && datasetBytes(fa, pa) != datasetBytes(fb, pb))
            diffs.push_back(fmt::format("/{}: data differ", pa));
    }
}

} // namespace

std::vector<std::string> runFileDifferences(const std::string& a, const std::string& b) {
    h5::silenceErrors();
    std::vector<std::string> diffs;
    h5::Handle fa = h5::openFile(a, false), fb = h5::openFile(b, false);
    compareAttrs(fa, fb, "/", {"created_utc", "wall_seconds", "segments"}, diffs);
    if (datasetBytes(fa, "scene") != datasetBytes(fb, "scene")) diffs.push_back("/scene differs");
    for (const char* g : {"series", "snapshots"}) compareTree(fa, fb, g, g, {}, diffs);
    compareTree(fa, fb, "events", "events", {"wall_seconds"}, diffs); // the wall clock at each event
    const bool sa = h5::exists(fa, "event_states"), sb = h5::exists(fb, "event_states"); // the caught states
    if (sa != sb) diffs.push_back(fmt::format("/event_states only in {}", sa ? a : b));
    else if (sa) compareTree(fa, fb, "event_states", "event_states", {}, diffs);
    compareTree(fa, fb, newestCheckpoint(fa), newestCheckpoint(fb), {"sequence", "wall_seconds"}, diffs);
    return diffs;
}

} // namespace gs::test
