#include "state.h"

namespace gs {

namespace {
template <class T>
void permuteArray(std::vector<T>& a, const std::vector<Index>& perm) {
    std::vector<T> out(a.size());
    for (std::size_t k = 0; k < perm.size(); ++k) out[k] = a[perm[k]];
    a.swap(out);
}
} // namespace

void Particles::resize(Index n) {
    for (auto* a : {&x, &y, &vx, &vy, &theta, &omega, &fx, &fy, &torque, &r, &mass, &inertia})
        a->assign(n, Real(0));
    id.assign(n, 0);
    for (Index k = 0; k < n; ++k) id[k] = k;
    gear.clear();
}

void Particles::permute(const std::vector<Index>& perm) {
    for (auto* a : {&x, &y, &vx, &vy, &theta, &omega, &fx, &fy, &torque, &r, &mass, &inertia})
        permuteArray(*a, perm);
    permuteArray(id, perm);
    for (auto& a : gear) permuteArray(a, perm);
}

void PairList::clear() {
    i.clear();
    j.clear();
    spring.clear();
    status.clear();
    fn.clear();
    ft.clear();
    ++version;
}

} // namespace gs
