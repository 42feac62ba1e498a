#include "setup.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gs {

namespace {
std::uint64_t splitmix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

void setMass(Particles& p, Real density) {
    for (Index k = 0; k < p.size(); ++k) {
        p.mass[k] = density * kPi * p.r[k] * p.r[k];
        p.inertia[k] = Real(0.5) * p.mass[k] * p.r[k] * p.r[k];
    }
}
} // namespace

// xoshiro256** seeded by splitmix64: small, fast, the same on every platform.
Random::Random(unsigned long long seed) {
    std::uint64_t x = seed;
    for (auto& s : s_) s = splitmix(x);
}

std::uint64_t Random::next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
}

double Random::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

void deriveRadii(PackingParams& p) {
    if (p.r_max <= 0) p.r_max = 3.5e-3 * std::sqrt(16384.0 / p.n);
    if (p.r_min <= 0) p.r_min = 0.7 * p.r_max;
}

State makeInitialState(const Model& sp) {
    State s;
    Particles& p = s.particles;
    if (sp.type != SceneType::Biaxial) {
        const auto& q = sp.particles;
        p.resize(static_cast<Index>(q.x.size()));
        for (Index k = 0; k < p.size(); ++k) {
            p.x[k] = q.x[k];
            p.y[k] = q.y[k];
            p.r[k] = q.r[k];
            p.vx[k] = q.vx.empty() ? 0 : q.vx[k];
            p.vy[k] = q.vy.empty() ? 0 : q.vy[k];
            p.omega[k] = q.omega.empty() ? 0 : q.omega[k];
        }
        setMass(p, q.density);
        s.protocol.phase = Phase::Free;
        if (sp.type == SceneType::Periodic) {
            s.box.periodic = true;
            s.box.x_lo = sp.periodic.x_lo;
            s.box.y_lo = sp.periodic.y_lo;
            s.box.lx = sp.periodic.lx;
            s.box.ly = sp.periodic.ly;
            Real rmax = 0;
            for (Real r : q.r) rmax = std::max(rmax, r);
            const Real cell = 2 * rmax + sp.neighbor.skin * rmax;
            if (sp.periodic.lx < 3 * cell || sp.periodic.ly < 3 * cell) {
                std::ostringstream m;
                m << "the periodic box " << sp.periodic.lx << " x " << sp.periodic.ly
                  << " is too small for disks of r_max = " << rmax << ": each side needs at least three neighbour cells"
                  << " of 2 r_max + skin = " << cell << ", so at least " << 3 * cell;
                throw SetupError(m.str());
            }
        }
        return s;
    }

    // Biaxial: disks on the sites of a square lattice filling the box, each jittered
    // inside its site, the sites shuffled; no two disks overlap by construction.
    const PackingParams& pk = sp.packing;
    Random rng(sp.seed);
    const int n = pk.n;
    const int side = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
    const Real h = pk.box / side;
    if (h < 2 * pk.r_max) {
        std::ostringstream m;
        m << "cannot place packing.n = " << n << " disks of packing.r_max = " << pk.r_max
          << " without overlap in packing.box = " << pk.box << ": a " << side << "x" << side
          << " lattice leaves " << h << " per disk, it needs 2 r_max = " << 2 * pk.r_max
          << "; lower r_max or n, or enlarge the box";
        throw SetupError(m.str());
    }
    std::vector<int> sites(static_cast<std::size_t>(side) * side);
    for (std::size_t k = 0; k < sites.size(); ++k) sites[k] = static_cast<int>(k);
    for (std::size_t k = sites.size() - 1; k > 0; --k) { // Fisher-Yates
        const std::size_t j = static_cast<std::size_t>(rng.uniform() * (k + 1));
        std::swap(sites[k], sites[std::min(j, k)]);
    }
    p.resize(n);
    for (int k = 0; k < n; ++k) {
        const Real r = rng.uniform(pk.r_min, pk.r_max);
        const int cx = sites[k] % side, cy = sites[k] / side;
        const Real play = Real(0.5) * h - r; // >= 0
        p.r[k] = r;
        p.x[k] = (cx + Real(0.5)) * h + rng.uniform(-play, play);
        p.y[k] = (cy + Real(0.5)) * h + rng.uniform(-play, play);
        p.vx[k] = rng.uniform(-pk.v_init, pk.v_init);
        p.vy[k] = rng.uniform(-pk.v_init, pk.v_init);
    }
    setMass(p, pk.density);
    s.walls.present = true;
    s.walls.x_left = 0;
    s.walls.y_bottom = 0;
    s.walls.x_right = pk.box;
    s.walls.y_top = pk.box;
    s.protocol.phase = sp.prepare.method == PrepareMethod::Fire ? Phase::Fire : Phase::GlobalDamping;
    s.protocol.fire_alpha = sp.prepare.fire_alpha;
    return s;
}

} // namespace gs
