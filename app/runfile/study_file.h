// DIR/study.h5, a study's results (docs/studies.md): every case's values and summary, and the
// cases' precursor tables pooled. Written by `grainscope study` (app/studies), read by its
// figures; h5py reads it as it is:
//   /            attrs grainscope_study (the layout's version, 1), name, grainscope_version,
//                git_commit, created_utc
//   /study       the study file's text          /scene   the base scene's text
//   /axes        the keys varied (strings, in order)
//   /cases/{id,file,status,message,git_commit}  strings, a row per case
//   /cases/params/<axis key>     float64 (a numeric axis) or strings, a row per case
//   /cases/summary/<name>        float64 a row per case, NaN where a case has no value
//   /events/precursors/<column>  float64 a row per pooled precursor; `case` is its row of /cases
#pragma once

#include <string>
#include <vector>

namespace gs {

struct StudyColumn {
    std::string name;
    std::vector<double> values;
};
struct StudyTextColumn {
    std::string name;
    std::vector<std::string> values;
};

struct StudyData {
    std::string name, study_text, scene_text;
    std::vector<std::string> axes;
    std::vector<StudyTextColumn> cases;       // id, file, status, message, git_commit
    std::vector<StudyColumn> params;          // numeric axes
    std::vector<StudyTextColumn> text_params; // the other axes
    std::vector<StudyColumn> summary;
    std::vector<StudyColumn> events;          // "case" first
    const StudyColumn* summaryColumn(const std::string& n) const;
    const StudyColumn* param(const std::string& n) const;
    const StudyTextColumn* text(const std::string& n) const; // of cases
};

// Writes the file whole into path + ".tmp", then renames it over path: a reader never sees
// half a file. Throws h5::H5Error.
void writeStudyFile(const std::string& path, const StudyData& d);
// Throws std::runtime_error naming the path and what is wrong.
StudyData readStudyFile(const std::string& path);
// Whether path is an HDF5 file with the grainscope_study attribute.
bool isStudyFile(const std::string& path);

} // namespace gs
