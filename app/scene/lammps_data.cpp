#include "lammps_data.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

namespace gs {

namespace {

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::istringstream in(s);
    std::string t;
    while (in >> t) out.push_back(t);
    return out;
}

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t\r");
    if (a == std::string::npos) return {};
    const auto b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

// One atom as read, before sorting.
struct Atom {
    std::int64_t id;
    int line;
    Real diameter, density, x, y;
    Real vx = 0, vy = 0, wz = 0;
    int vline = 0; // line of its Velocities entry (0: none)
};

class Parser {
public:
    Parser(std::istream& in, std::string origin) : in_(in), origin_(std::move(origin)) {}

    LammpsData parse();

private:
    [[noreturn]] void fail(int line, const std::string& what) const {
        throw LammpsDataError(line > 0 ? fmt::format("{}:{}: {}", origin_, line, what)
                                       : fmt::format("{}: {}", origin_, what));
    }

    Real number(const std::string& t, const char* what, int line) const {
        const char* b = t.c_str();
        char* end = nullptr;
        const double v = std::strtod(b, &end);
        if (end == b || *end != '\0' || !std::isfinite(v))
            fail(line, fmt::format("{} = \"{}\" is not a finite number", what, t));
        return v;
    }

    std::int64_t integer(const std::string& t, const char* what, int line) const {
        std::int64_t v = 0;
        const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        if (r.ec != std::errc() || r.ptr != t.data() + t.size())
            fail(line, fmt::format("{} = \"{}\" is not an integer", what, t));
        return v;
    }

    void headerLine(const std::vector<std::string>& t, int line);
    void atomLine(const std::vector<std::string>& t, int line);
    void velocityLine(const std::vector<std::string>& t, int line);

    std::istream& in_;
    std::string origin_;
    std::int64_t n_atoms_ = -1;
    bool have_x_ = false, have_y_ = false;
    Real x_lo_ = 0, x_hi_ = 0, y_lo_ = 0, y_hi_ = 0;
    std::vector<Atom> atoms_;
    std::map<std::int64_t, std::size_t> index_; // id -> atoms_
    std::vector<std::pair<std::vector<std::string>, int>> velocities_; // matched once all atoms are known
    bool have_atoms_ = false, have_velocities_ = false;
};

void Parser::headerLine(const std::vector<std::string>& t, int line) {
    const std::string expected = "expected a header line such as \"16384 atoms\", \"1 atom types\" or \"0 1 xlo xhi\"";
    if (t.size() == 4 && t[3].size() == 3 && t[3][0] == t[2][0] && t[2].substr(1) == "lo" && t[3].substr(1) == "hi") {
        const Real lo = number(t[0], t[2].c_str(), line), hi = number(t[1], t[3].c_str(), line);
        if (t[2] == "xlo" || t[2] == "ylo") {
            if (!(hi > lo))
                fail(line, fmt::format("{} {} = {} {}: the box must have {} > {}", t[2], t[3], t[0], t[1], t[3], t[2]));
            if (t[2] == "xlo") x_lo_ = lo, x_hi_ = hi, have_x_ = true;
            else y_lo_ = lo, y_hi_ = hi, have_y_ = true;
            return;
        }
        if (t[2] == "zlo") return; // a 2D file still has one; its extent does not matter
        fail(line, fmt::format("\"{}\": unknown box bounds, {}", fmt::join(t, " "), expected));
    }
    if (t.size() == 6 && t[3] == "xy" && t[4] == "xz" && t[5] == "yz")
        fail(line, "a triclinic box (xy xz yz): grainscope's periodic box is orthogonal");
    if (t.size() >= 2) {
        const std::string kind = fmt::format("{}", fmt::join(t.begin() + 1, t.end(), " "));
        std::int64_t count = 0;
        const auto r = std::from_chars(t[0].data(), t[0].data() + t[0].size(), count);
        const bool is_count = r.ec == std::errc() && r.ptr == t[0].data() + t[0].size();
        if (is_count && kind == "atoms") {
            if (count < 1 || count > 50'000'000) fail(line, fmt::format("{} atoms: expected 1 .. 5e7", count));
            n_atoms_ = count;
            return;
        }
        static const char* kIgnored[] = {"atom types", "bond types", "angle types", "dihedral types", "improper types",
                                         "extra bond per atom", "extra angle per atom", "extra dihedral per atom",
                                         "extra improper per atom", "extra special per atom"};
        static const char* kMustBeZero[] = {"bonds", "angles", "dihedrals", "impropers", "ellipsoids", "lines",
                                            "triangles", "bodies"};
        if (is_count) {
            for (const char* k : kIgnored)
                if (kind == k) return;
            for (const char* k : kMustBeZero)
                if (kind == k) {
                    if (count != 0)
                        fail(line, fmt::format("{} {}: a packing of disks has none (atom_style sphere)", count, kind));
                    return;
                }
        }
    }
    fail(line, fmt::format("\"{}\": {}", fmt::join(t, " "), expected));
}

void Parser::atomLine(const std::vector<std::string>& t, int line) {
    if (t.size() != 7 && t.size() != 10)
        fail(line, fmt::format("an Atoms line with {} values: expected 7 or 10 (id type diameter density x y z "
                               "[ix iy iz], atom_style sphere)",
                               t.size()));
    Atom a{};
    a.id = integer(t[0], "id", line);
    if (a.id < 1) fail(line, fmt::format("atom id {}: expected a positive integer", a.id));
    integer(t[1], "type", line);
    a.line = line;
    a.diameter = number(t[2], "diameter", line);
    if (!(a.diameter > 0)) fail(line, fmt::format("atom {} has diameter {}: expected > 0", a.id, t[2]));
    a.density = number(t[3], "density", line);
    if (!(a.density > 0)) fail(line, fmt::format("atom {} has density {}: expected > 0", a.id, t[3]));
    a.x = number(t[4], "x", line);
    a.y = number(t[5], "y", line);
    const Real z = number(t[6], "z", line);
    if (z != 0) fail(line, fmt::format("atom {} has z = {}: a 2D packing has z = 0", a.id, t[6]));
    for (std::size_t k = 7; k < t.size(); ++k) integer(t[k], "image flag", line);
    const auto [it, fresh] = index_.emplace(a.id, atoms_.size());
    if (!fresh) fail(line, fmt::format("atom id {} appears twice (lines {} and {})", a.id, atoms_[it->second].line, line));
    if (n_atoms_ >= 0 && static_cast<std::int64_t>(atoms_.size()) >= n_atoms_)
        fail(line, fmt::format("more Atoms lines than the header's {} atoms", n_atoms_));
    atoms_.push_back(a);
}

void Parser::velocityLine(const std::vector<std::string>& t, int line) {
    if (t.size() != 7)
        fail(line, fmt::format("a Velocities line with {} values: expected 7 (id vx vy vz wx wy wz, atom_style sphere)",
                               t.size()));
    integer(t[0], "id", line);
    for (std::size_t k = 1; k < 7; ++k) number(t[k], "velocity", line);
    velocities_.emplace_back(t, line);
}

LammpsData Parser::parse() {
    std::string raw;
    int line = 0;
    enum class Section { Header, Atoms, Velocities, Skipped } section = Section::Header;
    bool first = true;
    while (std::getline(in_, raw)) {
        ++line;
        if (first) { // the title line: anything
            first = false;
            continue;
        }
        const auto hash = raw.find('#');
        const std::string comment = hash == std::string::npos ? std::string() : trim(raw.substr(hash + 1));
        const std::string text = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
        if (text.empty()) continue;
        if (std::isalpha(static_cast<unsigned char>(text[0]))) { // a section keyword
            if (text == "Atoms") {
                if (have_atoms_) fail(line, "a second Atoms section");
                if (!comment.empty() && comment != "sphere")
                    fail(line, fmt::format("Atoms # {}: expected atom_style sphere (\"Atoms # sphere\")", comment));
                if (n_atoms_ < 0) fail(line, "the Atoms section comes before the header's \"N atoms\" line");
                have_atoms_ = true;
                section = Section::Atoms;
            } else if (text == "Velocities") {
                if (have_velocities_) fail(line, "a second Velocities section");
                have_velocities_ = true;
                section = Section::Velocities;
            } else {
                section = Section::Skipped; // Masses, Pair Coeffs, ...: not needed
            }
            continue;
        }
        const std::vector<std::string> t = split(text);
        switch (section) {
        case Section::Header: headerLine(t, line); break;
        case Section::Atoms: atomLine(t, line); break;
        case Section::Velocities: velocityLine(t, line); break;
        case Section::Skipped: break;
        }
    }
    if (line == 0) fail(0, "the file is empty: expected a LAMMPS data file (write_data, atom_style sphere)");
    if (n_atoms_ < 0) fail(0, "no \"N atoms\" line in the header: expected a LAMMPS data file (write_data)");
    if (!have_x_) fail(0, "no \"xlo xhi\" line in the header");
    if (!have_y_) fail(0, "no \"ylo yhi\" line in the header");
    if (!have_atoms_) fail(0, "no Atoms section");
    if (static_cast<std::int64_t>(atoms_.size()) != n_atoms_)
        fail(0, fmt::format("the header says {} atoms but the Atoms section has {} lines", n_atoms_, atoms_.size()));
    for (const auto& [t, vline] : velocities_) {
        const std::int64_t id = integer(t[0], "id", vline);
        const auto it = index_.find(id);
        if (it == index_.end()) fail(vline, fmt::format("Velocities of atom {}, which the Atoms section does not have", id));
        Atom& a = atoms_[it->second];
        if (a.vline) fail(vline, fmt::format("a second Velocities line for atom {} (the first on line {})", id, a.vline));
        a.vline = vline;
        a.vx = number(t[1], "vx", vline);
        a.vy = number(t[2], "vy", vline);
        a.wz = number(t[6], "wz", vline);
    }
    if (have_velocities_)
        for (const Atom& a : atoms_)
            if (!a.vline) fail(0, fmt::format("atom {} (line {}) has no Velocities line", a.id, a.line));

    std::sort(atoms_.begin(), atoms_.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
    // The 2D density of each disk: m / (pi r^2) with m = density 4/3 pi r^3.
    auto density2d = [](const Atom& a) { return a.density * (Real(4) / 3) * (a.diameter / 2); };
    const Atom& ref = atoms_.front();
    const Real rho = density2d(ref);
    for (const Atom& a : atoms_) {
        const Real v = density2d(a);
        if (!(std::abs(v - rho) <= kLammpsDensityTolerance * rho))
            fail(a.line, fmt::format("atom {} has the 2D density m/(pi r^2) = {:.17g} (density {:.17g}, diameter "
                                     "{:.17g}), but atom {} (line {}) has {:.17g}: grainscope needs one density for "
                                     "all disks (to {:g} relative)",
                                     a.id, v, a.density, a.diameter, ref.id, ref.line, rho, kLammpsDensityTolerance));
    }

    LammpsData d;
    d.x_lo = x_lo_, d.x_hi = x_hi_, d.y_lo = y_lo_, d.y_hi = y_hi_;
    d.has_velocities = have_velocities_;
    auto wrap = [](Real v, Real lo, Real hi) {
        if (v >= lo && v < hi) return v;
        const Real l = hi - lo;
        v -= std::floor((v - lo) / l) * l;
        return v >= hi || v < lo ? lo : v;
    };
    ParticleSpec& p = d.particles;
    p.density = rho;
    for (const Atom& a : atoms_) {
        d.ids.push_back(a.id);
        p.x.push_back(wrap(a.x, x_lo_, x_hi_));
        p.y.push_back(wrap(a.y, y_lo_, y_hi_));
        p.r.push_back(a.diameter / 2);
        p.vx.push_back(a.vx);
        p.vy.push_back(a.vy);
        p.omega.push_back(a.wz);
    }
    return d;
}

} // namespace

LammpsData parseLammpsData(std::istream& in, const std::string& origin) { return Parser(in, origin).parse(); }

LammpsData readLammpsData(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw LammpsDataError(fmt::format("{}: cannot open the LAMMPS data file", path));
    return parseLammpsData(in, path);
}

} // namespace gs
